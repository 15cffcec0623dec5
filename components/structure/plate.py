"""The 12-DOF rectangular plate-bending element (Adini–Clough–Melosh).

Per node the paper's DOFs (Eq. 1): δ = [w, φx = ∂w/∂y, φy = −∂w/∂x], w positive along −z
(toward the bus). The displacement is the 12-term polynomial
    w = Σ c_k P_k,  P = [1, ξ, η, ξ², ξη, η², ξ³, ξ²η, ξη², η³, ξ³η, ξη³],
ξ = x/a, η = y/b, on an a × b rectangle; the element is non-conforming but passes the
constant-curvature patch test and converges (O(h²)) for Kirchhoff plates.
Node order: (0, 0), (a, 0), (a, b), (0, b).
Curvatures κ = [w_xx, w_yy, 2 w_xy] = B δ; moments D_b κ,
D_b = D [[1, ν, 0], [ν, 1, 0], [0, 0, (1 − ν)/2]].
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

NODE_XI = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
_EXPONENTS = np.array([(0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2),
                       (3, 0), (2, 1), (1, 2), (0, 3), (3, 1), (1, 3)])
# (w, w_x, w_y) = T (w, φx, φy) per node: w_x = −φy, w_y = φx (the paper's Eq. 1)
_PAPER_TO_SLOPES = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])


def _monomials(xi, eta, dxi: int = 0, deta: int = 0) -> np.ndarray:
    """∂^(dxi+deta) P / ∂ξ^dxi ∂η^deta at the points (xi, eta); shape (npts, 12)."""
    xi, eta = np.atleast_1d(xi).astype(float), np.atleast_1d(eta).astype(float)
    out = np.zeros((xi.size, len(_EXPONENTS)))
    for k, (p, q) in enumerate(_EXPONENTS):
        if p < dxi or q < deta:
            continue
        cp = np.prod(np.arange(p, p - dxi, -1)) if dxi else 1.0
        cq = np.prod(np.arange(q, q - deta, -1)) if deta else 1.0
        out[:, k] = cp * cq * xi ** (p - dxi) * eta ** (q - deta)
    return out


@dataclass(frozen=True)
class PlateElement:
    """Shape functions of one a × b element [m] acting on the paper's 12 nodal DOFs."""

    a: float
    b: float

    def __post_init__(self):
        rows = []
        for xi, eta in NODE_XI:
            rows += [_monomials(xi, eta)[0], _monomials(xi, eta, 1, 0)[0],
                     _monomials(xi, eta, 0, 1)[0]]
        scale = np.kron(np.eye(4), np.diag([1.0, self.a, self.b]))  # (w, a w_x, b w_y)
        paper = np.kron(np.eye(4), _PAPER_TO_SLOPES)
        object.__setattr__(self, "_coeff", np.linalg.solve(np.array(rows), scale @ paper))

    def shape(self, xi, eta) -> np.ndarray:
        """N(ξ, η): w = N δ_e; shape (npts, 12)."""
        return _monomials(xi, eta) @ self._coeff

    def curvature_matrix(self, xi, eta) -> np.ndarray:
        """B(ξ, η): [w_xx, w_yy, 2 w_xy] = B δ_e [1/m]; shape (npts, 3, 12)."""
        a, b = self.a, self.b
        rows = (_monomials(xi, eta, 2, 0) / a ** 2, _monomials(xi, eta, 0, 2) / b ** 2,
                2.0 * _monomials(xi, eta, 1, 1) / (a * b))
        return np.stack([r @ self._coeff for r in rows], axis=1)


def _gauss_01(order: int = 4):
    """Tensor Gauss–Legendre points and weights on [0, 1]²; order 4 is exact to degree 7."""
    g, w = np.polynomial.legendre.leggauss(order)
    g, w = 0.5 * (g + 1.0), 0.5 * w
    xi, eta = np.meshgrid(g, g, indexing="ij")
    return xi.ravel(), eta.ravel(), np.outer(w, w).ravel()


def bending_constitutive(D: float, nu: float) -> np.ndarray:
    """D_b [N m]: moments = D_b [w_xx, w_yy, 2 w_xy] for an isotropic Kirchhoff plate."""
    return D * np.array([[1.0, nu, 0.0], [nu, 1.0, 0.0], [0.0, 0.0, (1.0 - nu) / 2.0]])


def plate_element_stiffness(a: float, b: float, D: float, nu: float) -> np.ndarray:
    """K_e = ∫ Bᵀ D_b B dA [N/m, N, N m] (12 × 12)."""
    xi, eta, wq = _gauss_01()
    B = PlateElement(a, b).curvature_matrix(xi, eta)
    return a * b * np.einsum("q,qik,ij,qjl->kl", wq, B, bending_constitutive(D, nu), B)


def plate_element_mass(a: float, b: float, rho: float) -> np.ndarray:
    """Consistent mass M_e = ρ ∫ Nᵀ N dA [kg, kg m, kg m²] (12 × 12); ρ areal [kg/m²]."""
    xi, eta, wq = _gauss_01()
    N = PlateElement(a, b).shape(xi, eta)
    return rho * a * b * np.einsum("q,qk,ql->kl", wq, N, N)


def plate_element_thermal_load(a: float, b: float, D: float, nu: float) -> np.ndarray:
    """f_T1 = ∫ Bᵀ D_b [1, 1, 0]ᵀ dA [N m]: the load per unit thermal curvature κ_T.

    The strain energy with a free thermal curvature κ_T is ½ δᵀ K δ − κ_T f_T1ᵀ δ + const.
    """
    xi, eta, wq = _gauss_01()
    B = PlateElement(a, b).curvature_matrix(xi, eta)
    moment = bending_constitutive(D, nu) @ np.array([1.0, 1.0, 0.0])
    return a * b * np.einsum("q,qik,i->k", wq, B, moment)


def plate_element_moments(a: float, b: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(∫ N dA, ∫ ξ a N dA, ∫ η b N dA) over one element, local origin at node 0 [m², m³, m³].

    With the element's origin (x0, y0): ∫ x N dA = x0 ∫ N dA + ∫ ξ a N dA, likewise in y.
    """
    xi, eta, wq = _gauss_01()
    N = PlateElement(a, b).shape(xi, eta)
    area = a * b * wq
    return area @ N, (area * xi * a) @ N, (area * eta * b) @ N
