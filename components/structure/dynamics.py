"""Implicit time integration of the panel under prescribed attitude motion (Eq. 2, δ rows).

    M̃ δ̈ + C δ̇ + K_δδ(taut) δ = f_δ(δT) − M_δθ θ̈ − G_δθ θ̇ − K_δθ θ,   C = β (K_p + K_t)

Newmark average acceleration (``components.newmark``). Each step enforces the equation at its end,
with the attitude inputs held at their end-of-step values, so a master that iterates the
attitude to convergence reproduces the monolithic Newmark solution. The taut set is resolved
inside each step (it must agree with the sign of w at the end of the step); factorisations are
cached per taut set.
"""
from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from components.linalg import DiagonalFamily, RankOneUpdated
from components.newmark import BETA, GAMMA, correct, predict
from components.structure.floating_frame import N_ATTITUDE, FloatingFrameModel

_CACHE_SIZE = 256
_MAX_SLACK_ITERATIONS = 30


@dataclass
class PanelState:
    """δ [m, rad], δ̇ [m/s, rad/s], δ̈ [m/s², rad/s²] on the panel DOFs."""

    d: np.ndarray
    v: np.ndarray
    a: np.ndarray

    def copy(self) -> "PanelState":
        return PanelState(self.d.copy(), self.v.copy(), self.a.copy())


