"""Richardson's estimate and the observed order against integrators of known order on
y' = −y, y(0) = 1, whose value at t = 1 is e⁻¹: explicit Euler (order 1) and the trapezoidal
rule (order 2, the scheme of every Newmark step here)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from orchestrator.results import richardson as ri

STEPS = (0.1, 0.05, 0.025, 0.0125)


def euler(h: float) -> float:
    return (1.0 - h) ** round(1.0 / h)


def trapezoid(h: float) -> float:
    return ((1.0 - h / 2) / (1.0 + h / 2)) ** round(1.0 / h)


@pytest.mark.parametrize("method, order", [(euler, 1), (trapezoid, 2)])
def test_observed_order_and_error_estimate(method, order):
    """The error is C hᵖ (1 + O(h)): the observed order is p to within the next term's share
    (≤ 5 % at these steps, measured 2.3 % and 0.02 %), and the estimated error of each step
    is its true error to the same share."""
    q = [method(h) for h in STEPS]
    out = ri.richardson(q, formal=order)
    assert out["order"] == pytest.approx(order, rel=0.05) and out["asymptotic"]
    truth = [x - math.exp(-1.0) for x in q]
    assert out["errors"] == pytest.approx(truth, rel=0.05)
    assert abs(out["extrapolated"] - math.exp(-1)) < abs(truth[-1]) / 10


def test_the_formal_order_when_the_observed_one_is_not_asymptotic():
    """Differences that change sign give no order, and one far from the formal order is not
    trusted: the formal order extrapolates, and the analysis says so."""
    out = ri.richardson([1.0, 1.2, 1.1])
    assert out["order"] is None and not out["asymptotic"] and out["order_used"] == 2.0
    assert out["extrapolated"] == pytest.approx(1.1 - 0.1 / 3)
    steep = ri.richardson([1.0, 1.0 + 2 ** -10, 1.0 + 2 ** -10 + 2 ** -20])   # p = 10
    assert steep["order"] == pytest.approx(10.0) and not steep["asymptotic"]
    with pytest.raises(ValueError, match="three"):
        ri.richardson([1.0, 2.0])


def test_series_errors_of_euler_trajectories():
    """y_h(t) by Euler at h, h/2, h/4 compared on the coarsest grid: the differences halve
    with the step (order 1 to within 5 %), and the estimated error of each trajectory is its
    true largest error against e^(−t) to within 5 %."""
    series, truth = [], []
    for h in STEPS[:3]:
        n = round(1.0 / h)
        t = np.arange(n + 1) * h
        series.append(((1.0 - h) ** np.arange(n + 1))[:, None])
        truth.append(float(np.max(np.abs(series[-1][:, 0] - np.exp(-t)))))
    diffs = ri.series_differences(series)
    out = ri.series_errors([float(e[0]) for e in diffs], formal=1.0)
    assert out["orders"][0] == pytest.approx(1.0, rel=0.05) and out["asymptotic"]
    assert out["errors"] == pytest.approx(truth, rel=0.05)
    with pytest.raises(ValueError, match="shorter"):
        ri.series_differences([series[0], series[1][:5]])
