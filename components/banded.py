"""Banded Cholesky, compiled with numba: the panel's step matrix is narrow-banded (half
bandwidth ~50 at 720 DOFs), a time loop solves it thousands of times, and per-call overhead of
LAPACK through scipy would dominate.

Layout: a symmetric matrix A of half-bandwidth w, and its factor U (A = UᵀU, upper), are kept
as rows (n, w + 1): rows[i, t] = U(i, i + t), so that every inner loop below runs over
contiguous memory. The loops are compiled with ``fastmath`` (vectorised sums; 20 % of the
monolithic solve); see ``components.structure.dense`` for why the small kernels are not.
"""
from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import reverse_cuthill_mckee

from components.kernel_cache import kernel

_BANDED_LIMIT = 0.15   # banded only if the half-bandwidth is below this fraction of n


@kernel(fastmath=True)
def cholesky_banded(rows: np.ndarray) -> tuple[np.ndarray, bool]:
    """U with A = UᵀU in the rows layout (right-looking), and whether A is positive definite."""
    n, w = rows.shape[0], rows.shape[1] - 1
    u = rows.copy()
    for i in range(n):
        pivot = u[i, 0]
        if not pivot > 0.0:
            return u, False
        pivot = math.sqrt(pivot)
        row = u[i]
        row[0] = pivot
        length = min(w, n - 1 - i)
        for t in range(1, length + 1):
            row[t] /= pivot
        for t in range(1, length + 1):      # A(i+t, i+s) −= U(i, i+t) U(i, i+s), s ≥ t
            target, scale = u[i + t], row[t]
            for s in range(t, length + 1):
                target[s - t] -= scale * row[s]
    return u, True


@kernel(fastmath=True)
def cho_solve_banded(u: np.ndarray, b: np.ndarray) -> np.ndarray:
    """x = (UᵀU)⁻¹ b for k right-hand sides given as the rows of b (k, n), interleaved row by
    row (the passes are latency-bound: four columns cost about two)."""
    n, w = u.shape[0], u.shape[1] - 1
    k = b.shape[0]
    x = np.zeros((k, n + w))                 # padded: every inner loop runs over w
    x[:, :n] = b
    for i in range(n):                       # Uᵀ y = b: y_i, then push it down the band
        row = u[i]
        tail = row[1:]
        inverse = 1.0 / row[0]
        for c in range(k):
            xc = x[c]
            xi = xc[i] * inverse
            xc[i] = xi
            below = xc[i + 1:i + 1 + w]
            for t in range(w):
                below[t] -= tail[t] * xi
    for i in range(n - 1, -1, -1):           # U x = y: a dot product per row
        row = u[i]
        tail = row[1:]
        inverse = 1.0 / row[0]
        for c in range(k):
            xc = x[c]
            below = xc[i + 1:i + 1 + w]
            acc = 0.0
            for t in range(w):
                acc += tail[t] * below[t]
            xc[i] = (xc[i] - acc) * inverse
    return x[:, :n].copy()


@kernel(fastmath=True)
def symmetric_band_matvec_pair(a: np.ndarray, x: np.ndarray, b: np.ndarray, y: np.ndarray
                               ) -> np.ndarray:
    """A x + B y for symmetric A, B of one band in the rows layout, in one pass."""
    n, w = a.shape[0], a.shape[1] - 1
    xp, yp = np.zeros(n + w), np.zeros(n + w)
    xp[:n], yp[:n] = x, y
    out = np.zeros(n + w)
    for i in range(n):
        row_a, row_b = a[i], b[i]
        xi, yi = xp[i], yp[i]
        tail_a, tail_b = row_a[1:], row_b[1:]
        x_below, y_below = xp[i + 1:i + 1 + w], yp[i + 1:i + 1 + w]
        acc = row_a[0] * xi + row_b[0] * yi
        for t in range(w):
            acc += tail_a[t] * x_below[t] + tail_b[t] * y_below[t]
        out[i] += acc
        out_below = out[i + 1:i + 1 + w]
        for t in range(w):
            out_below[t] += tail_a[t] * xi + tail_b[t] * yi
    return out[:n].copy()


