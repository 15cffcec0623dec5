"""Woodbury's identity for the panel's step matrix with any taut set (docs/physics.md).

The step matrix S(T) = M̃ + γh C(T) + βh² K(T) changes with the taut set T, a few tethers a
step, each changing one diagonal entry. So it is never refactorised. Its sparse part with every
tether slack (or every one taut), P₀, is factored once per h (banded Cholesky,
``components.banded``) together with its responses to a unit pull at each tether DOF,
Z = P₀⁻¹ E (the ``Compliance``). A taut set then solves by

    P(T)⁻¹ = P₀⁻¹ − Z_M C⁻¹ Z_Mᵀ,   C = K_M⁻¹ + σ E_Mᵀ Z_M   (M: the tethers unlike P₀'s),

with the dense Cholesky factor of the capacitance C kept from step to step: a tether that
changes state deletes or appends one row and column, O(|M|²) (``capacitance``). The step
moves to the other base when more than ``SWITCH`` of the tethers differ from its own
(``step_base``).
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from components.banded import cho_solve_banded, cholesky_banded
from components.kernel_cache import kernel
from components.structure.step_data import StepData

ROOM = 16              # spare rows and columns of a capacitance's arrays
SWITCH = 0.6           # share of differing tethers above which a step changes base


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


@kernel
def solve_factored(data: StepData, u: np.ndarray, rhs: np.ndarray) -> np.ndarray:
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


@kernel
def refactor(data: StepData, removed: np.ndarray) -> tuple[np.ndarray, bool]:
    """A fresh factor of S's sparse part with the tethers ``removed`` (slack) taken out of
    the diagonal, and whether it is positive definite."""
    rows = data.rows.copy()
    for t in range(removed.size):
        if removed[t]:
            rows[data.tether_band[t], 0] -= data.step_k[t]
    return cholesky_banded(rows)


@kernel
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
    y = solve_factored(data, u, rhs) if ok else rhs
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


@kernel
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
        room = size + new.size + ROOM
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


@kernel
def step_base(comps, base, members, r_cap, f_cap, size):
    """(base, members, R, F, size) a step starts from: the last step's base and capacitance,
    copied (a step never writes its start's arrays), or the other base afresh when more than
    ``SWITCH`` of the tethers differ from this one. ``comps``: the all-slack and the all-taut
    ``Compliance``."""
    if size > SWITCH * comps[0].z_u.size:
        base, size = 1 - base, 0
        members, r_cap, f_cap = np.empty(0, dtype=np.int64), np.zeros((0, 0)), f_cap[:0]
    room = min(members.size, size + ROOM)
    return (base, members[:room].copy(), r_cap[:room, :room].copy(), f_cap[:room].copy(),
            size)
