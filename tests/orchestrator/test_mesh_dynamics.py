"""The report's dynamics mesh convergence: e = 1 against e = 2 over the first orbits — the
largest angles per window, their change, the largest difference and when the runs part —
checked on histories of known shape."""
import numpy as np
import pytest

from orchestrator.report.mesh_dynamics import FRACTION, WINDOWS, render, window_comparison
from orchestrator.results.histories import History

PERIOD = 5000.0
TIMES = np.arange(0.0, 10 * PERIOD, 5.0)
ORBIT = TIMES / PERIOD


def _history(angles, times=TIMES) -> History:
    return History(times, np.column_stack(angles))


def test_the_windows_hold_the_mesh_difference_and_say_when_the_runs_part():
    """The fine run is the coarse one × (1 + 1e-3) until 6 orbits, then parts from it
    linearly in time: in every window only the 1e-3 counts, and the parting is found where
    the difference crosses 10 % of the first orbit's largest angle."""
    base = [1e-3 * np.sin(2 * np.pi * ORBIT), 5e-3 * np.exp(-(ORBIT - 1.5) ** 2),
            2e-3 * np.cos(2 * np.pi * ORBIT)]
    drift = np.where(ORBIT > 6, (ORBIT - 6) * 1e-3, 0.0)
    rows = window_comparison(_history(base), _history([(1 + 1e-3) * b + drift
                                                       for b in base]), PERIOD)
    assert [(r["axis"], r["window"]) for r in rows] == [
        (axis, window) for axis, windows in WINDOWS.items() for window in windows]
    for r, b in zip(rows, np.repeat(base, 2, axis=0)):
        low, high = r["window"]
        assert r["coarse"] == pytest.approx(np.max(np.abs(b[(ORBIT >= low) & (ORBIT <= high)])))
        assert r["change"] == pytest.approx(1e-3, rel=1e-6)
        assert r["difference"] == pytest.approx(1e-3, rel=1e-6)
        first = np.max(np.abs(b[ORBIT <= 1]))
        assert r["apart"] == pytest.approx(6 + FRACTION * first / 1e-3, abs=2 * 5.0 / PERIOD)
    assert "| 6.10 |" in "\n".join(render(rows))           # roll parts at 6.1 orbits


def test_runs_that_never_part_and_a_run_shorter_than_the_windows():
    short = TIMES[TIMES < 0.1 * PERIOD]
    same = _history([np.sin(short) * 1e-3 + 1e-4] * 3, short)
    rows = window_comparison(same, same, PERIOD)
    assert len(rows) == 3 and all(r["window"][0] == 0.0 for r in rows)   # orbit 2: not run
    assert all(r["apart"] is None and r["difference"] == 0.0 for r in rows)


def test_runs_on_different_times_are_refused():
    a = _history([np.ones_like(TIMES)] * 3)
    with pytest.raises(ValueError, match="same times"):
        window_comparison(a, History(TIMES * 1.5, a.angles), PERIOD)