@kernel(fastmath=True)
def symmetric_band_quadratic_pair(a: np.ndarray, x: np.ndarray, b: np.ndarray, y: np.ndarray
                                  ) -> tuple[float, float]:
    """(xᵀA x, yᵀB y) for symmetric A, B of one band in the rows layout, in one pass:
    Σ_i x_i (a_ii x_i + 2 Σ_t a_i,i+t x_i+t)."""
    n, w = a.shape[0], a.shape[1] - 1
    xp, yp = np.zeros(n + w), np.zeros(n + w)
    xp[:n], yp[:n] = x, y
    qa = qb = 0.0
    for i in range(n):
        row_a, row_b = a[i], b[i]
        x_below, y_below = xp[i + 1:i + 1 + w], yp[i + 1:i + 1 + w]
        acc_a = acc_b = 0.0
        for t in range(w):
            acc_a += row_a[t + 1] * x_below[t]
            acc_b += row_b[t + 1] * y_below[t]
        qa += xp[i] * (row_a[0] * xp[i] + 2.0 * acc_a)
        qb += yp[i] * (row_b[0] * yp[i] + 2.0 * acc_b)
    return qa, qb


def band_rows(matrix: sp.spmatrix, order: np.ndarray, width: int) -> np.ndarray:
    """The upper band of ``matrix`` permuted to ``order``, in the rows layout (n, width + 1);
    ValueError if an entry lies outside it."""
    permuted = sp.csr_matrix(matrix)[order][:, order].tocoo()
    upper = permuted.row <= permuted.col
    offset = permuted.col[upper] - permuted.row[upper]
    if offset.size and offset.max() > width:
        raise ValueError(f"band_rows: an entry lies {offset.max()} off the diagonal (> {width})")
    rows = np.zeros((matrix.shape[0], width + 1))
    rows[permuted.row[upper], offset] = permuted.data[upper]
    return rows


def band_form(matrix: sp.spmatrix, limit: float = _BANDED_LIMIT, orders=()
              ) -> tuple[np.ndarray, np.ndarray] | None:
    """(rows, order): ``matrix`` permuted to the narrowest of its natural order, reverse
    Cuthill–McKee and the candidate ``orders``, in the rows layout; None when that band is
    wider than ``limit`` times n (a sparse LU pays more there)."""
    matrix = sp.csr_matrix(matrix)
    n = matrix.shape[0]
    best = None
    for order in (np.arange(n), reverse_cuthill_mckee(matrix, symmetric_mode=True), *orders):
        r, c = matrix[order][:, order].nonzero()
        width = int(np.max(np.abs(r - c))) if r.size else 0
        if best is None or width < best[0]:
            best = (width, np.asarray(order, dtype=np.int64))
    width, order = best
    if width > limit * n:
        return None
    return band_rows(matrix, order, width), order


def banded_solver(matrix: sp.spmatrix, coef: float = 0.0, u: np.ndarray | None = None):
    """b ↦ (S + c u uᵀ)⁻¹ b for a narrow-banded, positive definite S = ``matrix`` (banded
    Cholesky, Sherman–Morrison for the rank-one term), or None if S is not both."""
    form = band_form(matrix)
    if form is None:
        return None
    rows, order = form
    factor, ok = cholesky_banded(rows)
    if not ok:
        return None
    inverse = np.empty_like(order)
    inverse[order] = np.arange(order.size)
    u_band = None if coef == 0.0 else np.asarray(u, dtype=float)[order]
    if u_band is not None:
        y_u = cho_solve_banded(factor, u_band.reshape(1, -1))[0]
        sm = coef / (1.0 + coef * (u_band @ y_u))

    def solve(b: np.ndarray) -> np.ndarray:
        b = np.asarray(b, dtype=float)
        y = cho_solve_banded(factor, np.ascontiguousarray(b[order].reshape(b.shape[0], -1).T)).T
        if u_band is not None:
            y = y - np.outer(y_u, sm * (u_band @ y))
        return y[inverse].reshape(b.shape)

    return solve
