"""The master's algorithms by name — what a scenario's ``simulation.algorithm`` and an SSP
run's settings choose from — and their extrapolation when it is ``auto``."""
from __future__ import annotations

from orchestrator.master.algorithms import Algorithm, GaussSeidel, IterativeGaussSeidel, Jacobi
from orchestrator.master.strong import StrongCoupling

ALGORITHMS = ("jacobi", "gauss-seidel", "iterative", "strong")
# "auto" extrapolation: linear extrapolation in Jacobi destabilises the SSPS's added-mass
# coupling (θ̈ ↔ torque, gain μ ≈ 0.15 = panel / rigid rotary inertia): both connections are
# extrapolated and delayed, so the loop z² = μ (2 − 1/z)² has a root beyond −1 (9μ > 1 at
# z = −1); with zero-order hold z² = μ, |z| ≈ 0.4. Gauss-Seidel closes the loop once:
# z² + 2μz − μ = 0, stable, and linear extrapolation makes it second order.
AUTO_EXTRAPOLATION = {"jacobi": "zoh", "gauss-seidel": "linear"}


def algorithm_for(name: str, order: list[str], extrapolation: str = "auto",
                  tolerance: float = 1e-9, max_iterations: int = 30) -> Algorithm:
    """The algorithm ``name`` (one of ``ALGORITHMS``) over the slaves in ``order``, its
    extrapolation ``"auto"`` resolved (``AUTO_EXTRAPOLATION``)."""
    if name not in ALGORITHMS:
        raise ValueError(f"algorithm {name!r} not in {ALGORITHMS}")
    if extrapolation == "auto":
        extrapolation = AUTO_EXTRAPOLATION.get(name, "linear")
    if name == "jacobi":
        return Jacobi(extrapolation)
    if name == "gauss-seidel":
        return GaussSeidel(order, extrapolation)
    if name == "strong":
        return StrongCoupling(order, tolerance, max_iterations)
    return IterativeGaussSeidel(order, tolerance, max_iterations)
