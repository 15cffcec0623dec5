"""Natural modes at an equilibrium, in the paper's and in the physical definition.

- ``undamped``: K φ = ω² M φ without G — the paper's numbers (docs/physics.md).
- ``gyroscopic``: (λ² M + λ G + K) q = 0 with λ = iω — the physical frequencies.
Both use shift-invert about 0 on sparse factorisations of K (the rank-one mass-centre terms
are handled by ``RankOneUpdated``), so only the lowest modes are computed.

Labels the paper's way: kinetic-energy shares M_ii |q_i|² / q^H M q for roll, pitch, yaw and
q_δ^H M̃ q_δ / q^H M q for the panel; the largest share names the mode (panel → "bending").
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import scipy.sparse.linalg as spla

from components.structure.equilibrium import Equilibrium
from components.structure.floating_frame import N_ATTITUDE, FloatingFrameModel

DEFINITIONS = ("undamped", "gyroscopic")
ATTITUDE_NAMES = ("roll", "pitch", "yaw")
_DENSE_LIMIT = 64  # below this many DOFs ARPACK cannot return enough modes: solve densely


def _start_vector(n: int) -> np.ndarray:
    """A fixed ARPACK start vector: repeatable results (ARPACK's own is random). Random, not
    constant, so that it is not orthogonal to the antisymmetric (attitude) modes."""
    return np.random.default_rng(0).standard_normal(n)


@dataclass(frozen=True)
class Mode:
    """One natural mode; ``vector`` is the full state shape (complex for gyroscopic)."""

    frequency_Hz: float
    label: str
    shares: dict
    vector: np.ndarray
    w_grid: np.ndarray        # real mode shape at the tether nodes, max |·| over the state = 1
    definition: str

    @property
    def attitude(self) -> np.ndarray:
        """(roll, pitch, yaw) part of the normalised real mode shape [rad per unit]."""
        return _real_shape(self.vector)[:N_ATTITUDE]

    def to_dict(self) -> dict:
        return {"frequency_Hz": self.frequency_Hz, "label": self.label, "shares": self.shares}


def natural_modes(model: FloatingFrameModel, equilibrium: Equilibrium,
                  kind: str = "undamped", count: int = 10) -> list[Mode]:
    """The ``count`` lowest modes about ``equilibrium`` (slack tethers carry no stiffness)."""
    if kind not in DEFINITIONS:
        raise ValueError(f"kind = {kind!r}: expected one of {DEFINITIONS}")
    if count < 1:
        raise ValueError(f"count = {count!r}: must be >= 1")
    stiffness, mass = model.stiffness(equilibrium.taut), model.mass
    count = min(count, model.n_dofs - 1 if kind == "undamped" else model.n_dofs)
    if kind == "undamped":
        omega, vectors = _undamped(stiffness, mass, count)
    else:
        omega, vectors = _gyroscopic(stiffness, mass, model.gyroscopic, count)
    modes = [_mode(model, w, v, kind) for w, v in zip(omega, vectors.T)]
    return sorted(modes, key=lambda m: m.frequency_Hz)


def rayleigh_beta(modes: list[Mode], zeta: float) -> float:
    """β = 2 ζ1 / ω1 [s] of C_p + C_t = β (K_p + K_t), ω1 the first panel-bending mode."""
    bending = [m for m in modes if m.label == "bending"]
    if not bending:
        raise ValueError("no panel-bending mode among the modes: compute more modes")
    return 2.0 * zeta / (2.0 * np.pi * bending[0].frequency_Hz)


def _undamped(stiffness, mass, count):
    n = stiffness.shape[0]
    if n <= _DENSE_LIMIT:
        lam, vec = sla.eigh(stiffness.toarray(), mass.toarray())
        lam, vec = lam[:count], vec[:, :count]
    else:
        solve = stiffness.factorize()
        op = spla.LinearOperator((n, n), matvec=lambda x: stiffness @ x, dtype=float)
        m_op = spla.LinearOperator((n, n), matvec=lambda x: mass @ x, dtype=float)
        inv = spla.LinearOperator((n, n), matvec=solve, dtype=float)
        lam, vec = spla.eigsh(op, k=count, M=m_op, sigma=0.0, OPinv=inv, which="LM",
                              v0=_start_vector(n))
    if np.any(lam <= 0.0):
        raise ValueError("the stiffness is not positive definite at this equilibrium")
    return np.sqrt(lam), vec


def _gyroscopic(stiffness, mass, gyro, count):
    """Eigenvalues μ = 1/λ of OP [q; p] = [−K⁻¹ (M p + G q); q], largest |μ| first."""
    n = stiffness.shape[0]
    if n <= _DENSE_LIMIT:
        k, m, g = stiffness.toarray(), mass.toarray(), gyro.toarray()
        a = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(m, k),
                                                      -np.linalg.solve(m, g)]])
        lam, vec = np.linalg.eig(a)
    else:
        solve = stiffness.factorize()

        def matvec(z):
            q, p = z[:n], z[n:]
            return np.concatenate([-solve(mass @ p + gyro @ q), q])

        op = spla.LinearOperator((2 * n, 2 * n), matvec=matvec, dtype=float)
        mu, vec = spla.eigs(op, k=min(2 * count, 2 * n - 2), which="LM",
                            v0=_start_vector(2 * n))
        lam = 1.0 / mu
    keep = np.argsort(np.abs(lam.imag))
    keep = [i for i in keep if lam[i].imag > 0.0][:count]
    return lam[keep].imag, vec[:n, keep]


def energy_shares(model: FloatingFrameModel, vector: np.ndarray) -> tuple[dict, str]:
    """(kinetic-energy shares, label) of a mode shape ``vector`` [roll, pitch, yaw, δ] (complex
    for the gyroscopic problem): M_ii |q_i|² / qᴴMq for the angles, q_δᴴ M̃ q_δ / qᴴMq for the
    panel; the largest names the mode (panel → "bending")."""
    mass = model.mass
    total = np.real(np.vdot(vector, mass @ vector))
    diag = mass.sparse.diagonal()
    shares = {name: float(diag[i] * abs(vector[i]) ** 2 / total)
              for i, name in enumerate(ATTITUDE_NAMES)}
    panel = vector.copy()
    panel[:N_ATTITUDE] = 0.0
    shares["panel"] = float(np.real(np.vdot(panel, mass @ panel)) / total)
    label = max(shares, key=shares.get)
    return shares, "bending" if label == "panel" else label


def _mode(model: FloatingFrameModel, omega: float, vector: np.ndarray, kind: str) -> Mode:
    shares, label = energy_shares(model, vector)
    shape = _real_shape(vector)
    return Mode(float(omega / (2.0 * np.pi)), label, shares, vector, model.tether_w(shape),
                kind)


def _real_shape(vector: np.ndarray) -> np.ndarray:
    """Rotate a (complex) mode so its largest entry is real, take the real part, max |·| = 1."""
    v = np.asarray(vector)
    if np.iscomplexobj(v):
        v = np.real(v * np.exp(-1j * np.angle(v[np.argmax(np.abs(v))])))
    return v / np.max(np.abs(v))
