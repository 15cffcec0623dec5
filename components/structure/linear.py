"""The panel rows of Eq. (2) as a linear state-space model about a taut set
(docs/linearization.md §2):

    M̃ δ̈ + C δ̇ + K_δδ δ = f_T δT − M_δθ θ̈ − G_δθ θ̇ − K_δθ θ
    τ = −(M_θδ δ̈ + G_θδ δ̇ + K_θδ δ),  w = δ at the tether nodes,  tension = −k (l/l_v) w

with C = β (K_p + K_t) and K_δδ = K_p − 3n² M̃ + K_t of the taut set held, from the step's own
operators (``step_data.internal_force``, its load rows and coupling blocks): the matrices the
Newmark step solves, not a second copy of their formulas. States [δ, δ̇] [m, rad, m/s, rad/s];
inputs θ [rad], θ̇ [rad/s], θ̈ [rad/s²] per axis and δT [K]; outputs the coupling torque [N m],
w [m] and tension [N] at every tether node.
"""
from __future__ import annotations

import numpy as np

from components.linear import LinearModel
from components.structure.dynamics import PanelDynamics
from components.structure.step_data import internal_force

AXES = ("roll", "pitch", "yaw")
# the load rows' weights after the constant: δT, θ̈, θ̇, θ (``step_data.load_weights``)
INPUTS = (("temperature_difference",) + tuple(f"{a}_acceleration" for a in AXES)
          + tuple(f"{a}_rate" for a in AXES) + AXES)


def dof_names(dynamics: PanelDynamics) -> list[str]:
    """A name per panel DOF: ``w[i,j]`` at tether node (i, j), ``delta[k]`` elsewhere."""
    names = [f"delta[{k}]" for k in range(dynamics.mass.shape[0])]
    shape = dynamics.model.tethers.stiffness.shape
    for t, k in enumerate(dynamics.tether_dofs):
        names[k] = f"w[{t // shape[1]},{t % shape[1]}]"
    return names


def panel_matrices(dynamics: PanelDynamics, taut: np.ndarray) -> tuple[np.ndarray, ...]:
    """(M̃, C, K_δδ) dense of the taut set ``taut`` (nx + 1, ny + 1) [kg, N s/m, N/m and their
    rotational kin], the columns of the step's internal force C v + K d."""
    data, flat = dynamics.step_data(0.0), np.ravel(taut)
    n = dynamics.mass.shape[0]
    zero, unit = np.zeros(n), np.eye(n)
    stiffness = np.column_stack([internal_force(data, flat, unit[j], zero) for j in range(n)])
    damping = np.column_stack([internal_force(data, flat, zero, unit[j]) for j in range(n)])
    return dynamics.mass.toarray(), damping, stiffness


def panel_linear_model(dynamics: PanelDynamics, taut: np.ndarray) -> LinearModel:
    """The panel rows about the taut set ``taut`` (module docstring), in deviations."""
    data = dynamics.step_data(0.0)
    mass, damping, stiffness = panel_matrices(dynamics, taut)
    n = mass.shape[0]
    load = data.load_rows[1:].T                      # (N, 10): δT, θ̈, θ̇, θ
    solve = np.linalg.solve(mass, np.hstack([stiffness, damping, load]))
    m_k, m_c, m_l = solve[:, :n], solve[:, n:2 * n], solve[:, 2 * n:]
    a = np.block([[np.zeros((n, n)), np.eye(n)], [-m_k, -m_c]])
    b = np.vstack([np.zeros_like(m_l), m_l])
    # τ = −(M_θδ δ̈ + G_θδ δ̇ + K_θδ δ), δ̈ = −M̃⁻¹K δ − M̃⁻¹C δ̇ + M̃⁻¹L u
    c_torque = np.hstack([-data.stiff_coupling + data.mass_coupling @ m_k,
                          -data.gyro_coupling + data.mass_coupling @ m_c])
    d_torque = -data.mass_coupling @ m_l
    tethers = dynamics.model.tethers
    gain = np.where(np.ravel(taut), -np.ravel(tethers.tether_tension(-np.ones(taut.shape))), 0.0)
    select = np.zeros((data.tether_dofs.size, 2 * n))
    select[np.arange(data.tether_dofs.size), data.tether_dofs] = 1.0
    shape = taut.shape
    nodes = [f"[{i},{j}]" for i in range(shape[0]) for j in range(shape[1])]
    names = dof_names(dynamics)
    states = tuple(names + [_rate(s) for s in names])
    outputs = (tuple(f"torque_{ax}" for ax in "xyz") + tuple(f"w{s}" for s in nodes)
               + tuple(f"tension{s}" for s in nodes))
    c = np.vstack([c_torque, select, gain[:, None] * select])
    d = np.vstack([d_torque, np.zeros((2 * len(nodes), len(INPUTS)))])
    return LinearModel(a, b, c, d, states, INPUTS, outputs)


def _rate(name: str) -> str:
    """``w_rate[i,j]`` of ``w[i,j]``: the name of a DOF's rate."""
    base, bracket, index = name.partition("[")
    return f"{base}_rate{bracket}{index}"
