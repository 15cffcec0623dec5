"""Newmark average acceleration (γ = ½, β = ¼), the one time scheme of every component.

Unconditionally stable, second order, no numerical damping, and energy-conserving for linear
undamped systems. A step enforces the equation of motion at its end:
    x₁ = x̃ + β h² a₁,  v₁ = ṽ + γ h a₁,  with the predictors
    x̃ = x₀ + h v₀ + (½ − β) h² a₀,  ṽ = v₀ + (1 − γ) h a₀.
Because every component uses it, a master that iterates the coupling to convergence
reproduces the monolithic solve of the coupled equations.
Compiled with numba so that the compiled integrators call them too (from Python they take
arrays or floats alike).
"""
from __future__ import annotations

from components.kernel_cache import kernel


GAMMA, BETA = 0.5, 0.25


@kernel
def predict(x, v, a, h: float):
    """Predictors (x̃, ṽ) of a step of ``h`` [s] from (x, v, a) at its start."""
    return x + h * v + (0.5 - BETA) * h * h * a, v + (1.0 - GAMMA) * h * a


@kernel
def correct(x_pred, v_pred, a, h: float):
    """(x₁, v₁) at the end of the step from the predictors and the end acceleration a₁."""
    return x_pred + BETA * h * h * a, v_pred + GAMMA * h * a
