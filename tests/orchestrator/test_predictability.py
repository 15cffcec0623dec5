"""The predictability numerics against systems whose answer is known in closed form: a linear
oscillator (exponent 0), a saddle ẍ = λ²x (exponent λ, horizon from sinh), Arnold's cat map
(exponent ln((3 + √5)/2) per iteration, saturating on the torus), and the envelope against its
members."""
from __future__ import annotations

import math

import numpy as np
import pytest

from orchestrator.results import predictability as pr


def _nudges(count: int, size: float, seed: int = 19) -> np.ndarray:
    return size * np.random.default_rng(seed).standard_normal(count)


def test_linear_oscillator_has_no_growth():
    """x = cos ωt + (1 + δᵢ) sin ωt: the spread is Δδ |sin ωt|, the same in every period.
    The block maxima differ only by the sampling of |sin| near its peak, ≤ (ω dt)²/8 =
    1.2e-4 relative at 200 samples a period, over 19 periods between the first and the last
    block: |λ T| ≤ 1e-5; 1e-4 leaves room."""
    period, per = 2 * math.pi, 200
    t = np.arange(20 * per + 1) * (period / per)
    d = _nudges(8, 1e-7)
    members = np.stack([np.cos(t) + (1 + di) * np.sin(t) for di in d])[:, :, None]
    s = pr.spread(members)[:, 0]
    g = pr.growth(t, s, pr.amplitude(members)[0], period)
    assert abs(g.exponent * period) < 1e-4
    assert g.horizon is None and g.blocks == 20
    assert g.window == (pytest.approx(t[np.argmax(s[:per])]), pytest.approx(
        t[-per - 1 + np.argmax(s[-per - 1:])]))


def test_saddle_exponent_and_horizon():
    """x = cos Ωt + δᵢ sinh(λt)/λ: the spread is Δδ sinh(λt)/λ, so the horizon solves
    Δδ sinh(λt)/λ = f A (A from the members), found to the sample; the fit over blocks of
    1/λ sees ln sinh = λt − ln 2 + ln(1 − e^{−2λt}), whose last term (−0.145 in the first
    block, −0.018 in the second) biases the slope by 0.3 % over 18 blocks: 1 % bounds it."""
    lam, omega = 1.0, 2 * math.pi * 3.0
    t = np.linspace(0.0, 22.0, 22001)
    d = _nudges(6, 1e-9)
    members = np.stack([np.cos(omega * t) + di * np.sinh(lam * t) / lam for di in d])
    members = members[:, :, None]
    amp = pr.amplitude(members)[0]
    g = pr.growth(t, pr.spread(members)[:, 0], amp, 1.0 / lam)
    width = d.max() - d.min()
    truth = math.asinh(pr.FRACTION * amp * lam / width) / lam
    assert g.horizon == pytest.approx(truth, abs=t[1] - t[0])
    assert g.exponent == pytest.approx(lam, rel=0.01)
    assert g.window[1] < g.horizon < g.window[1] + 2.0 / lam    # saturation ends the window


def test_cat_map_exponent_until_saturation():
    """Arnold's cat map on the unit torus stretches by μ = (3 + √5)/2 per iteration; a nudge
    of 1e-10 in x reaches 0.1 after ln(1e9)/ln μ ≈ 21.5 iterations, then fills the torus.
    The fit starts at the nudge, where the stable component (1/μ² of the unstable after one
    iteration) still adds a little: the slope is within 1 % of ln μ."""
    mu = (3 + math.sqrt(5)) / 2
    d = 1e-10 * np.arange(8) / 7
    x, y = 0.3 + d, np.full(d.size, 0.6)
    xs = [x.copy()]
    for _ in range(40):
        x, y = (2 * x + y) % 1.0, (x + y) % 1.0
        xs.append(x.copy())
    members = np.array(xs).T[:, :, None]
    t = np.arange(41.0)
    s = pr.spread(members)[:, 0]
    g = pr.growth(t, s, pr.amplitude(members)[0], 1.0)
    assert g.exponent == pytest.approx(math.log(mu), rel=0.01)
    assert 19 <= g.horizon <= 23 and g.window[1] == g.horizon - 1
    assert s[-10:].max() > 0.3           # saturated: the spread is as large as the torus


def test_round_off_floor_starts_the_window():
    """Blocks at rounding level (≤ 1e-12 A) before the growth are not part of the window."""
    t = np.arange(100.0)
    s = np.where(t < 30, 1e-16, 1e-8 * np.exp(0.5 * (t - 30)))
    g = pr.growth(t, s, 1.0, 10.0)
    assert g.window[0] >= 30 and g.exponent == pytest.approx(0.5, rel=1e-9)


def test_identical_members_have_no_exponent():
    t = np.arange(50.0)
    members = np.tile(np.sin(t), (3, 1))[:, :, None]
    g = pr.growth(t, pr.spread(members)[:, 0], 1.0, 5.0)
    assert g.exponent is None and g.horizon is None and g.blocks == 0


def test_envelope_against_its_members():
    """Every member lies within [min, max]; at each time at least half the members are ≤ the
    median and half ≥; a twin's spread is |x₁ − x₀| and its std half of it."""
    rng = np.random.default_rng(5)
    members = rng.standard_normal((7, 50, 3)).cumsum(axis=1)
    env = pr.envelope(members)
    assert np.all(members >= env.minimum) and np.all(members <= env.maximum)
    assert np.all((members <= env.median).sum(axis=0) >= 4)
    assert np.all((members >= env.median).sum(axis=0) >= 4)
    assert np.array_equal(env.spread, pr.spread(members))
    twin = members[:2]
    env2 = pr.envelope(twin)
    assert np.allclose(env2.spread, np.abs(twin[1] - twin[0]))
    assert np.allclose(env2.std, np.abs(twin[1] - twin[0]) / 2)
    assert np.array_equal(pr.maxima(members), np.abs(members).max(axis=1))


def test_distribution_of_a_maximum():
    dist = pr.distribution([3.0, 1.0, 2.0])
    assert dist == {"min": 1.0, "median": 2.0, "max": 3.0,
                    "std": pytest.approx(math.sqrt(2 / 3)), "values": [3.0, 1.0, 2.0]}


def test_one_run_is_not_an_ensemble():
    with pytest.raises(ValueError, match="m >= 2"):
        pr.spread(np.zeros((1, 5, 3)))
