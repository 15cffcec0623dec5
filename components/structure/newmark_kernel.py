"""The compiled Newmark step of the panel rows of Eq. (2), alone or with the attitude rows.

    S(taut) δ̈ = f − C(taut) ṽ − K(taut) d̃ [− M_δθ θ̈ − G_δθ θ̇ − K_δθ θ],
    S = M̃ + γh C + βh² K,  C = β_R (K_p + K_t),  M̃ and K sparse plus the rank-one mass-centre term

with the taut set iterated until it agrees with the sign of w at the end of the step.

A taut set changes in most steps, a few tethers at a time (5.5 a step on average in the Fig.
16 run), each changing one diagonal entry of S. So S is never refactorised. Its sparse part
with every tether slack, P₀, is factored once per h (banded Cholesky, ``components.banded``)
together with its responses to a unit pull at each tether DOF, Z = P₀⁻¹ E (the
``Compliance``). A taut set T then solves by Woodbury's identity,

    P(T)⁻¹ = P₀⁻¹ − Z_T C⁻¹ Z_Tᵀ,   C = K_T⁻¹ + E_Tᵀ Z_T   (K_T: the tethers' share of S),

with the dense Cholesky factor of the capacitance C kept from step to step: a tether going
slack deletes its row and column, one going taut appends them, O(|T|²) each
(``capacitance``). Sherman–Morrison adds the rank-one term.

Coupled with the attitude (the monolithic solve), δ̈ = a₀ + B θ̈ with B = −S⁻¹ X,
X = M_δθ + γh G_δθ + βh² K_δθ: the compliance keeps P₀⁻¹ X, the coupling torque is affine in
θ̈ and the three attitude rows are solved by Newton (``coupled_attitude_acceleration``); C⁻¹
enters only through dot products of forward solutions R⁻ᵀ b (C = RᵀR), those of the fixed
right-hand sides carried along with R. Compiled with numba: at 720 DOFs the per-call overhead
of numpy and scipy would be most of a step (``coupled_steps`` compiles the monolithic time
loop too).
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from components.attitude.dynamics import DIVERGED, SINGULAR, coupled_attitude_acceleration
from components.banded import (cho_solve_banded, cholesky_banded, symmetric_band_matvec_pair,
                               symmetric_band_quadratic_pair)
from components.newmark import BETA, correct, predict
from components.structure.tethers import is_taut, tether_tension, vertical_force

_MAX_SLACK_ITERATIONS = 30
_ROOM = 16             # spare rows and columns of a capacitance's arrays
_SWITCH = 0.6          # share of differing tethers above which a step changes base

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
    torque_rows: np.ndarray      # (3, N) Y = M_θδ + γh G_θδ + βh² K_θδ: τ of an increment δ̈
    # (11, N) [f(0); ∂f/∂δT; −M_θδ; G_θδ; −K_θδ]: the load f_δ(δT) − M_δθ θ̈ − G_δθ θ̇ −
    # K_δθ θ is Σ_c w_c row_c with the weights w = (1, δT, θ̈, θ̇, θ) (``load_weights``)
    load_rows: np.ndarray


class Compliance(NamedTuple):
    """P₀, S's sparse part with every tether slack (sign +1) or every tether taut (sign −1),
    factored, and its responses that every taut set reuses (one h)."""

    sign: float          # σ: P(T) = P₀ + σ Σ_{t ∈ M} κ_t e_t e_tᵀ, M the tethers unlike P₀'s
    u: np.ndarray        # banded Cholesky factor of P₀ (rows layout)
    z: np.ndarray        # (m, N) Z_t = P₀⁻¹ e_t: the response to a unit pull at tether t
    z_w: np.ndarray      # (m, m) W = Eᵀ P₀⁻¹ E: Z_t at the tether DOFs (symmetric)
    z_u: np.ndarray      # (m,) u_S · Z_t, u_S the rank-one vector of S
    z_y: np.ndarray      # (m, 3) Y Z_t
    aux: np.ndarray      # (4, N) P₀⁻¹ [u_S; X]
    aux_w: np.ndarray    # (4, m) aux at the tether DOFs
    aux_u: np.ndarray    # (4,) u_S · aux
    aux_y: np.ndarray    # (4, 3) (Y aux)ᵀ
    border: np.ndarray   # (m, 8) per tether: aux_w (4), z_u, z_y (3): C's right-hand sides


@njit(cache=True)
def internal_force(data: StepData, taut: np.ndarray, d: np.ndarray, v: np.ndarray
                   ) -> np.ndarray:
    """C(taut) v + K(taut) d [N, N m]; slack tethers add neither stiffness nor damping."""
    return _add_tethers(data, taut, d, v, _panel_force(data, d, v))


@njit(cache=True)
def _panel_force(data: StepData, d: np.ndarray, v: np.ndarray) -> np.ndarray:
    """β_R K_p v + K_free d: the forces without tethers."""
    force = np.empty(d.size)
    force[data.order] = symmetric_band_matvec_pair(data.damping_rows, v[data.order],
                                                   data.stiffness_rows, d[data.order])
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
    mass_vv, stiff_dd = symmetric_band_quadratic_pair(data.mass_rows, v[data.order],
                                                      data.stiffness_rows, d[data.order])
    mass_vv += data.mass_coef * np.dot(data.step_u, v) ** 2
    stiff_dd += data.free_coef * np.dot(data.free_u, d) ** 2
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


def load_weights(delta_T: float, theta, theta_dot, theta_ddot) -> np.ndarray:
    """The weights (1, δT [K], θ̈ [rad/s²], θ̇ [rad/s], θ [rad]) of ``StepData.load_rows``."""
    return np.array((1.0, delta_T, *theta_ddot, *theta_dot, *theta), dtype=np.float64)


@njit(cache=True, fastmath=True)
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
def refactor(data: StepData, removed: np.ndarray) -> tuple[np.ndarray, bool]:
    """A fresh factor of S's sparse part with the tethers ``removed`` (slack) taken out of
    the diagonal, and whether it is positive definite."""
    rows = data.rows.copy()
    for t in range(removed.size):
        if removed[t]:
            rows[data.tether_band[t], 0] -= data.step_k[t]
    return cholesky_banded(rows)


@njit(cache=True)
def compliance(data: StepData, slack: bool) -> tuple[Compliance, bool]:
    """The ``Compliance`` of the step matrix with every tether ``slack`` (or every one taut),
    and whether that P₀ is positive definite."""
    m, n = data.tether_dofs.size, data.step_u.size
    u, ok = refactor(data, np.ones(m, dtype=np.bool_) if slack else np.zeros(m, dtype=np.bool_))
    rhs = np.zeros((m + 4, n))
    for t in range(m):
        rhs[t, data.tether_dofs[t]] = 1.0
    rhs[m] = data.step_u
    rhs[m + 1:] = data.fixed
    y = _solve(data, u, rhs) if ok else rhs
    z, aux = y[:m].copy(), y[m:].copy()
    z_w = np.empty((m, m))
    for t in range(m):
        z_w[t] = z[t][data.tether_dofs]
    z_w = 0.5 * (z_w + z_w.T)                # symmetric to round-off; make it exactly so
    aux_w = np.empty((4, m))
    for c in range(4):
        aux_w[c] = aux[c][data.tether_dofs]
    z_u, z_y = z @ data.step_u, np.ascontiguousarray(z @ data.torque_rows.T)
    border = np.empty((m, 8))
    border[:, :4] = aux_w.T
    border[:, 4] = z_u
    border[:, 5:] = z_y
    return Compliance(1.0 if slack else -1.0, u, z, z_w, z_u, z_y, aux, aux_w,
                      aux @ data.step_u, np.ascontiguousarray(aux @ data.torque_rows.T),
                      border), ok


@njit(cache=True, fastmath=True)
def capacitance(data: StepData, comp: Compliance, members: np.ndarray, r: np.ndarray,
                f: np.ndarray, size: int, wanted: np.ndarray):
    """(members, R, F, size, ok): the capacitance C = K_M⁻¹ + σ W[M, M] = RᵀR of the tethers
    M = ``wanted`` that differ from P₀ (R upper, rows and columns in the order of
    ``members``), and F = R⁻ᵀ B_M with B the ``border`` columns, updated in place from those
    of the previous set (the leading ``size`` entries; new arrays when they have no room).
    A member that leaves is deleted (Givens rotations of the rows after it, applied to F
    too), a new one appended (a forward solve), O(k²) each; ok False if C lost definiteness
    (the arrays are then spoilt)."""
    active = members[:size]
    counted = wanted & (data.step_k > 0.0)
    if size == np.count_nonzero(counted) and np.all(wanted[active]):
        return members, r, f, size, True
    inside = np.zeros(wanted.size, dtype=np.bool_)
    inside[active] = True
    new = np.flatnonzero(counted & ~inside)
    if size + new.size > members.size:       # room for the insertions, and some more
        room = size + new.size + _ROOM
        grown_m, grown_r = np.empty(room, dtype=np.int64), np.zeros((room, room))
        grown_f = np.zeros((room, f.shape[1]))
        grown_m[:size], grown_r[:size, :size], grown_f[:size] = active, r[:size, :size], f[:size]
        members, r, f = grown_m, grown_r, grown_f
    keep = wanted[members[:size]]
    width = f.shape[1]
    sign = comp.sign
    for j in range(size - 1, -1, -1):       # deletions, last first: positions stay valid
        if keep[j]:
            continue
        x = r[j, j + 1:size].copy()
        phi = f[j].copy()
        for i in range(j):                   # rows above: drop column j
            row = r[i]
            for c in range(j, size - 1):
                row[c] = row[c + 1]
        for i in range(j + 1, size):         # rows below: up one and left one
            row, above = r[i], r[i - 1]
            for c in range(i, size):
                above[c - 1] = row[c]
            f[i - 1] = f[i]
        for i in range(j, size - 1):
            members[i] = members[i + 1]
        size -= 1
        # the rows after j: R₃ᵀR₃ + x xᵀ by Givens rotations (Golub & Van Loan §6.5.4);
        # the same rotations carry F's rows, with row j's as the extra one
        for i in range(j, size):
            diagonal, xi = r[i, i], x[i - j]
            rr = np.sqrt(diagonal * diagonal + xi * xi)
            c, s, inverse_c = rr / diagonal, xi / diagonal, diagonal / rr
            cos, sin = inverse_c, xi / rr
            r[i, i] = rr
            row, tail = r[i, i + 1:size], x[i + 1 - j:]
            for col in range(size - i - 1):
                value = (row[col] + s * tail[col]) * inverse_c
                tail[col] = c * tail[col] - s * value
                row[col] = value
            fi = f[i]
            for col in range(width):
                value = cos * fi[col] + sin * phi[col]
                phi[col] = cos * phi[col] - sin * fi[col]
                fi[col] = value
    for t in new:                            # insertions: Rᵀ ρ = σ W[members, t], appended
        column = np.empty(size)
        for i in range(size):
            column[i] = sign * comp.z_w[t, members[i]]
        for i in range(size):
            column[i] /= r[i, i]
            ci, row = column[i], r[i]
            for col in range(i + 1, size):
                column[col] -= row[col] * ci
        pivot = sign * comp.z_w[t, t] + 1.0 / data.step_k[t] - np.dot(column, column)
        if not pivot > 0.0:
            return members, r, f, size, False
        diagonal = np.sqrt(pivot)
        r[:size, size] = column
        r[size, size] = diagonal
        last = f[size]
        last[:] = comp.border[t]
        for i in range(size):
            ci, fi = column[i], f[i]
            for col in range(width):
                last[col] -= ci * fi[col]
        last /= diagonal
        members[size] = t
        size += 1
    return members, r, f, size, True


@njit(cache=True, fastmath=True)
def _forward(r: np.ndarray, b: np.ndarray) -> np.ndarray:
    """R⁻ᵀ b, R the leading b.size × b.size block of r (upper; r C-contiguous, so that its
    rows are unit-stride and the loops vectorise)."""
    x = b.copy()
    for i in range(x.size):
        xi = x[i] / r[i, i]
        x[i] = xi
        row = r[i]
        for j in range(i + 1, x.size):
            x[j] -= row[j] * xi
    return x


@njit(cache=True, fastmath=True)
def _back(r: np.ndarray, b: np.ndarray) -> np.ndarray:
    """R⁻¹ b, R the leading block of r as in ``_forward``."""
    x = b.copy()
    for i in range(x.size - 1, -1, -1):
        row = r[i]
        acc = x[i]
        for j in range(i + 1, x.size):
            acc -= row[j] * x[j]
        x[i] = acc / r[i, i]
    return x


@njit(cache=True, fastmath=True)
def _rows_times(rows: np.ndarray, members: np.ndarray, coef: np.ndarray) -> np.ndarray:
    """Σ_i coef_i rows[members_i]."""
    out = np.zeros(rows.shape[1])
    for i in range(members.size):
        row, f = rows[members[i]], coef[i]
        for j in range(out.size):
            out[j] += f * row[j]
    return out


@njit(cache=True, fastmath=True)
def _minus_rows(x: np.ndarray, rows: np.ndarray, coef: np.ndarray) -> np.ndarray:
    """x − Σ_c coef_c rows[c] (a new array)."""
    out = x.copy()
    for c in range(coef.size):
        row, f = rows[c], coef[c]
        if f != 0.0:
            for j in range(out.size):
                out[j] -= f * row[j]
    return out


@njit(cache=True, fastmath=True)
def _times(rows: np.ndarray, x: np.ndarray) -> np.ndarray:
    """rows @ x for a few long rows (3, N): a loop, cheaper than a BLAS call here."""
    out = np.zeros(rows.shape[0])
    for c in range(rows.shape[0]):
        row, acc = rows[c], 0.0
        for j in range(x.size):
            acc += row[j] * x[j]
        out[c] = acc
    return out


@njit(cache=True, fastmath=True)
def _gram(f: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(Fᵀ F, Fᵀ b) of F, the leading b.size rows of f (k, 8): the bilinear forms of C⁻¹
    between the border columns and with b (C = RᵀR, F = R⁻ᵀ B, b = R⁻ᵀ r)."""
    width = f.shape[1]
    ff, fb = np.zeros((width, width)), np.zeros(width)
    for i in range(b.size):
        fi, bi = f[i], b[i]
        for c in range(width):
            fb[c] += fi[c] * bi
            for e in range(c, width):
                ff[c, e] += fi[c] * fi[e]
    for c in range(width):
        for e in range(c):
            ff[c, e] = ff[e, c]
    return ff, fb


