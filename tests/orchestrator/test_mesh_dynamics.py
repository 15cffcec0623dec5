"""The report's dynamics mesh convergence: e = 1 against e = 2 over the predictable window —
the maxima there, their change, the largest difference and when the runs part — checked on
histories of known shape."""
import numpy as np
import pytest

from orchestrator.report.mesh_dynamics import FRACTION, render, window_comparison
from orchestrator.results.histories import History

PERIOD = 5000.0
TIMES = np.arange(0.0, 10 * PERIOD, 5.0)


def _history(angles) -> History:
    return History(TIMES, np.column_stack(angles))


def test_the_window_holds_the_mesh_difference_and_says_when_the_runs_part():
    """The fine run is the coarse one × (1 + 1e-3) until 6 orbits, then parts from it
    linearly in time: within the window only the 1e-3 counts, and the parting is found where
    the difference crosses 10 % of the amplitude."""
    orbit = TIMES / PERIOD
    base = [1e-3 * np.sin(2 * np.pi * orbit), 5e-3 * np.sin(np.pi * orbit / 2) ** 2 *
            np.exp(-(orbit - 1.5) ** 2), 2e-3 * np.cos(2 * np.pi * orbit)]
    drift = np.where(orbit > 6, (orbit - 6) * 1e-3, 0.0)
    fine = [(1 + 1e-3) * b + drift for b in base]
    c = window_comparison(_history(base), _history(fine), PERIOD)
    for axis in ("roll", "yaw"):
        assert c[axis]["window"] == (0.0, 4.0)
        assert c[axis]["change"] == pytest.approx(1e-3, rel=1e-6)
        assert c[axis]["difference"] == pytest.approx(1e-3, rel=1e-6)
        amplitude = c[axis]["coarse"]
        assert c[axis]["apart_orbits"] == pytest.approx(6 + FRACTION * amplitude / 1e-3,
                                                        abs=2 * 5.0 / PERIOD)
    assert c["pitch"]["window"] == (1.0, 2.0)            # the orbit of its maximum
    assert c["pitch"]["coarse"] == pytest.approx(np.max(np.abs(base[1][(orbit >= 1) &
                                                                        (orbit <= 2)])))
    assert "| 6.10 |" in "\n".join(render(c))             # roll parts at 6.1 orbits


def test_runs_that_never_part_and_a_run_shorter_than_the_window():
    short = TIMES[TIMES < 0.1 * PERIOD]
    angles = np.column_stack([np.sin(short), np.cos(short), short]) * 1e-3 + 1e-4
    c = window_comparison(History(short, angles), History(short, angles), PERIOD)
    assert all(v["apart_orbits"] is None and v["difference"] == 0.0 for v in c.values())
    assert c["pitch"]["window"][1] == pytest.approx(short[-1] / PERIOD)


def test_runs_on_different_times_are_refused():
    a = _history([np.ones_like(TIMES)] * 3)
    b = History(TIMES * 1.5, a.angles)
    with pytest.raises(ValueError, match="same times"):
        window_comparison(a, b, PERIOD)
