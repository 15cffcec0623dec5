"""The compiled Newmark step of the panel rows of Eq. (2) (docs/physics.md):

    S(taut) δ̈ = f − C(taut) ṽ − K(taut) d̃ − X θ̈ − G_δθ θ̇̃ − K_δθ θ̃,
    S = M̃ + γh C + βh² K,  X = M_δθ + γh G_δθ + βh² K_δθ,

with the taut set iterated until it agrees with the sign of w at the end of the step. The
attitude enters through its Newmark predictors θ̃, θ̇̃ and its end acceleration θ̈; for each
taut set the step exposes the affine map from θ̈ to the coupling torque,

    δ̈ = a₀ + B θ̈,  B = −S⁻¹ X,  τ = τ₀ + T θ̈,

which is what a solver coupling the attitude rows needs (``components.coupled``). Alone (the
Structure component), the attitude inputs are in the load and θ̈ = 0 in the map.

The phases: ``step_start`` (predictors, P₀⁻¹ of the right-hand side), per taut set
``taut_affine_map`` (the capacitance updated, a₀, τ₀, T) and ``taut_response`` (w at the end
for a given θ̈), and ``step_end`` (the full δ̈, the corrected state). Woodbury's identity and
the capacitance are ``woodbury``'s; the fixed data and the outputs ``step_data``'s.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from components.kernel_cache import kernel
from components.newmark import BETA, GAMMA, correct, predict
from components.structure.dense import (back_substitution, forward_substitution, gram,
                                        minus_weighted_rows, rows_dot, weighted_rows)
from components.structure.step_data import StepData, external_load, panel_force, panel_outputs
from components.structure.tethers import is_taut
from components.structure.woodbury import Compliance, capacitance, solve_factored, step_base

MAX_SLACK_ITERATIONS = 30

# status of a step
SETTLED, UNSETTLED, NOT_POSITIVE_DEFINITE = range(3)


class StepStart(NamedTuple):
    """What a step computes once, before its taut set is known."""

    d_p: np.ndarray      # predictors d̃, ṽ
    v_p: np.ndarray
    pull: np.ndarray     # (m,) each tether's pull k (β_R ṽ + d̃) at its DOF
    tau_p: np.ndarray    # (3,) the predictors' torque −(G_θδ ṽ + K_θδ d̃) [N m]
    y: np.ndarray        # P₀⁻¹ r_base: P₀'s own right-hand side, its taut tethers pulling
    y_w: np.ndarray      # y at the tether DOFs
    y_u: float           # u_S · y
    y_y: np.ndarray      # Y y (3,)
    w_p: np.ndarray      # w of the predictor d̃ at the tether DOFs


class TautMap(NamedTuple):
    """One taut set's capacitance and its affine map from θ̈ [rad/s²]:
    δ̈ = P(T)⁻¹ r − Σ_c λ_c aux_c + Z_M coef with λ = (s_x − s_c·θ̈, θ̈), and the coupling
    torque τ = τ₀ + T θ̈ [N m]."""

    members: np.ndarray  # the capacitance (``woodbury.capacitance``) of this taut set
    r_cap: np.ndarray
    f_cap: np.ndarray
    size: int
    q: np.ndarray        # −σ pull of the members
    f0: np.ndarray       # R⁻ᵀ of P₀⁻¹ r at the members
    s_x: float           # Sherman–Morrison coefficient of the rank-one term
    s_c: np.ndarray      # (3,) its dependence on θ̈
    tau0: np.ndarray     # (3,) torque at θ̈ = 0 [N m]
    t_matrix: np.ndarray  # (3, 3) ∂τ/∂θ̈ [kg m²]


@kernel
def step_start(data: StepData, comp: Compliance, d, v, a, h, load, theta_p, rate_p
               ) -> StepStart:
    """The predictors of a step of ``h`` [s] from (d, v, a), and P₀⁻¹ of its right-hand side
    under the end-of-step ``load`` [N] and the attitude predictors θ̃ [rad], θ̇̃ [rad/s]
    (zeros when the attitude terms are in the load)."""
    dofs = data.tether_dofs
    d_p, v_p = predict(d, v, a, h)
    r_free = load - panel_force(data, d_p, v_p)
    # − G_δθ θ̇̃ − K_δθ θ̃ = G_θδᵀ θ̇̃ − K_θδᵀ θ̃ (a zero weight changes nothing)
    r_free = minus_weighted_rows(r_free, data.gyro_coupling, -rate_p)
    r_free = minus_weighted_rows(r_free, data.stiff_coupling, theta_p)
    pull = data.tether_k * (data.rayleigh_beta * v_p[dofs] + d_p[dofs])
    tau_p = -(rows_dot(data.gyro_coupling, v_p) + rows_dot(data.stiff_coupling, d_p))
    r_base = r_free.copy()
    if comp.sign < 0.0:
        for t in range(dofs.size):
            r_base[dofs[t]] -= pull[t]
    y = solve_factored(data, comp.u, r_base.reshape(1, -1))[0]
    return StepStart(d_p, v_p, pull, tau_p, y, y[dofs], np.dot(data.step_u, y),
                     rows_dot(data.torque_rows, y), d_p[dofs])


@kernel
def taut_affine_map(data: StepData, comp: Compliance, start: StepStart, members, r_cap,
                    f_cap, size, taut) -> tuple[TautMap, bool]:
    """The capacitance of the taut set ``taut`` updated from the given one, and the step's
    affine map for it (``TautMap``); False if the capacitance lost definiteness.

    Every solution is (a P₀⁻¹ vector) + Z_M (coefficients): the right-hand side
    r(T) = r_base − σ E_M pull_M gives P₀⁻¹ r(T) = y + Z_M q, q = −σ pull_M, and
    P(T)⁻¹ b = P₀⁻¹ b − σ Z_M C⁻¹ (P₀⁻¹ b)_M; C⁻¹'s bilinear forms are dot products of
    forward solutions R⁻ᵀ b (the border's, F, kept with C)."""
    sign = comp.sign
    members, r_cap, f_cap, size, ok = capacitance(data, comp, members, r_cap, f_cap, size,
                                                  taut if sign > 0.0 else ~taut)
    active = members[:size]
    q = -sign * start.pull[active]
    f0 = forward_substitution(r_cap, start.y_w[active]
                              + weighted_rows(comp.z_w, active, q)[active])
    ff, ff0 = gram(f_cap, f0)
    ff, ff0 = sign * ff, sign * ff0
    bq = weighted_rows(comp.border, active, q)   # Bᵀ q: border 4 is u_S, 5–7 Y
    c_s = data.step_coef
    x_u = start.y_u + bq[4] - ff0[4]             # u_S · x, x = P(T)⁻¹ r(T)
    au_u = comp.aux_u[0] - ff[4, 0]              # u_S · P(T)⁻¹ u_S
    s_x = c_s * x_u / (1.0 + c_s * au_u)         # Sherman–Morrison: a₀ = x − s_x au
    # B_c = −(X_c − s_c au): Y B, and the torque affine in θ̈
    t_matrix, s_c, au_y, x_y = np.empty((3, 3)), np.empty(3), np.empty(3), np.empty(3)
    for e in range(3):
        x_y[e] = start.y_y[e] + bq[5 + e] - ff0[5 + e]
        au_y[e] = comp.aux_y[0, e] - ff[5 + e, 0]
    for c in range(3):
        s_c[c] = c_s * (comp.aux_u[c + 1] - ff[4, c + 1]) / (1.0 + c_s * au_u)
        for e in range(3):                                  # −Y B_c
            t_matrix[e, c] = comp.aux_y[c + 1, e] - ff[5 + e, c + 1] - s_c[c] * au_y[e]
    tau0 = start.tau_p - (x_y - s_x * au_y)
    return TautMap(members, r_cap, f_cap, size, q, f0, s_x, s_c, tau0, t_matrix), ok


@kernel
def map_weights(taut_map: TautMap, theta_ddot) -> np.ndarray:
    """λ = (s_x − s_c·θ̈, θ̈): the weights of P₀⁻¹ [u_S; X] in δ̈ at the acceleration θ̈."""
    lam = np.empty(4)
    lam[0] = taut_map.s_x - np.dot(theta_ddot, taut_map.s_c)
    lam[1:] = theta_ddot
    return lam


@kernel
def taut_response(comp: Compliance, start: StepStart, taut_map: TautMap, lam, h):
    """(coef, δ̈ at the tether DOFs, the taut set of w at the end) of the map's weights λ:
    the end-of-step w decides the taut set; the full δ̈ waits until it has settled."""
    f_cap = taut_map.f_cap
    g = taut_map.f0.copy()
    for i in range(g.size):
        row = f_cap[i]
        g[i] -= lam[0] * row[0] + lam[1] * row[1] + lam[2] * row[2] + lam[3] * row[3]
    coef = taut_map.q - comp.sign * back_substitution(taut_map.r_cap, g)
    active = taut_map.members[:taut_map.size]
    acc_w = minus_weighted_rows(start.y_w, comp.aux_w, lam) \
        + weighted_rows(comp.z_w, active, coef)
    return coef, acc_w, is_taut(start.w_p + BETA * h * h * acc_w)


@kernel
def step_end(data: StepData, comp: Compliance, start: StepStart, taut_map: TautMap, lam,
             coef, acc_w, h):
    """(d, v, δ̈) at the end of the step from the settled taut set's solution."""
    active = taut_map.members[:taut_map.size]
    acc = minus_weighted_rows(start.y, comp.aux, lam) + weighted_rows(comp.z, active, coef)
    acc[data.tether_dofs] = acc_w    # the values that decided: w at the end agrees with the set
    d1, v1 = correct(start.d_p, start.v_p, acc, h)
    return d1, v1, acc


@kernel
def attitude_correction(taut_map: TautMap, response, previewed) -> np.ndarray:
    """Δ [rad/s²]: the change of the attitude's end acceleration from its preview under this
    taut set's torque, when the attitude answers a torque linearly, θ̈ = θ̈* + S (τ − τ*):
    Δ = S (τ₀ + T Δ − τ*), i.e. (I − S T) Δ = S (τ₀ − τ*). ``response`` S [rad/(s² N m)],
    ``previewed`` τ* [N m]; S = 0 (a prescribed attitude) gives Δ = 0 exactly."""
    if not np.any(response != 0.0):
        return np.zeros(3)
    return np.linalg.solve(np.eye(3) - response @ taut_map.t_matrix,
                           response @ (taut_map.tau0 - previewed))


@kernel
def panel_step(data: StepData, comps, d, v, a, h, load, base, members, r_cap, f_cap, size,
               response, previewed):
    """One Newmark step of ``h`` [s] under the end-of-step ``load`` [N] (the attitude terms
    in it, at the attitude's end values), the taut set iterated.

    ``comps``: the all-slack and the all-taut ``Compliance``; (base, members, r_cap, f_cap,
    size): the base and the capacitance the last step ended with (``woodbury.step_base``).
    ``response`` S (3, 3) [rad/(s² N m)] and ``previewed`` τ* (3,) [N m]: the attitude's
    linear answer to the coupling torque, θ̈ = θ̈* + S (τ − τ*) about the end values in the
    load; inside the taut-set iteration the step then solves the attitude's correction Δ
    with the panel (``attitude_correction``; Newmark-consistent: θ + βh²Δ, θ̇ + γhΔ, θ̈ + Δ).
    S = 0: the attitude is prescribed. Returns (d, v, a, base, members, r_cap, f_cap, size,
    Δ, status). A taut set still alternating after ``MAX_SLACK_ITERATIONS`` (a tether whose
    end w changes sign with its own state) keeps the last solution, UNSETTLED.
    """
    base, members, r_cap, f_cap, size = step_base(comps, base, members, r_cap, f_cap, size)
    comp = comps[base]
    zero = np.zeros(3)
    start = step_start(data, comp, d, v, a, h, load, zero, zero)
    taut = is_taut(start.w_p)
    delta = zero
    for iteration in range(MAX_SLACK_ITERATIONS):
        taut_map, ok = taut_affine_map(data, comp, start, members, r_cap, f_cap, size, taut)
        members, r_cap, f_cap, size = taut_map.members, taut_map.r_cap, taut_map.f_cap, \
            taut_map.size
        if not ok:
            return d, v, a, base, members, r_cap, f_cap, size, delta, NOT_POSITIVE_DEFINITE
        delta = attitude_correction(taut_map, response, previewed)
        lam = map_weights(taut_map, delta)
        coef, acc_w, new_taut = taut_response(comp, start, taut_map, lam, h)
        settled = np.array_equal(new_taut, taut)
        if not settled and iteration < MAX_SLACK_ITERATIONS - 1:
            taut = new_taut
            continue
        d, v, a = step_end(data, comp, start, taut_map, lam, coef, acc_w, h)
        return (d, v, a, base, members, r_cap, f_cap, size, delta,
                SETTLED if settled else UNSETTLED)
    return d, v, a, base, members, r_cap, f_cap, size, delta, UNSETTLED


@kernel
def panel_step_outputs(data: StepData, comps, d, v, a, h, weights, extra_load, base, members,
                       r_cap, f_cap, size, response, previewed):
    """``panel_step`` under the load of the end-of-step ``load_weights`` plus ``extra_load``
    [N, N m] (the radiation pressure's, held over the step), with the attitude's ``response``,
    then ``panel_outputs`` of its end state at the attitude it ended with, in one call while
    the state is in cache: (d, v, a, base, members, r_cap, f_cap, size, Δ, status, outputs)."""
    d, v, a, base, members, r_cap, f_cap, size, delta, status = panel_step(
        data, comps, d, v, a, h, external_load(data, weights) + extra_load, base, members,
        r_cap, f_cap, size, response, previewed)
    thermal = external_load(data, weights[:2])
    theta = weights[8:11] + BETA * h * h * delta
    theta_dot = weights[5:8] + GAMMA * h * delta
    return (d, v, a, base, members, r_cap, f_cap, size, delta, status,
            panel_outputs(data, d, v, a, theta, theta_dot, thermal))
