"""The values on a system's connections between communication points.

Timing convention. Our components enforce their equations at the END of each step with the
inputs set before ``doStep``. So the value given to an input before the step t_k → t_{k+1} is a
prediction of its source at t_{k+1}: "zoh" holds the value at t_k, "linear" extrapolates the
last two communication points, 2 u_k − u_{k−1} (zoh on the first step).

Interface defect of a connection over a step: |source value at t_{k+1} − input value used|,
in the connection's unit. The step's residual, which the iterative scheme drives below its
tolerance, is the largest defect relative to the largest |value| that connection has carried
so far; the run's ``max_interface_residual`` divides by the amplitude over the whole run.
Integer and String connections are always held (zoh) and have no defect.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from orchestrator.master.system import System

Outputs = dict[str, dict[str, Any]]   # {slave: {output: value}}


@dataclass(frozen=True)
class _Link:
    """One connection, resolved: source and target slave and variable, and whether it is Real."""

    source_slave: str
    source_variable: str
    target_slave: str
    target_variable: str
    real: bool


@dataclass(frozen=True)
class StepReport:
    """One step: residual [1] and defects (per connection, its unit; module docstring), passes."""

    residual: float
    iterations: int
    defects: list[float]


class Exchange:
    """The values on the connections: source outputs at the last two communication points.

    Parameters
    ----------
    system : System
        A checked system.
    extra : dict[str, tuple[str, ...]], optional
        {slave: outputs} read with the connected ones at every point (an algorithm's own).
    """

    def __init__(self, system: System, extra: dict[str, tuple[str, ...]] | None = None):
        self.slaves = system.slaves
        self.links = [_Link(c.source_slave, c.source_variable, c.target_slave,
                            c.target_variable, system.port(c.source).type == "Real")
                      for c in system.connections]
        self.into = {name: [i for i, link in enumerate(self.links) if link.target_slave == name]
                     for name in self.slaves}
        # per target slave: (connection, target variable, source slave, source variable)
        self.feeds = {name: [(i, self.links[i].target_variable, self.links[i].source_slave,
                              self.links[i].source_variable) for i in into]
                      for name, into in self.into.items()}
        needed = {name: dict() for name in self.slaves}   # ordered sets of output names
        for link in self.links:
            needed[link.source_slave][link.source_variable] = None
        for name, outputs in (extra or {}).items():
            needed[name].update(dict.fromkeys(outputs))
        self.needed = {name: tuple(names) for name, names in needed.items()}
        # what ``read`` fetches: ``needed``, plus what the master asks for at this step
        self.reading = dict(self.needed)
        self.current: Outputs = {}
        self.previous: Outputs | None = None
        self.scale = [0.0] * len(self.links)   # max |value| carried so far, per connection
        # (index, source slave, source variable) of the Real connections: those with defects
        self._real = [(i, link.source_slave, link.source_variable)
                      for i, link in enumerate(self.links) if link.real]

    def read(self, name: str) -> dict[str, Any]:
        """The outputs of slave ``name`` in ``reading``: those connections need, and those
        the master's observers will read at the coming point (one fmi2Get, not two)."""
        names = self.reading[name]
        return self.slaves[name].get_outputs(names) if names else {}

    def source_value(self, outputs: Outputs, i: int) -> Any:
        link = self.links[i]
        return outputs[link.source_slave][link.source_variable]

    def predict(self, i: int, extrapolation: str) -> Any:
        """The value of connection ``i`` predicted at the end of the coming step."""
        now = self.source_value(self.current, i)
        if extrapolation == "linear" and self.links[i].real and self.previous is not None:
            return 2.0 * now - self.source_value(self.previous, i)
        return now

    def advance(self, outputs: Outputs) -> None:
        """Make ``outputs`` the values at the newest communication point."""
        self.previous, self.current = (self.current or None), outputs
        scale = self.scale
        for i, slave, variable in self._real:
            value = abs(outputs[slave][variable])
            if value > scale[i]:
                scale[i] = value

    def compare(self, outputs: Outputs, used: dict[int, Any], iterations: int) -> StepReport:
        """The defects of the inputs ``used`` against the source values in ``outputs``."""
        defects, residual = [0.0] * len(self.links), 0.0
        for i, slave, variable in self._real:
            new = outputs[slave][variable]
            defect = abs(new - used[i])
            if defect:
                defects[i] = defect
                residual = max(residual, defect / max(self.scale[i], abs(new), abs(used[i])))
        return StepReport(residual, iterations, defects)
