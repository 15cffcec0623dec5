"""How a system is run: the algorithm and its settings, the communication step and the number
of steps, the solver (the FMUs through the master, or the components coupled directly), how
often the fields are recorded and, for a system on an orbit, its period."""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class RunSettings:
    """``algorithm`` (``schemes.ALGORITHMS``) with its ``extrapolation``, ``tolerance`` [1]
    and ``max_iterations``; the communication ``step`` [s] and the number of ``steps``; the
    ``solver`` (``cosim`` or ``monolithic``); ``fields_every`` [steps]; ``period`` [s] of the
    orbit when the system has one (the progress bar and the count of orbits)."""

    algorithm: str
    extrapolation: str
    tolerance: float
    max_iterations: int
    step: float
    steps: int
    solver: str = "cosim"
    fields_every: int = 12
    period: float | None = None

    @property
    def t_end(self) -> float:
        """The run's end [s] (from t0 = 0)."""
        return self.steps * self.step