class PanelDynamics:
    """The δ rows of Eq. (2) with their attitude coupling, stepped by Newmark."""

    def __init__(self, model: FloatingFrameModel, rayleigh_beta: float):
        self.model, self.rayleigh_beta = model, float(rayleigh_beta)
        panel, p = np.arange(N_ATTITUDE, model.n_dofs), slice(N_ATTITUDE, None)
        slack = np.zeros(model.tethers.stiffness.shape, dtype=bool)
        stiff_free = model.stiffness(slack)
        self.mass = model.mass.restrict(panel)                 # M̃ (sparse + rank one)
        self.stiff_free = stiff_free.restrict(panel)           # K_p − 3n² M̃, no tethers
        self.mass_coupling = model.mass.sparse[p, :N_ATTITUDE].toarray()     # M_δθ
        self.gyro_coupling = model.gyroscopic[p, :N_ATTITUDE].toarray()      # G_δθ
        self.stiff_coupling = stiff_free.sparse[p, :N_ATTITUDE].toarray()    # K_δθ
        self.tether_dofs = model.tether_dofs - N_ATTITUDE
        self.load_tidal = model.load(0.0)[p]
        self.load_per_kelvin = model.load(1.0)[p] - self.load_tidal
        self._factors: OrderedDict[bytes, object] = OrderedDict()
        self._bases: dict = {}      # h -> DiagonalFamily of the step matrix; 'mass' -> M̃

    def _tether_k(self, taut: np.ndarray) -> np.ndarray:
        return np.where(taut, self.model.tethers.stiffness, 0.0).ravel()

    def _with_tethers(self, matrix_times_x: np.ndarray, taut, x, scale=1.0) -> np.ndarray:
        matrix_times_x[self.tether_dofs] += scale * self._tether_k(taut) * x[self.tether_dofs]
        return matrix_times_x

    def damping_times(self, taut: np.ndarray, v: np.ndarray) -> np.ndarray:
        """C(taut) v = β (K_p + K_t) v [N]; slack tethers add no damping."""
        return self.rayleigh_beta * self._with_tethers(self.model.K_p @ v, taut, v)

    def stiffness_times(self, taut: np.ndarray, d: np.ndarray) -> np.ndarray:
        """K_δδ(taut) d [N]."""
        return self._with_tethers(self.stiff_free @ d, taut, d)

    def external_load(self, delta_T: float, theta, theta_dot, theta_ddot) -> np.ndarray:
        """f_δ(δT) − M_δθ θ̈ − G_δθ θ̇ − K_δθ θ [N, N m]."""
        return (self.load_tidal + delta_T * self.load_per_kelvin
                - self.mass_coupling @ theta_ddot - self.gyro_coupling @ theta_dot
                - self.stiff_coupling @ theta)

    def coupling_torque(self, state: PanelState) -> np.ndarray:
        """Generalised force of the panel on the angles, −(M_θδ δ̈ + G_θδ δ̇ + K_θδ δ) [N m].

        M and K are symmetric and G skew, so M_θδ = M_δθᵀ, G_θδ = −G_δθᵀ, K_θδ = K_δθᵀ.
        """
        return -(self.mass_coupling.T @ state.a - self.gyro_coupling.T @ state.v
                 + self.stiff_coupling.T @ state.d)

    def energy(self, state: PanelState, theta, theta_dot, delta_T: float) -> float:
        """The δ part of ½ ẋᵀMẋ + ½ xᵀKx − fᵀx [J]: ½ δ̇ᵀM̃δ̇ + θ̇ᵀM_θδ δ̇ + ½ δᵀK_δδ δ
        + θᵀK_θδ δ − f_δᵀ δ; slack tethers store nothing (K_δδ of the current taut set)."""
        d, v = state.d, state.v
        taut = self.taut(d)
        f = self.load_tidal + delta_T * self.load_per_kelvin
        return float(0.5 * v @ (self.mass @ v) + theta_dot @ (self.mass_coupling.T @ v)
                     + 0.5 * d @ self.stiffness_times(taut, d)
                     + theta @ (self.stiff_coupling.T @ d) - f @ d)

    def angular_momentum(self, state: PanelState) -> np.ndarray:
        """Relative angular momentum of the panel, h = M_θδ δ̇ = (−C_y δ̇, C_x δ̇, 0) [N m s]."""
        return self.mass_coupling.T @ state.v

    def taut(self, d: np.ndarray) -> np.ndarray:
        """Taut set (nx + 1, ny + 1) of the panel displacement ``d``."""
        w = d[self.tether_dofs].reshape(self.model.tethers.stiffness.shape)
        return self.model.tethers.is_taut(w)

    def acceleration(self, d: np.ndarray, v: np.ndarray, load: np.ndarray) -> np.ndarray:
        """δ̈ = M̃⁻¹ (load − C v − K d) at one instant (the consistent initial acceleration)."""
        taut = self.taut(d)
        rhs = load - self.damping_times(taut, v) - self.stiffness_times(taut, d)
        return self._factor(taut, 0.0)(rhs)

    def _factor(self, taut: np.ndarray, h: float):
        """Solver of S = M̃ + γ h C(taut) + β h² K(taut), cached per (taut set, h).

        The family of one h (``DiagonalFamily``) makes a new taut set cheap: a banded
        Cholesky with the slack tethers' diagonal taken out, or a Woodbury downdate.
        """
        key = _key(taut, h)
        if key in self._factors:
            self._factors.move_to_end(key)
            return self._factors[key]
        if h == 0.0:
            solve = self._mass_solver()
        else:
            solve = self._all_taut(h).solver(~taut.ravel())
        self._factors[key] = solve
        if len(self._factors) > _CACHE_SIZE:
            self._factors.popitem(last=False)
        return solve

    def _mass_solver(self):
        if "mass" not in self._bases:
            self._bases["mass"] = self.mass.factorize()
        return self._bases["mass"]

    def _all_taut(self, h: float) -> DiagonalFamily:
        if h not in self._bases:
            c_h, k_h = GAMMA * h * self.rayleigh_beta, BETA * h * h
            n = self.mass.shape[0]
            k_tether = (c_h + k_h) * self.model.tethers.stiffness.ravel()
            tethers = sp.csr_matrix((k_tether, (self.tether_dofs, self.tether_dofs)),
                                    shape=(n, n))
            sparse = self.mass.sparse + c_h * self.model.K_p + k_h * self.stiff_free.sparse \
                + tethers
            matrix = RankOneUpdated(sparse.tocsr(), self.mass.coef + k_h * self.stiff_free.coef,
                                    self.mass.u)
            self._bases[h] = DiagonalFamily(matrix, self.tether_dofs, k_tether)
        return self._bases[h]

    def step(self, state: PanelState, h: float, load: np.ndarray,
             couple=None) -> tuple[PanelState, bool]:
        """Advance one Newmark step of ``h`` [s] under the end-of-step ``load``.

        ``couple(solve, rhs, key)``, when given, returns δ̈ at the end of the step from the
        effective solver, the right-hand side without attitude terms (the monolithic solve
        adds the attitude there) and a key naming (taut set, h); by default δ̈ = solve(rhs).
        Returns the new state and whether the taut set settled (False: it still alternated
        after the iteration cap; the last solution is kept).
        """
        d_pred, v_pred = predict(state.d, state.v, state.a, h)
        taut = self.taut(d_pred)
        for _ in range(_MAX_SLACK_ITERATIONS):
            rhs = load - self.damping_times(taut, v_pred) - self.stiffness_times(taut, d_pred)
            solve = self._factor(taut, h)
            a = solve(rhs) if couple is None else couple(solve, rhs, _key(taut, h))
            d, v = correct(d_pred, v_pred, a, h)
            new_taut = self.taut(d)
            if np.array_equal(new_taut, taut):
                return PanelState(d, v, a), True
            taut = new_taut
        return PanelState(d, v, a), False


def _key(taut: np.ndarray, h: float) -> bytes:
    """Cache key of a (taut set, step) pair."""
    return taut.tobytes() + np.float64(h).tobytes()
