"""Observers: read-only recording of outputs at every communication point.

The master calls ``start(system)`` once before initialisation (the observer names the outputs
it reads, which the master then fetches), and ``observe(t, outputs)`` at t0 and after every
``every``-th step with {slave: {output: value}} of the current communication point.
"""
from __future__ import annotations

import abc
import operator
import re
from typing import Any

import numpy as np

from orchestrator.master.system import System, SystemStructureError, split_endpoint


def _resolved(system: System, endpoints: list[str]) -> list[tuple[str, str]]:
    """(slave, variable) of each endpoint, which must be an output; SystemStructureError otherwise."""
    pairs = []
    for endpoint in endpoints:
        if system.port(endpoint).causality != "output":
            raise SystemStructureError(f"observed {endpoint!r} is not an output")
        pairs.append(split_endpoint(endpoint))
    return pairs


class Observer(abc.ABC):
    """Reads outputs; never sets anything. ``every``: communication steps between the points
    it observes (t0 always); the master reads its outputs only then."""

    every: int = 1

    @abc.abstractmethod
    def start(self, system: System) -> list[tuple[str, str]]:
        """Check the observed endpoints against ``system``; return them as (slave, output)."""

    @abc.abstractmethod
    def observe(self, t: float, outputs: dict[str, dict[str, Any]]) -> None:
        """Record the communication point ``t`` [s]."""

    @abc.abstractmethod
    def arrays(self) -> dict[str, np.ndarray]:
        """What was recorded, one value per observed time, keyed by name."""


class Recorder(Observer):
    """Time series of outputs.

    Parameters
    ----------
    variables : list[str], optional
        ``"slave.output"`` endpoints; every output of every slave if None.
    """

    def __init__(self, variables: list[str] | None = None):
        self.variables = None if variables is None else list(variables)
        self.times: list[float] = []
        self.values: dict[str, list[Any]] = {}
        self._series: list[list[Any]] = []
        self._pairs: list[tuple[str, str]] = []

    def start(self, system: System) -> list[tuple[str, str]]:
        endpoints = self.variables
        if endpoints is None:
            endpoints = [f"{name}.{port.name}" for name, slave in system.slaves.items()
                         for port in slave.ports().values() if port.causality == "output"]
        self._pairs = _resolved(system, endpoints)
        self.values = {endpoint: [] for endpoint in endpoints}
        self._series = list(self.values.values())
        return self._pairs

    def observe(self, t: float, outputs: dict[str, dict[str, Any]]) -> None:
        self.times.append(t)
        for series, (slave, variable) in zip(self._series, self._pairs):
            series.append(outputs[slave][variable])

    def arrays(self) -> dict[str, np.ndarray]:
        return {endpoint: np.array(series) for endpoint, series in self.values.items()}

    def as_arrays(self) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """(times [s], {endpoint: values}) as numpy arrays."""
        return np.array(self.times), self.arrays()


class SumMonitor(Observer):
    """The sum of several outputs at every communication point (total energy, momentum).

    Parameters
    ----------
    name : str
        Key of the sum in ``arrays()``.
    terms : list[str]
        ``"slave.output"`` endpoints summed; they must share one unit.
    """

    def __init__(self, name: str, terms: list[str]):
        if not terms:
            raise ValueError(f"SumMonitor {name!r}: no terms")
        self.name, self.terms = name, list(terms)
        self.sums: list[float] = []
        self._pairs: list[tuple[str, str]] = []

    def start(self, system: System) -> list[tuple[str, str]]:
        units = {system.port(term).unit for term in self.terms}
        if len(units) > 1:
            raise SystemStructureError(f"SumMonitor {self.name!r}: terms of different units "
                              f"{sorted(units)}")
        self._pairs = _resolved(system, self.terms)
        return self._pairs

    def observe(self, t: float, outputs: dict[str, dict[str, Any]]) -> None:
        self.sums.append(float(sum(outputs[slave][variable] for slave, variable in self._pairs)))

    def arrays(self) -> dict[str, np.ndarray]:
        return {self.name: np.array(self.sums)}

    def relative_drift(self, scale: float = 0.0) -> float:
        """max |S − S0| / max(|S0|, scale) over the recorded points [1].

        Parameters
        ----------
        scale : float
            Floor of the denominator, in the terms' unit, for a sum that starts near zero.
        """
        sums = np.array(self.sums)
        if sums.size == 0:
            raise ValueError(f"SumMonitor {self.name!r}: nothing recorded")
        denominator = max(abs(sums[0]), scale)
        if denominator == 0.0:
            raise ValueError(f"SumMonitor {self.name!r}: starts at 0; give a scale")
        return float(np.max(np.abs(sums - sums[0])) / denominator)