@njit(cache=True)
def panel_step(data: StepData, comps, d, v, a, h, load, base, members, r_cap, f_cap,
               size, coupled, theta_p, rate_p, inertia, orbit_rate, theta_ddot):
    """One Newmark step of ``h`` [s] under the end-of-step ``load`` [N].

    ``comps``: the all-slack and the all-taut ``Compliance``; (base, members, r_cap, f_cap,
    size): which of them the last step used and the capacitance of its tethers that differ
    from it (``capacitance``), which the step copies before it updates it. When more than
    ``_SWITCH`` of the tethers differ, the step moves to the other base.
    Coupled: ``theta_p``, ``rate_p`` are the attitude predictors, ``theta_ddot`` the last θ̈
    (Newton's start), ``inertia`` the principal moments [kg m²]. Returns (d, v, a, base,
    members, r_cap, f_cap, size, θ̈, torque, status): for a coupled step θ̈ [rad/s²] and the coupling
    torque [N m] at its end. A taut set still alternating after ``_MAX_SLACK_ITERATIONS``
    (a tether whose end w changes sign with its own state) keeps the last solution, UNSETTLED.
    """
    dofs = data.tether_dofs
    if size > _SWITCH * dofs.size:     # the other base is nearer: its capacitance afresh
        base, size = 1 - base, 0
        members, r_cap, f_cap = np.empty(0, dtype=np.int64), np.zeros((0, 0)), f_cap[:0]
    comp = comps[base]
    sign = comp.sign
    room = min(members.size, size + _ROOM)
    members, r_cap = members[:room].copy(), r_cap[:room, :room].copy()
    f_cap = f_cap[:room].copy()
    d_p, v_p = predict(d, v, a, h)
    # the right-hand side without tethers, and each tether's pull k (β_R ṽ + d̃)
    r_free = load - _panel_force(data, d_p, v_p)
    if coupled:
        # − G_δθ θ̇ − K_δθ θ = G_θδᵀ θ̇ − K_θδᵀ θ
        r_free = _minus_rows(r_free, data.gyro_coupling, -rate_p)
        r_free = _minus_rows(r_free, data.stiff_coupling, theta_p)
    pull = data.tether_k * (data.rayleigh_beta * v_p[dofs] + d_p[dofs])
    # the torque of the predictors: τ = −Y δ̈ − (G_θδ ṽ + K_θδ d̃)
    tau_p = -(_times(data.gyro_coupling, v_p) + _times(data.stiff_coupling, d_p))
    r_base = r_free.copy()             # P₀'s own right-hand side: its taut tethers pull
    if sign < 0.0:
        for t in range(dofs.size):
            r_base[dofs[t]] -= pull[t]
    y = _solve(data, comp.u, r_base.reshape(1, -1))[0]        # P₀⁻¹ r_base
    y_w, y_u, y_y = y[dofs], np.dot(data.step_u, y), _times(data.torque_rows, y)
    w_p = d_p[dofs]
    a_theta, torque = theta_ddot.copy(), np.zeros(3)
    acc, d1, v1, settled = a, d, v, False
    taut = is_taut(w_p)
    c_s = data.step_coef
    lam = np.zeros(4)        # δ̈ = y − Σ_c λ_c aux_c + Z_T coef, and g likewise in F
    for iteration in range(_MAX_SLACK_ITERATIONS):
        members, r_cap, f_cap, size, ok = capacitance(data, comp, members, r_cap, f_cap, size,
                                                      taut if sign > 0.0 else ~taut)
        if not ok:
            return (d, v, a, base, members, r_cap, f_cap, size, a_theta, torque,
                    NOT_POSITIVE_DEFINITE)
        active = members[:size]
        # every solution below is (a P₀⁻¹ vector) + Z_M (coefficients), M the members: the
        # right-hand side r(T) = r_base − σ E_M pull_M gives P₀⁻¹ of it = y + Z_M q,
        # q = −σ pull_M, and P(T)⁻¹ b = P₀⁻¹ b − σ Z_M C⁻¹ (P₀⁻¹ b)_M; C⁻¹'s bilinear forms
        # are dot products of forward solutions R⁻ᵀ b (the border's, F, kept with C)
        q = -sign * pull[active]
        f0 = _forward(r_cap, y_w[active] + _rows_times(comp.z_w, active, q)[active])
        ff, ff0 = _gram(f_cap, f0)
        ff, ff0 = sign * ff, sign * ff0
        bq = _rows_times(comp.border, active, q)     # Bᵀ q: border 4 is u_S, 5–7 Y
        x_u = y_u + bq[4] - ff0[4]               # u_S · x, x = P(T)⁻¹ r(T)
        au_u = comp.aux_u[0] - ff[4, 0]          # u_S · P(T)⁻¹ u_S
        s_x = c_s * x_u / (1.0 + c_s * au_u)     # Sherman–Morrison: a₀ = x − s_x au
        lam[0] = s_x
        if coupled:
            # B_c = −(X_c − s_c au): Y B, and the torque affine in θ̈
            t_matrix, s_c, au_y, x_y = np.empty((3, 3)), np.empty(3), np.empty(3), np.empty(3)
            for e in range(3):
                x_y[e] = y_y[e] + bq[5 + e] - ff0[5 + e]
                au_y[e] = comp.aux_y[0, e] - ff[5 + e, 0]
            for c in range(3):
                s_c[c] = c_s * (comp.aux_u[c + 1] - ff[4, c + 1]) / (1.0 + c_s * au_u)
                for e in range(3):                              # −Y B_c
                    t_matrix[e, c] = comp.aux_y[c + 1, e] - ff[5 + e, c + 1] - s_c[c] * au_y[e]
            tau0 = tau_p - (x_y - s_x * au_y)
            a_theta, status = coupled_attitude_acceleration(
                theta_p, rate_p, h, tau0, t_matrix, inertia[0], inertia[1], inertia[2],
                orbit_rate, theta_ddot)
            if status == SINGULAR:
                return (d, v, a, base, members, r_cap, f_cap, size, a_theta, torque,
                        ATTITUDE_SINGULAR)
            if status == DIVERGED:
                return (d, v, a, base, members, r_cap, f_cap, size, a_theta, torque,
                        ATTITUDE_DIVERGED)
            torque = tau0 + t_matrix @ a_theta
            # δ̈ = a₀ + Σ_c B_c θ̈_c
            lam[0] = s_x - np.dot(a_theta, s_c)
            lam[1:] = a_theta
        g = f0.copy()
        for i in range(g.size):
            row = f_cap[i]
            g[i] -= lam[0] * row[0] + lam[1] * row[1] + lam[2] * row[2] + lam[3] * row[3]
        coef = q - sign * _back(r_cap, g)
        # the end-of-step w decides the taut set; the full δ̈ only once it has settled
        acc_w = _minus_rows(y_w, comp.aux_w, lam) + _rows_times(comp.z_w, active, coef)
        new_taut = is_taut(w_p + BETA * h * h * acc_w)
        settled = np.array_equal(new_taut, taut)
        if not settled and iteration < _MAX_SLACK_ITERATIONS - 1:
            taut = new_taut
            continue
        # settled, or still alternating at the cap: the last solution is kept
        acc = _minus_rows(y, comp.aux, lam) + _rows_times(comp.z, active, coef)
        acc[dofs] = acc_w        # the values that decided: w at the end agrees with the set
        d1, v1 = correct(d_p, v_p, acc, h)
        break
    return (d1, v1, acc, base, members, r_cap, f_cap, size, a_theta, torque,
            SETTLED if settled else UNSETTLED)


