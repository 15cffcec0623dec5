"""The compiled Newmark step of the panel rows of Eq. (2), alone or with the attitude rows.

    S(taut) δ̈ = f − C(taut) ṽ − K(taut) d̃ [− M_δθ θ̈ − G_δθ θ̇ − K_δθ θ],
    S = M̃ + γh C + βh² K,  C = β_R (K_p + K_t),  M̃ and K sparse plus the rank-one mass-centre term

with the taut set iterated until it agrees with the sign of w at the end of the step. The step
matrix is kept as a banded Cholesky factor of its sparse part (``components.banded``), updated
by one rank-one update per tether that changes state, with Sherman–Morrison for the rank-one
term. Coupled with the attitude (the monolithic solve), δ̈ = a₀ + B θ̈ with B = −S⁻¹ X,
X = M_δθ + γh G_δθ + βh² K_δθ, the coupling torque is affine in θ̈ and the three attitude rows
are solved by Newton (``coupled_attitude_acceleration``). Compiled with numba: at 720 DOFs the
per-call overhead of numpy and scipy would be most of a step.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from components.attitude.dynamics import DIVERGED, SINGULAR, coupled_attitude_acceleration
from components.banded import (cho_solve_banded, cholesky_banded, symmetric_band_matvec,
                               update_diagonal)
from components.newmark import BETA, GAMMA, correct, predict
from components.structure.tethers import is_taut, tether_tension, vertical_force

_MAX_SLACK_ITERATIONS = 30
_REFRESH = 2000        # rank-one updates of a factor before it is factorised afresh

# the scalars at the head of ``panel_outputs``, in order; w and tension per tether follow
OUTPUT_SCALARS = ("torque_x", "torque_y", "torque_z", "max_tension", "slack_count",
                  "total_tether_force", "energy", "angular_momentum_x", "angular_momentum_y",
                  "angular_momentum_z")

# status of a step
SETTLED, UNSETTLED, NOT_POSITIVE_DEFINITE, ATTITUDE_SINGULAR, ATTITUDE_DIVERGED = range(5)


class StepData(NamedTuple):
    """The fixed data of the step matrix of one h, in the panel's DOF order unless noted."""

    order: np.ndarray            # band order of the DOFs; the band matrices below use it
    mass_rows: np.ndarray        # M̃ (sparse part), band rows layout
    mass_coef: float             # M̃'s rank-one term c_M u uᵀ (u = step_u)
    damping_rows: np.ndarray     # β_R K_p
    stiffness_rows: np.ndarray   # K_free = K_p − 3n² M̃ without tethers (sparse part)
    free_coef: float             # K_free's rank-one term c_K u uᵀ
    free_u: np.ndarray
    tether_dofs: np.ndarray      # (m,)
    tether_band: np.ndarray      # (m,) the tether DOFs' positions in the band order
    tether_k: np.ndarray         # (m,) vertical stiffness [N/m]
    tether_length: np.ndarray    # (m,) natural length l [m]
    vertical_length: float       # l_v [m]
    rayleigh_beta: float         # β_R [s]
    rows: np.ndarray             # S(all taut) sparse part
    step_k: np.ndarray           # (m,) (γh β_R + βh²) k: a tether's share of S's diagonal
    step_coef: float             # S's rank-one term c_S u uᵀ
    step_u: np.ndarray
    fixed: np.ndarray            # (3, N) Xᵀ: the attitude columns of the step
    # the attitude rows' coupling blocks (3, N): M_θδ = M_δθᵀ, G_θδ = −G_δθᵀ, K_θδ = K_δθᵀ
    # (M and K symmetric, G skew)
    mass_coupling: np.ndarray
    gyro_coupling: np.ndarray
    stiff_coupling: np.ndarray


@njit(cache=True)
def internal_force(data: StepData, taut: np.ndarray, d: np.ndarray, v: np.ndarray
                   ) -> np.ndarray:
    """C(taut) v + K(taut) d [N, N m]; slack tethers add neither stiffness nor damping."""
    return _add_tethers(data, taut, d, v, _panel_force(data, d, v))


@njit(cache=True)
def _panel_force(data: StepData, d: np.ndarray, v: np.ndarray) -> np.ndarray:
    """β_R K_p v + K_free d: the forces without tethers."""
    force = np.empty(d.size)
    force[data.order] = (symmetric_band_matvec(data.damping_rows, v[data.order])
                         + symmetric_band_matvec(data.stiffness_rows, d[data.order]))
    force += data.free_coef * np.dot(data.free_u, d) * data.free_u
    return force


