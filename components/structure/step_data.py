"""The fixed data of the panel's compiled Newmark step, and the forces, loads and outputs of a
panel state (the δ rows of Eq. (2), docs/physics.md):

    f − C(taut) v − K(taut) d,   C = β_R (K_p + K_t),  K = K_p − 3n² M̃ + K_t(taut),
    load f_δ(δT) − M_δθ θ̈ − G_δθ θ̇ − K_δθ θ,   coupling torque −(M_θδ δ̈ + G_θδ δ̇ + K_θδ δ).

M̃ and K_free are banded sparse matrices plus the rank-one mass-centre term; slack tethers add
neither stiffness nor damping.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from components.banded import symmetric_band_matvec_pair, symmetric_band_quadratic_pair
from components.kernel_cache import kernel
from components.structure.tethers import is_taut, tether_tension, vertical_force

# the scalars at the head of ``panel_outputs``, in order; w and tension per tether follow
OUTPUT_SCALARS = ("torque_x", "torque_y", "torque_z", "max_tension", "slack_count",
                  "total_tether_force", "energy", "angular_momentum_x", "angular_momentum_y",
                  "angular_momentum_z")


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
    torque_rows: np.ndarray      # (3, N) Y = M_θδ + γh G_θδ + βh² K_θδ: τ of an increment δ̈
    # (11, N) [f(0); ∂f/∂δT; −M_θδ; G_θδ; −K_θδ]: the load f_δ(δT) − M_δθ θ̈ − G_δθ θ̇ −
    # K_δθ θ is Σ_c w_c row_c with the weights w = (1, δT, θ̈, θ̇, θ) (``load_weights``)
    load_rows: np.ndarray


@kernel
def internal_force(data: StepData, taut: np.ndarray, d: np.ndarray, v: np.ndarray
                   ) -> np.ndarray:
    """C(taut) v + K(taut) d [N, N m]; slack tethers add neither stiffness nor damping."""
    return add_tether_forces(data, taut, d, v, panel_force(data, d, v))


@kernel
def panel_force(data: StepData, d: np.ndarray, v: np.ndarray) -> np.ndarray:
    """β_R K_p v + K_free d: the forces without tethers."""
    force = np.empty(d.size)
    force[data.order] = symmetric_band_matvec_pair(data.damping_rows, v[data.order],
                                                   data.stiffness_rows, d[data.order])
    force += data.free_coef * np.dot(data.free_u, d) * data.free_u
    return force


@kernel
def add_tether_forces(data: StepData, taut, d, v, force) -> np.ndarray:
    """``force`` plus the taut tethers' k (β_R v + d) at their DOFs (a copy)."""
    force = force.copy()
    for t in range(data.tether_dofs.size):
        if taut[t]:
            k = data.tether_dofs[t]
            force[k] += data.tether_k[t] * (data.rayleigh_beta * v[k] + d[k])
    return force


@kernel
def panel_energy(data: StepData, d, v, theta, theta_dot, load) -> float:
    """The δ part of ½ ẋᵀMẋ + ½ xᵀKx − fᵀx [J]: ½ δ̇ᵀM̃δ̇ + θ̇ᵀM_θδ δ̇ + ½ δᵀK_δδ δ
    + θᵀK_θδ δ − f_δᵀ δ; slack tethers store nothing (K_δδ of the current taut set)."""
    taut = is_taut(d[data.tether_dofs])
    mass_vv, stiff_dd = symmetric_band_quadratic_pair(data.mass_rows, v[data.order],
                                                      data.stiffness_rows, d[data.order])
    mass_vv += data.mass_coef * np.dot(data.step_u, v) ** 2
    stiff_dd += data.free_coef * np.dot(data.free_u, d) ** 2
    for t in range(data.tether_dofs.size):
        if taut[t]:
            stiff_dd += data.tether_k[t] * d[data.tether_dofs[t]] ** 2
    return (0.5 * mass_vv + np.dot(theta_dot, data.mass_coupling @ v) + 0.5 * stiff_dd
            + np.dot(theta, data.stiff_coupling @ d) - np.dot(load, d))


@kernel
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


def load_weights(delta_T: float, theta, theta_dot, theta_ddot) -> np.ndarray:
    """The weights (1, δT [K], θ̈ [rad/s²], θ̇ [rad/s], θ [rad]) of ``StepData.load_rows``."""
    return np.array((1.0, delta_T, *theta_ddot, *theta_dot, *theta), dtype=np.float64)


@kernel
def external_load(data: StepData, weights: np.ndarray) -> np.ndarray:
    """f_δ(δT) − M_δθ θ̈ − G_δθ θ̇ − K_δθ θ [N, N m] of the ``load_weights``."""
    rows = data.load_rows
    out = np.zeros(rows.shape[1])
    for c in range(weights.size):
        row, f = rows[c], weights[c]
        if f != 0.0:
            for j in range(out.size):
                out[j] += f * row[j]
    return out


@kernel
def coupling_torque(data: StepData, d, v, a):
    """−(M_θδ δ̈ + G_θδ δ̇ + K_θδ δ) [N m] of a panel state (d, v, a), or of (N, k) columns
    of states."""
    return -(data.mass_coupling @ a + data.gyro_coupling @ v + data.stiff_coupling @ d)


@kernel
def energy_increments(data: StepData, d0, v0, d1, v1, delta_T0: float, delta_T1: float):
    """(dissipated [J], load work [J]) over one Newmark step from (d0, v0) to (d1, v1) with
    δT going from ``delta_T0`` to ``delta_T1`` [K]: the terms of average acceleration's exact
    energy balance (docs/physics.md §5) — Δdᵀ C(taut) v̄, the damping of the end's taut set,
    and −(f₁ − f₀)ᵀ(d₀ + d₁)/2, the work that the time-varying thermal load adds to an energy
    that holds −fᵀd."""
    taut = is_taut(d1[data.tether_dofs])
    damping = internal_force(data, taut, np.zeros(d1.size), 0.5 * (v0 + v1))
    work = -(delta_T1 - delta_T0) * 0.5 * np.dot(data.load_rows[1], d0 + d1)
    return np.dot(d1 - d0, damping), work
