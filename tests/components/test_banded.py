"""The compiled banded Cholesky against dense numpy on random symmetric positive definite band
matrices: solves, the band mat-vec and quadratic forms, the band
order and the rank-one (Sherman–Morrison) solver. Tolerances are a few hundred ulps of the
condition numbers used (below 1e3), hence 1e-11 relative."""
import numpy as np
import pytest
import scipy.sparse as sp

from components.banded import (band_form, band_rows, banded_solver, cho_solve_banded,
                               cholesky_banded, symmetric_band_matvec_pair,
                               symmetric_band_quadratic_pair)

N, WIDTH = 60, 5
TOLERANCE = 1e-11


def random_band(rng, n=N, width=WIDTH) -> np.ndarray:
    """Dense symmetric, diagonally dominant (so positive definite) band matrix."""
    a = np.zeros((n, n))
    for k in range(1, width + 1):
        off = rng.uniform(-1.0, 1.0, n - k)
        a += np.diag(off, k) + np.diag(off, -k)
    return a + np.diag(2.0 * width + rng.uniform(0.5, 1.5, n))


def rows_of(a: np.ndarray, width=WIDTH) -> np.ndarray:
    return band_rows(sp.csr_matrix(a), np.arange(a.shape[0]), width)


def relative(x, y) -> float:
    return float(np.abs(x - y).max() / np.abs(y).max())


def test_solve_matches_dense_for_several_right_hand_sides():
    rng = np.random.default_rng(0)
    a = random_band(rng)
    u, ok = cholesky_banded(rows_of(a))
    assert ok
    b = rng.standard_normal((4, N))
    x = cho_solve_banded(u, b)
    assert relative(x, np.linalg.solve(a, b.T).T) < TOLERANCE


def test_not_positive_definite_is_reported():
    rng = np.random.default_rng(1)
    a = random_band(rng)
    a[7, 7] = -1.0
    assert not cholesky_banded(rows_of(a))[1]


def test_symmetric_band_matvec_pair_matches_dense():
    rng = np.random.default_rng(8)
    a, b = random_band(rng), random_band(rng)
    x, y = rng.standard_normal(N), rng.standard_normal(N)
    product = symmetric_band_matvec_pair(rows_of(a), x, rows_of(b), y)
    assert relative(product, a @ x + b @ y) < TOLERANCE


def test_symmetric_band_quadratic_pair_matches_dense():
    rng = np.random.default_rng(9)
    a, b = random_band(rng), random_band(rng)
    x, y = rng.standard_normal(N), rng.standard_normal(N)
    qa, qb = symmetric_band_quadratic_pair(rows_of(a), x, rows_of(b), y)
    assert qa == pytest.approx(x @ a @ x, rel=TOLERANCE)
    assert qb == pytest.approx(y @ b @ y, rel=TOLERANCE)


def test_band_form_finds_the_band_of_a_shuffled_matrix():
    rng = np.random.default_rng(5)
    a = random_band(rng)
    shuffle = rng.permutation(N)
    shuffled = sp.csr_matrix(a[shuffle][:, shuffle])
    rows, order = band_form(shuffled, limit=1.0)
    assert rows.shape[1] - 1 <= 3 * WIDTH, "reverse Cuthill–McKee narrows the band"
    assert band_form(shuffled, limit=0.01) is None, "too wide a band for the limit"
    x = rng.standard_normal(N)
    back = np.empty(N)
    back[order] = symmetric_band_matvec_pair(rows, x[order], rows, np.zeros(N))
    assert relative(back, shuffled @ x) < TOLERANCE


@pytest.mark.parametrize("coef", [0.0, -0.3, 2.0])
def test_banded_solver_with_a_rank_one_term(coef):
    """(S + c u uᵀ)⁻¹ b by Sherman–Morrison, as the panel's mass-centre term needs."""
    rng = np.random.default_rng(6)
    a = random_band(rng)
    u = rng.uniform(0.0, 0.2, N)
    solve = banded_solver(sp.csr_matrix(a), coef, u)
    b = rng.standard_normal(N)
    assert relative(solve(b), np.linalg.solve(a + coef * np.outer(u, u), b)) < TOLERANCE