class Fields(Observer):
    """w [m] and tension [N] at every tether node of one slave, every ``every`` steps, and
    where the nodes are when the slave says so (outputs ``x_node[i]``, ``y_node[j]`` [m]).

    Parameters
    ----------
    slave : str
        The slave whose outputs ``w[i,j]`` and ``tension[i,j]`` are read.
    shape : (int, int)
        Nodes along x and y.
    every : int
        Communication steps between the points observed.
    nodes : bool
        The slave has the outputs ``x_node[i]`` and ``y_node[j]`` (read once, at t0).
    """

    def __init__(self, slave: str, shape: tuple[int, int], every: int, nodes: bool = False):
        self.slave, self.shape, self.every = slave, tuple(shape), every
        self.names = [f"{q}[{i},{j}]" for q in ("w", "tension")
                      for i in range(shape[0]) for j in range(shape[1])]
        self.node_names = node_names(shape) if nodes else []
        self.times, self.values, self.nodes = [], [], None
        self._pick = operator.itemgetter(*self.names)

    def start(self, system: System) -> list[tuple[str, str]]:
        return _resolved(system, [f"{self.slave}.{name}"
                                  for name in self.names + self.node_names])

    def observe(self, t: float, outputs: dict[str, dict[str, Any]]) -> None:
        self.times.append(t)
        self.values.append(self._pick(outputs[self.slave]))
        if self.node_names and self.nodes is None:
            self.nodes = [outputs[self.slave][name] for name in self.node_names]

    def arrays(self) -> dict[str, np.ndarray]:
        return {}       # kept apart: they are not one value per recorded time

    def fields(self) -> dict[str, np.ndarray]:
        """{"x_nodes", "y_nodes" [m] (when known), "times" [s], "w" [m] and "tension" [N]
        (k, i, j)}."""
        data = np.array(self.values, float).reshape(len(self.values), 2, *self.shape)
        nodes = {}
        if self.nodes is not None:
            nodes = {"x_nodes": np.array(self.nodes[:self.shape[0]]),
                     "y_nodes": np.array(self.nodes[self.shape[0]:])}
        return nodes | {"times": np.array(self.times), "w": data[:, 0], "tension": data[:, 1]}


_FIELD = re.compile(r"w\[(\d+),(\d+)\]")


def field_shape(ports) -> tuple[int, int] | None:
    """(nodes along x, along y) of a slave whose outputs hold the fields ``w[i,j]`` and
    ``tension[i,j]``, else None."""
    nodes = [tuple(map(int, m.groups())) for name, port in ports.items()
             if port.causality == "output" and (m := _FIELD.fullmatch(name))]
    if not nodes:
        return None
    shape = (max(i for i, _ in nodes) + 1, max(j for _, j in nodes) + 1)
    complete = all(f"{q}[{i},{j}]" in ports for q in ("w", "tension")
                   for i in range(shape[0]) for j in range(shape[1]))
    return shape if complete else None


def node_names(shape: tuple[int, int]) -> list[str]:
    """The outputs that place the field nodes: ``x_node[i]``, then ``y_node[j]`` [m]."""
    return [f"x_node[{i}]" for i in range(shape[0])] + [f"y_node[{j}]" for j in range(shape[1])]


class ObserverPlan:
    """The observers of a run: which are due at a communication point (``Observer.every``;
    t0 always) and what they read there, worked out once per set of due observers and used
    alike by the master and the monolithic solve.

    Parameters
    ----------
    observers : list[Observer]
    system : System
        Each observer's ``start`` checks its endpoints against it.
    """

    def __init__(self, observers: list[Observer], system: System):
        self.observers = list(observers)
        self.reads = [o.start(system) for o in self.observers]
        self._wanted: dict[tuple[int, ...], dict[str, list[str]]] = {}

    def due(self, k: int) -> tuple[int, ...]:
        """The indices of the observers due at communication point ``k``."""
        return tuple(i for i, o in enumerate(self.observers) if k % o.every == 0)

    def wanted(self, due: tuple[int, ...]) -> dict[str, list[str]]:
        """{slave: outputs} the observers ``due`` read, each once, in order."""
        plan = self._wanted.get(due)
        if plan is None:
            wanted: dict[str, dict[str, None]] = {}
            for i in due:
                for slave, variable in self.reads[i]:
                    wanted.setdefault(slave, {})[variable] = None
            plan = self._wanted[due] = {slave: list(names) for slave, names in wanted.items()}
        return plan

    def observe(self, due: tuple[int, ...], t: float, outputs: dict[str, dict[str, Any]]
                ) -> None:
        """Call the observers ``due`` at the communication point ``t`` [s]."""
        for i in due:
            self.observers[i].observe(t, outputs)

    def records(self, count: int) -> dict[str, np.ndarray]:
        """Every observer's arrays, cut to the ``count`` points recorded completely."""
        records: dict[str, np.ndarray] = {}
        for observer in self.observers:
            records.update({k: v[:count] for k, v in observer.arrays().items()})
        return records
