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
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from components.banded import banded_solver


# Largest matrix whose inertia falls back to a dense eigendecomposition: the matrix and
# LAPACK's workspace take ~24 n² bytes, 5 GiB at 15,000 (panel.nx = 10000 asked for 1.5 TiB).
DENSE_INERTIA_MAX = 15_000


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
        gets a compiled banded Cholesky plus Sherman–Morrison for the rank-one term — several
        times faster per solve than a sparse LU, which is what a time loop pays for; anything
        else one sparse LU of the bordered matrix.
        """
        solve = banded_solver(self.sparse, self.coef, self.u)
        if solve is not None:
            return solve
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
            n = self.shape[0] + (self.coef != 0.0)
            if n > DENSE_INERTIA_MAX:
                raise RuntimeError(
                    f"the {self.shape[0]:,}-DOF matrix has no stable symmetric LDLᵀ (a zero or "
                    f"off-diagonal pivot, or an inaccurate solve), and its inertia by a dense "
                    f"eigendecomposition would take {24 * n * n / 2 ** 30:.0f} GiB: give the "
                    "mesh elements of less extreme aspect or fewer DOFs")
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
