"""Linear state-space models of components about an operating point (docs/linearization.md).

A component that can be linearised offers ``linear_model()``: after ``initialize`` it returns
the ``LinearModel`` of its equations about its current state and inputs, in deviations from
them, named by its own ports — the inputs it takes as small signals and the outputs that are
linear in them (the others are held at the operating point). The orchestrator joins the
models of a system by its connections (``orchestrator.run.linearize``); no component knows
another's.

    continuous (dt = 0):  ẋ = A x + B u,          y = C x + D u
    discrete (dt > 0):    x[k+1] = A x[k] + B u[k], y[k] = C x[k] + D u[k]  (period dt [s])

Every module of components/ is imported in every FMU (``fmus.facade``): scipy.signal, whose
import made one C-host run in five of an FMU crash (SIGSEGV, measured on the Attitude FMU),
is therefore not used here nor in any component; the hold is the exponential of
[[A, B], [0, 0]] dt (scipy.linalg).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg


@dataclass(frozen=True)
class LinearModel:
    """A, B, C, D with the names of the states, inputs and outputs, the period ``dt`` [s] (0:
    continuous) and the operating point: states ``x0``, inputs ``u0``, outputs ``y0``, and
    ``dx0`` the state's rate there (discrete: its change over a sample), 0 at an
    equilibrium."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    dt: float = 0.0
    x0: np.ndarray | None = None
    u0: np.ndarray | None = None
    y0: np.ndarray | None = None
    dx0: np.ndarray | None = None

    def __post_init__(self):
        n, m, p = len(self.states), len(self.inputs), len(self.outputs)
        for name, value, shape in (("A", self.A, (n, n)), ("B", self.B, (n, m)),
                                   ("C", self.C, (p, n)), ("D", self.D, (p, m)),
                                   ("x0", self.x0, (n,)), ("u0", self.u0, (m,)),
                                   ("y0", self.y0, (p,)), ("dx0", self.dx0, (n,))):
            value = np.zeros(shape) if value is None else np.asarray(value, dtype=float)
            if value.shape != shape:
                raise ValueError(f"LinearModel: {name} has shape {value.shape}, expected "
                                 f"{shape} for {n} states, {m} inputs, {p} outputs")
            object.__setattr__(self, name, value)
        if not (np.isfinite(self.dt) and self.dt >= 0.0):
            raise ValueError(f"LinearModel: dt = {self.dt!r} s: must be >= 0 (0: continuous)")

    def discretized(self, dt: float) -> "LinearModel":
        """The continuous model sampled every ``dt`` [s] with its inputs held between the
        samples (zero-order hold, exact: the matrix exponential of [[A, B], [0, 0]] dt)."""
        if self.dt:
            raise ValueError(f"LinearModel: already discrete (dt = {self.dt!r} s)")
        n, m = self.B.shape
        augmented = np.zeros((n + m, n + m))
        augmented[:n, :n], augmented[:n, n:] = self.A, self.B
        held = scipy.linalg.expm(augmented * dt)
        return LinearModel(held[:n, :n], held[:n, n:], self.C, self.D, self.states,
                           self.inputs, self.outputs, float(dt), self.x0, self.u0, self.y0,
                           dt * self.dx0)

    def poles(self) -> np.ndarray:
        """The eigenvalues of A as continuous-time poles s [1/s]: those of A, or ln z / dt of
        a discrete model (the principal branch: |Im s| ≤ π/dt)."""
        z = np.linalg.eigvals(self.A)
        if not self.dt:
            return z
        return np.log(z.astype(complex)) / self.dt