@njit(cache=True)
def _add_tethers(data: StepData, taut, d, v, force) -> np.ndarray:
    """``force`` plus the taut tethers' k (β_R v + d) at their DOFs (a copy)."""
    force = force.copy()
    for t in range(data.tether_dofs.size):
        if taut[t]:
            k = data.tether_dofs[t]
            force[k] += data.tether_k[t] * (data.rayleigh_beta * v[k] + d[k])
    return force


@njit(cache=True)
def panel_energy(data: StepData, d, v, theta, theta_dot, load) -> float:
    """The δ part of ½ ẋᵀMẋ + ½ xᵀKx − fᵀx [J]: ½ δ̇ᵀM̃δ̇ + θ̇ᵀM_θδ δ̇ + ½ δᵀK_δδ δ
    + θᵀK_θδ δ − f_δᵀ δ; slack tethers store nothing (K_δδ of the current taut set)."""
    taut = is_taut(d[data.tether_dofs])
    vp, dp = v[data.order], d[data.order]
    mass_vv = np.dot(vp, symmetric_band_matvec(data.mass_rows, vp)) \
        + data.mass_coef * np.dot(data.step_u, v) ** 2
    stiff_dd = np.dot(dp, symmetric_band_matvec(data.stiffness_rows, dp)) \
        + data.free_coef * np.dot(data.free_u, d) ** 2
    for t in range(data.tether_dofs.size):
        if taut[t]:
            stiff_dd += data.tether_k[t] * d[data.tether_dofs[t]] ** 2
    return (0.5 * mass_vv + np.dot(theta_dot, data.mass_coupling @ v) + 0.5 * stiff_dd
            + np.dot(theta, data.stiff_coupling @ d) - np.dot(load, d))


@njit(cache=True)
def panel_outputs(data: StepData, d, v, a, theta, theta_dot, load) -> np.ndarray:
    """The Structure's outputs of a state, flat (``OUTPUT_SCALARS``): torque (3) [N m], max
    tension [N], slack count, total vertical tether force [N], energy [J], relative angular
    momentum M_θδ δ̇ (3) [N m s]; then w (m) [m] and tension (m) [N] at the tether nodes."""
    w = d[data.tether_dofs]
    tension = tether_tension(w, data.tether_k, data.tether_length, data.vertical_length)
    m = w.size
    out = np.empty(len(OUTPUT_SCALARS) + 2 * m)
    out[:3] = coupling_torque(data, d, v, a)
    out[3] = tension.max()
    out[4] = m - np.count_nonzero(is_taut(w))
    out[5] = vertical_force(w, data.tether_k).sum()
    out[6] = panel_energy(data, d, v, theta, theta_dot, load)
    out[7:10] = data.mass_coupling @ v
    out[10:10 + m] = w
    out[10 + m:] = tension
    return out


@njit(cache=True)
def coupling_torque(data: StepData, d, v, a):
    """−(M_θδ δ̈ + G_θδ δ̇ + K_θδ δ) [N m] of a panel state (d, v, a), or of (N, k) columns
    of states."""
    return -(data.mass_coupling @ a + data.gyro_coupling @ v + data.stiff_coupling @ d)


