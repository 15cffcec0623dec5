"""Small dense kernels of the compiled panel step: triangular solves with the capacitance's
Cholesky factor and sums of a few long rows.

At 720 DOFs a BLAS call costs more in its overhead than these loops take; the rows are
C-contiguous, so the inner loops are unit-stride.

No ``fastmath`` here, nor in the rest of the step's small kernels (``step_data``,
``woodbury``): they are inlined into several compiled callers, and with fastmath LLVM may
reassociate or fuse their sums differently in each; which copy runs then depended on whether
the kernels came from numba's cache, so a first (compiling) run and a cached one differed in
the last bit, and fig19b's slack switching carried that to 2e-5 rad in 10 orbits. Without
it every compile rounds as the source is written (tests/scenarios/test_reproducible.py).
``components.banded``'s larger loops keep fastmath: they are most of fastmath's gain (a 20 %
faster monolithic solve) and gave bitwise equal runs from a fresh and a warm cache.
"""
from __future__ import annotations

import numpy as np

from components.kernel_cache import kernel


@kernel
def forward_substitution(r: np.ndarray, b: np.ndarray) -> np.ndarray:
    """R⁻ᵀ b, R the leading b.size × b.size block of the upper triangular ``r``."""
    x = b.copy()
    for i in range(x.size):
        xi = x[i] / r[i, i]
        x[i] = xi
        row = r[i]
        for j in range(i + 1, x.size):
            x[j] -= row[j] * xi
    return x


@kernel
def back_substitution(r: np.ndarray, b: np.ndarray) -> np.ndarray:
    """R⁻¹ b, R the leading block of ``r`` as in ``forward_substitution``."""
    x = b.copy()
    for i in range(x.size - 1, -1, -1):
        row = r[i]
        acc = x[i]
        for j in range(i + 1, x.size):
            acc -= row[j] * x[j]
        x[i] = acc / r[i, i]
    return x


@kernel
def weighted_rows(rows: np.ndarray, members: np.ndarray, coef: np.ndarray) -> np.ndarray:
    """Σ_i coef_i rows[members_i]."""
    out = np.zeros(rows.shape[1])
    for i in range(members.size):
        row, f = rows[members[i]], coef[i]
        for j in range(out.size):
            out[j] += f * row[j]
    return out


@kernel
def minus_weighted_rows(x: np.ndarray, rows: np.ndarray, coef: np.ndarray) -> np.ndarray:
    """x − Σ_c coef_c rows[c] (a new array; a zero weight leaves x exactly as it is)."""
    out = x.copy()
    for c in range(coef.size):
        row, f = rows[c], coef[c]
        if f != 0.0:
            for j in range(out.size):
                out[j] -= f * row[j]
    return out


@kernel
def rows_dot(rows: np.ndarray, x: np.ndarray) -> np.ndarray:
    """rows @ x for a few long rows (3, N)."""
    out = np.zeros(rows.shape[0])
    for c in range(rows.shape[0]):
        row, acc = rows[c], 0.0
        for j in range(x.size):
            acc += row[j] * x[j]
        out[c] = acc
    return out


@kernel
def gram(f: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(Fᵀ F, Fᵀ b) of F, the leading b.size rows of ``f`` (k, w)."""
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
