"""Observers: read-only recording of outputs at every communication point.

The master calls ``start(system)`` once before initialisation (the observer names the outputs
it reads, which the master then fetches), and ``observe(t, outputs)`` at t0 and after every
``every``-th step with {slave: {output: value}} of the current communication point.
"""
from __future__ import annotations

import abc
from typing import Any

import numpy as np

from .system import System, SystemError, split_endpoint


def _resolved(system: System, endpoints: list[str]) -> list[tuple[str, str]]:
    """(slave, variable) of each endpoint, which must be an output; SystemError otherwise."""
    pairs = []
    for endpoint in endpoints:
        if system.port(endpoint).causality != "output":
            raise SystemError(f"observed {endpoint!r} is not an output")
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
            raise SystemError(f"SumMonitor {self.name!r}: terms of different units "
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