@njit(cache=True)
def _solve(data: StepData, u: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """P⁻¹ of the rows of ``rhs`` (k, N), P the factored sparse part, in the DOF order."""
    k, n = rhs.shape
    permuted = np.empty((k, n))
    for c in range(k):
        permuted[c] = rhs[c][data.order]
    y = cho_solve_banded(u, permuted)
    out = np.empty((k, n))
    for c in range(k):
        out[c][data.order] = y[c]
    return out


@njit(cache=True)
def _rank_one(data: StepData, y_u: np.ndarray, y: np.ndarray) -> np.ndarray:
    """(P + c u uᵀ)⁻¹ b from y = P⁻¹ b (Sherman–Morrison)."""
    sm = data.step_coef / (1.0 + data.step_coef * np.dot(data.step_u, y_u))
    return y - y_u * (sm * np.dot(data.step_u, y))


@njit(cache=True)
def refactor(data: StepData, removed: np.ndarray) -> tuple[np.ndarray, bool]:
    """A fresh factor of S with the tethers ``removed`` (slack) taken out of the diagonal."""
    rows = data.rows.copy()
    for t in range(removed.size):
        if removed[t]:
            rows[data.tether_band[t], 0] -= data.step_k[t]
    return cholesky_banded(rows)


@njit(cache=True)
def _factor(data: StepData, u, removed, updates, aux, want, coupled):
    """The factor of the slack set ``want`` from that of ``removed`` (rank-one updates, or a
    fresh factorisation after _REFRESH of them or a failed downdate), with ``aux`` the solutions
    P⁻¹ [u; X] that the step needs; (u, removed, updates, aux, ok)."""
    differ = np.flatnonzero(want != removed)
    rows_needed = 4 if coupled else 1
    if differ.size == 0 and aux.shape[0] >= rows_needed:
        return u, removed, updates, aux, True
    if differ.size:
        ok = False
        if updates + differ.size <= _REFRESH:
            positions = data.tether_band[differ]
            changes = np.where(want[differ], -data.step_k[differ], data.step_k[differ])
            new_u, ok = update_diagonal(u, positions, changes)
            updates += differ.size
        if not ok:
            new_u, ok = refactor(data, want)
            updates = 0
            if not ok:
                return u, removed, updates, aux, False
        u, removed = new_u, want.copy()
    rhs = np.empty((rows_needed, data.step_u.size))
    rhs[0] = data.step_u
    if coupled:
        rhs[1:] = data.fixed
    return u, removed, updates, _solve(data, u, rhs), True


@njit(cache=True)
def panel_step(data: StepData, d, v, a, h, load, u, removed, updates, aux,
               coupled, theta_p, rate_p, inertia, orbit_rate, theta_ddot):
    """One Newmark step of ``h`` [s] under the end-of-step ``load`` [N].

    Coupled: ``theta_p``, ``rate_p`` are the attitude predictors, ``theta_ddot`` the last θ̈
    (Newton's start), ``inertia`` the principal moments [kg m²]. Returns (d, v, a, u, removed,
    updates, aux, θ̈, torque, status): the factor state for the next step, and for a coupled
    step θ̈ [rad/s²] and the coupling torque [N m] at its end.
    """
    d_p, v_p = predict(d, v, a, h)
    taut = is_taut(d_p[data.tether_dofs])
    a_theta, torque = theta_ddot.copy(), np.zeros(3)
    acc, d1, v1 = a, d, v
    panel_force = _panel_force(data, d_p, v_p)
    for _ in range(_MAX_SLACK_ITERATIONS):
        u, removed, updates, aux, ok = _factor(data, u, removed, updates, aux, ~taut, coupled)
        if not ok:
            return d, v, a, u, removed, updates, aux, a_theta, torque, NOT_POSITIVE_DEFINITE
        rhs = load - _add_tethers(data, taut, d_p, v_p, panel_force)
        if coupled:
            # − G_δθ θ̇ − K_δθ θ = G_θδᵀ θ̇ − K_θδᵀ θ
            rhs += rate_p @ data.gyro_coupling - theta_p @ data.stiff_coupling
        solved = _solve(data, u, rhs.reshape(1, -1))
        a0 = _rank_one(data, aux[0], solved[0])
        if coupled:
            b = np.empty((a0.size, 3))        # B = −S⁻¹ X
            for c in range(3):
                b[:, c] = -_rank_one(data, aux[0], aux[c + 1])
            d0, v0 = correct(d_p, v_p, a0, h)
            tau0 = coupling_torque(data, d0, v0, a0)
            # the torque is affine in θ̈; T of the state increment (βh² B, γh B, B)
            t_matrix = coupling_torque(data, BETA * h * h * b, GAMMA * h * b, b)
            a_theta, status = coupled_attitude_acceleration(
                theta_p, rate_p, h, tau0, t_matrix, inertia[0], inertia[1], inertia[2],
                orbit_rate, theta_ddot)
            if status == SINGULAR:
                return d, v, a, u, removed, updates, aux, a_theta, torque, ATTITUDE_SINGULAR
            if status == DIVERGED:
                return d, v, a, u, removed, updates, aux, a_theta, torque, ATTITUDE_DIVERGED
            acc = a0 + b @ a_theta
            torque = tau0 + t_matrix @ a_theta
        else:
            acc = a0
        d1, v1 = correct(d_p, v_p, acc, h)
        new_taut = is_taut(d1[data.tether_dofs])
        if np.array_equal(new_taut, taut):
            return d1, v1, acc, u, removed, updates, aux, a_theta, torque, SETTLED
        taut = new_taut
    return d1, v1, acc, u, removed, updates, aux, a_theta, torque, UNSETTLED
