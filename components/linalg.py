"""Sparse matrices with one dense rank-one term, A = S + c u uᵀ, solved without forming them.

The mass-centre constraint of the floating frame adds a rank-one term to the panel mass and
stiffness (M̃ = M_p − m_p²/M C_lᵀ C_l) that would make every matrix dense. Solves use the
bordered system [[S, u], [uᵀ, −1/c]] [x; s] = [b; 0], which is sparse and non-singular iff A
is, so S itself may be singular.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Callable

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.sparse.csgraph import reverse_cuthill_mckee


@dataclass(frozen=True)
class RankOneUpdated:
    """A = S + c u uᵀ with S sparse (n × n), u (n,), c a scalar."""

    sparse: sp.csr_matrix
    coef: float
    u: np.ndarray

    @property
    def shape(self) -> tuple[int, int]:
        return self.sparse.shape

    def __matmul__(self, x: np.ndarray) -> np.ndarray:
        return self.sparse @ x + self.coef * np.multiply.outer(self.u, self.u @ x)

    def restrict(self, index: np.ndarray) -> "RankOneUpdated":
        """The block A[index][:, index] (still sparse plus rank one)."""
        return RankOneUpdated(self.sparse[index][:, index].tocsr(), self.coef, self.u[index])

    def toarray(self) -> np.ndarray:
        return self.sparse.toarray() + self.coef * np.outer(self.u, self.u)

    def bordered(self) -> sp.csc_matrix:
        """[[S, u], [uᵀ, −1/c]]; its Schur complement on the border is A."""
        u = sp.csr_matrix(self.u.reshape(-1, 1))
        return sp.bmat([[self.sparse, u], [u.T, sp.csr_matrix([[-1.0 / self.coef]])]],
                       format="csc")

    def factorize(self) -> Callable[[np.ndarray], np.ndarray]:
        """A solver b ↦ A⁻¹ b.

        A narrow-banded, positive definite S (the panel block: M̃ + γhC + βh²K of a time step)
        gets a banded Cholesky plus Sherman–Morrison for the rank-one term — several times
        faster per solve than a sparse LU, which is what a time loop pays for; anything else
        one sparse LU of the bordered matrix.
        """
        banded = BandedSPD.of(self.sparse)
        solve = banded.solver() if banded is not None else None
        if solve is not None:
            return with_rank_one(solve, self.coef, self.u)
        lu = self._symmetric_lu
        if lu is None:                # no stable symmetric LDLᵀ: partial-pivoting LU, COLAMD
            lu = spla.splu(self._factor_matrix())
        if self.coef == 0.0:
            return lu.solve
        n = self.shape[0]

        def solve(b: np.ndarray) -> np.ndarray:
            rhs = np.concatenate([b, np.zeros((1,) + b.shape[1:], dtype=b.dtype)])
            return lu.solve(rhs)[:n]

        return solve

    def negative_eigenvalue_count(self) -> int:
        """Number of negative eigenvalues of A (Sylvester inertia from a symmetric LDLᵀ).

        SuperLU with symmetric ordering and no row pivoting is an LDLᵀ; its U diagonal holds D.
        The border adds exactly one negative pivot (−1/c) when c > 0, one positive when c < 0.
        """
        lu = self._symmetric_lu
        if lu is not None:
            negatives = int(np.sum(lu.U.diagonal() < 0.0))
        else:                         # exactly singular pivot: fall back to the dense route
            negatives = int(np.sum(np.linalg.eigvalsh(self._factor_matrix().toarray()) < 0.0))
        return negatives - (1 if self.coef > 0.0 else 0)

    def _factor_matrix(self) -> sp.csc_matrix:
        return self.bordered() if self.coef != 0.0 else sp.csc_matrix(self.sparse)

    @cached_property
    def _symmetric_lu(self):
        """One symmetric-mode SuperLU (minimum degree on AᵀA + A, diagonal pivots) of the
        bordered matrix, shared by ``negative_eigenvalue_count`` and ``factorize``; None if it
        hits a zero pivot, pivots off the diagonal or solves inaccurately. On the panel meshes
        its fill is 3–4 × smaller than COLAMD with partial pivoting, whose column order is
        spoiled by the dense attitude and border rows (benchmarks/bench_scale.py)."""
        mat = self._factor_matrix()
        try:
            lu = spla.splu(mat, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                           options={"SymmetricMode": True})
        except RuntimeError:
            return None
        if not np.array_equal(lu.perm_r, lu.perm_c):
            return None
        b = np.random.default_rng(0).standard_normal(mat.shape[0])
        residual = np.linalg.norm(mat @ lu.solve(b) - b) / np.linalg.norm(b)
        return lu if np.isfinite(residual) and residual < 1e-8 else None


_BANDED_LIMIT = 0.15   # banded only if the half-bandwidth is below this fraction of n


def with_rank_one(solve: Callable[[np.ndarray], np.ndarray], coef: float,
                  u: np.ndarray) -> Callable[[np.ndarray], np.ndarray]:
    """Solver of S + c u uᵀ from a solver of S (Sherman–Morrison)."""
    if coef == 0.0:
        return solve
    y_u = solve(u)
    factor = coef / (1.0 + coef * (u @ y_u))

    def solve_updated(b: np.ndarray) -> np.ndarray:
        y = solve(b)
        return y - np.multiply.outer(y_u, factor * (u @ y))

    return solve_updated


class BandedSPD:
    """A sparse symmetric matrix kept in band form, in the narrower of its natural and
    reverse Cuthill–McKee orders, refactorisable by banded Cholesky with any change of its
    diagonal — O(n w²) per factorisation and O(n w) per solve for half-bandwidth w."""

    def __init__(self, matrix: sp.spmatrix, order: np.ndarray, width: int):
        n = matrix.shape[0]
        permuted = sp.csr_matrix(matrix)[order][:, order].tocoo()
        upper = permuted.row <= permuted.col
        self.band = np.zeros((width + 1, n))
        self.band[width + permuted.row[upper] - permuted.col[upper], permuted.col[upper]] = \
            permuted.data[upper]
        self.order, self.width = order, width
        self.inverse = np.empty_like(order)
        self.inverse[order] = np.arange(n)

    @classmethod
    def of(cls, matrix: sp.spmatrix) -> "BandedSPD | None":
        """The band form of ``matrix``, or None when its band is too wide to pay."""
        matrix = sp.csr_matrix(matrix)
        n = matrix.shape[0]
        best = None
        for order in (np.arange(n), reverse_cuthill_mckee(matrix, symmetric_mode=True)):
            rows, cols = matrix[order][:, order].nonzero()
            width = int(np.max(np.abs(rows - cols))) if rows.size else 0
            if best is None or width < best[0]:
                best = (width, order)
        return cls(matrix, best[1], best[0]) if best[0] <= _BANDED_LIMIT * n else None

    def solver(self, diagonal_change: np.ndarray | None = None
               ) -> Callable[[np.ndarray], np.ndarray] | None:
        """b ↦ (A + diag(diagonal_change))⁻¹ b, or None if that is not positive definite."""
        band = self.band
        if diagonal_change is not None:
            band = band.copy()
            band[self.width] += diagonal_change[self.order]
        try:
            factor = sla.cholesky_banded(band, lower=False, check_finite=False)
        except sla.LinAlgError:
            return None
        order, inverse = self.order, self.inverse

        def solve(b: np.ndarray) -> np.ndarray:
            return sla.cho_solve_banded((factor, False), b[order], check_finite=False)[inverse]

        return solve


class DiagonalFamily:
    """Solvers of A_S = S − Σ_{i∈S} d_i e_{k_i} e_{k_i}ᵀ + c u uᵀ for any subset S of m diagonal
    terms (the panel with any set of slack tethers, from the all-taut one). A narrow band is
    refactorised per subset (banded Cholesky, cheap); otherwise the subsets are Woodbury
    downdates of one sparse factorisation of the all-taut matrix."""

    def __init__(self, matrix: RankOneUpdated, index: np.ndarray, values: np.ndarray):
        self.matrix, self.index, self.values = matrix, np.asarray(index), np.asarray(values)
        self.banded = BandedSPD.of(matrix.sparse)
        self.downdates = None if self.banded is not None else \
            DiagonalDowndates(matrix.factorize(), self.index, self.values, matrix.shape[0])

    def solver(self, removed: np.ndarray) -> Callable[[np.ndarray], np.ndarray]:
        """The solver with the terms of the bool mask ``removed`` (m,) taken out."""
        if self.downdates is not None:
            return self.downdates.solver(removed)
        change = np.zeros(self.matrix.shape[0])
        change[self.index[removed]] = -self.values[removed]
        solve = self.banded.solver(change)
        if solve is None:
            raise ValueError("the step matrix lost positive definiteness (slack set)")
        return with_rank_one(solve, self.matrix.coef, self.matrix.u)


class DiagonalDowndates:
    """Solvers of A − Σ_{i∈S} d_i e_{k_i} e_{k_i}ᵀ for any subset S of m diagonal terms, from one
    factorisation of A (Woodbury): the panel with any set of slack tethers from the all-taut one.

    Setup: Z = A⁻¹ E (m solves, once). Per subset of size r: an r × r capacitance
    D_S⁻¹ − Z[k_S, S], factorised densely. Per solve: one solve with A plus an n × r product.
    """

    def __init__(self, solve: Callable[[np.ndarray], np.ndarray], index: np.ndarray,
                 values: np.ndarray, n: int):
        self.solve_base, self.index, self.values = solve, np.asarray(index), np.asarray(values)
        unit = np.zeros((n, self.index.size))
        unit[self.index, np.arange(self.index.size)] = 1.0
        self.Z = solve(unit)

    def solver(self, removed: np.ndarray) -> Callable[[np.ndarray], np.ndarray]:
        """b ↦ (A − Σ_{i removed} d_i e_{k_i} e_{k_i}ᵀ)⁻¹ b; ``removed`` is a bool mask (m,)."""
        s = np.flatnonzero(removed)
        if s.size == 0:
            return self.solve_base
        z = self.Z[:, s]
        capacitance = np.diag(1.0 / self.values[s]) - z[self.index[s], :]
        factors = sla.lu_factor(capacitance)
        rows = self.index[s]

        def solve(b: np.ndarray) -> np.ndarray:
            y = self.solve_base(b)
            return y + z @ sla.lu_solve(factors, y[rows])

        return solve
