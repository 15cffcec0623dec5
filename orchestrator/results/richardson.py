"""Step convergence: the observed order of a quantity computed at steps h, h/r, h/r², … and
Richardson's estimate of the error of each (docs/predictability.md §3). Pure numerics.

For Q(h) = Q* + C hᵖ + o(hᵖ), three steps give the observed order
p = ln(|Q(h) − Q(h/r)| / |Q(h/r) − Q(h/r²)|) / ln r and the extrapolation
Q* ≈ Q(h/r²) + (Q(h/r²) − Q(h/r)) / (rᵖ − 1); the error of Q(hᵢ) is estimated as Q(hᵢ) − Q*.
The observed order is used when it is *asymptotic* — within a factor 2 of the scheme's formal
order (2 for Newmark's average acceleration) — and the formal order otherwise (the
differences do not shrink steadily: a kink, or the quantity is converged to its noise).
A time series is compared on the coarsest step's grid by the largest difference between
successive steps, e(hᵢ) = max_t |x_{hᵢ}(t) − x_{hᵢ₊₁}(t)|, whose ratio gives p, and the error
of x_{hᵢ} is e(hᵢ) rᵖ/(rᵖ − 1) (the finest: e/(rᵖ − 1)).
"""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np

FORMAL_ORDER = 2.0          # Newmark's average acceleration, every step here


def observed_order(coarse: float, middle: float, fine: float, ratio: float = 2.0
                   ) -> float | None:
    """p from Q at h, h/r, h/r² (None when the differences vanish or change sign: the
    quantity does not converge monotonically there)."""
    d1, d2 = coarse - middle, middle - fine
    if d1 == 0.0 or d2 == 0.0 or (d1 > 0) != (d2 > 0):
        return None
    return math.log(abs(d1) / abs(d2)) / math.log(ratio)


def order_of_differences(differences: Sequence[float], ratio: float = 2.0
                         ) -> list[float | None]:
    """p between successive sizes e(h), e(h/r), … of differences (or of errors, ≥ 0):
    ln(e(hᵢ) / e(hᵢ₊₁)) / ln r."""
    return [math.log(a / b) / math.log(ratio) if a > 0 and b > 0 else None
            for a, b in zip(differences, differences[1:])]


def usable(order: float | None, formal: float) -> tuple[float, bool]:
    """(the order to extrapolate with, whether it is the observed one): the observed order
    when it lies within a factor 2 of ``formal``, else ``formal``."""
    if order is not None and formal / 2 <= order <= 2 * formal:
        return order, True
    return formal, False


def richardson(values: Sequence[float], ratio: float = 2.0, formal: float = FORMAL_ORDER
               ) -> dict:
    """The Richardson analysis of Q at h, h/r, h/r², … (at least three, coarsest first):
    ``orders`` (observed p of each three in a row), ``order`` (the finest three's),
    ``order_used`` and ``asymptotic`` (``usable``), ``extrapolated`` Q* and ``errors``
    Q(hᵢ) − Q* of each step."""
    q = [float(x) for x in values]
    if len(q) < 3:
        raise ValueError(f"richardson: {len(q)} values; need three steps or more")
    orders = [observed_order(a, b, c, ratio) for a, b, c in zip(q, q[1:], q[2:])]
    p, asymptotic = usable(orders[-1], formal)
    star = q[-1] + (q[-1] - q[-2]) / (ratio ** p - 1.0)
    return {"orders": orders, "order": orders[-1], "order_used": p, "asymptotic": asymptotic,
            "extrapolated": star, "errors": [x - star for x in q]}


def series_differences(series: Sequence[np.ndarray], ratio: int = 2) -> list[np.ndarray]:
    """max_t |x_{hᵢ}(t) − x_{hᵢ₊₁}(t)| per column (k,) of each successive pair of series
    (n_i, k) sampled every step hᵢ = h / rⁱ from the same start (coarsest first), compared
    on the coarsest grid (every rⁱ-th sample) over the coarsest run's length."""
    n = len(series[0])
    grids = [np.asarray(x, float)[::ratio ** i][:n] for i, x in enumerate(series)]
    short = [i for i, g in enumerate(grids) if len(g) < n]
    if short:
        raise ValueError(f"series_differences: step h/{ratio ** short[0]} ran shorter "
                         f"than the coarsest step")
    return [np.max(np.abs(a - b), axis=0) for a, b in zip(grids, grids[1:])]


def series_errors(differences: Sequence[float], ratio: float = 2.0,
                  formal: float = FORMAL_ORDER) -> dict:
    """The error estimate of each step's series from the differences e(hᵢ) between successive
    steps (at least two): ``orders`` of the differences, ``order_used`` and ``asymptotic``
    (the finest pair's, ``usable``), and ``errors``: e(hᵢ) rᵖ/(rᵖ − 1) for every step but the
    finest, e(h_last)/(rᵖ − 1) for it."""
    e = [float(x) for x in differences]
    if len(e) < 2:
        raise ValueError(f"series_errors: {len(e)} differences; need three steps or more")
    orders = order_of_differences(e, ratio)
    p, asymptotic = usable(orders[-1], formal)
    factor = ratio ** p
    errors = [x * factor / (factor - 1.0) for x in e] + [e[-1] / (factor - 1.0)]
    return {"orders": orders, "order_used": p, "asymptotic": asymptotic, "errors": errors}