@njit(cache=True)
def panel_step_outputs(data: StepData, comps, d, v, a, h, weights, base, members, r_cap,
                       f_cap, size):
    """``panel_step`` (not coupled) under the load of the end-of-step ``load_weights``, then
    ``panel_outputs`` of its end state at those inputs, in one call while the state is in
    cache (10 % off a co-simulation step): (d, v, a, base, members, r_cap, f_cap, size,
    status, outputs)."""
    zero = np.zeros(3)
    d, v, a, base, members, r_cap, f_cap, size, _, _, status = panel_step(
        data, comps, d, v, a, h, external_load(data, weights), base, members, r_cap, f_cap,
        size, False, zero, zero, np.ones(3), 0.0, zero)
    thermal = external_load(data, weights[:2])
    return (d, v, a, base, members, r_cap, f_cap, size, status,
            panel_outputs(data, d, v, a, weights[8:11].copy(), weights[5:8].copy(), thermal))


@njit(cache=True)
def coupled_steps(data: StepData, outputs_data: StepData, comps, dt, substeps,
                  d, v, a, base, members, r_cap, f_cap, size, theta, inertia, orbit_rate,
                  delta_T, out_flat, out_theta, out_torque, out_unsettled):
    """The monolithic solve's time loop, compiled: ``delta_T.size − 1`` communication steps
    of ``substeps`` coupled sub-steps of ``dt`` [s] each (``panel_step``; ``data`` is the
    step data of ``dt``), δT [K] ramped linearly from ``delta_T[j]`` to ``delta_T[j + 1]``
    over step j, the load f(δT) = f(0) + δT ∂f/∂δT (``StepData.load_rows``).

    ``theta`` (3, 3): θ [rad], θ̇ [rad/s], θ̈ [rad/s²] at the start. At the end of step j it
    records the Structure's flat outputs (``panel_outputs``) in ``out_flat[j]``, θ in
    ``out_theta[j]``, the coupling torque [N m] in ``out_torque[j]`` and the sub-steps that
    did not settle, counted from the start, in ``out_unsettled[j]``. Returns (d, v, a,
    base, members, r_cap, f_cap, size, θ, steps done, status): a status other than SETTLED stops
    the loop at the failing step, with the state at its start."""
    unsettled = 0
    theta = theta.copy()
    torque, tidal, per_kelvin = np.zeros(3), data.load_rows[0], data.load_rows[1]
    load = tidal.copy()
    for j in range(delta_T.size - 1):
        start, end = delta_T[j], delta_T[j + 1]
        for k in range(1, substeps + 1):
            delta = start + (end - start) * k / substeps
            load = tidal + delta * per_kelvin
            theta_p, rate_p = predict(theta[0], theta[1], theta[2], dt)
            (d1, v1, a1, base1, members1, r1, f1, size1, a_theta, torque,
             status) = panel_step(data, comps, d, v, a, dt, load, base, members, r_cap, f_cap,
                                  size, True, theta_p, rate_p, inertia, orbit_rate, theta[2])
            if status != SETTLED and status != UNSETTLED:
                return d, v, a, base, members, r_cap, f_cap, size, theta, j, status
            unsettled += status == UNSETTLED
            d, v, a, base, members, r_cap, f_cap, size = d1, v1, a1, base1, members1, r1, f1, \
                size1
            theta[0], theta[1] = correct(theta_p, rate_p, a_theta, dt)
            theta[2] = a_theta
        out_flat[j] = panel_outputs(outputs_data, d, v, a, theta[0], theta[1], load)
        out_theta[j] = theta
        out_torque[j] = torque
        out_unsettled[j] = unsettled
    return d, v, a, base, members, r_cap, f_cap, size, theta, delta_T.size - 1, SETTLED
