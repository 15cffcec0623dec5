"""The progress bar's rate and time left come from the recent steps, not from the start (the
first steps include compiling the kernels)."""
import io

import pytest

from orchestrator.engine import progress
from orchestrator.engine.progress import Progress


@pytest.fixture
def clock(monkeypatch):
    """A settable perf_counter [s], and a bar that draws on every update into a string."""
    now = [0.0]
    monkeypatch.setattr(progress.time, "perf_counter", lambda: now[0])
    stream = io.StringIO()
    return now, stream, Progress("run", None, stream=stream, every=0.0)


def last_line(stream):
    return stream.getvalue().split("\r")[-1]


def test_the_rate_forgets_a_slow_start(clock):
    """10 steps in the first 60 s (compiling), then 100 steps a second: after 20 s more the
    bar shows ~100 steps/s and the time left at that rate, not the 30 steps/s of the whole."""
    now, stream, bar = clock
    now[0] = 60.0
    bar.update(10, 10_010, 50.0)
    done = 10
    for _ in range(200):                 # 20 s at 100 steps/s
        now[0] += 0.1
        done += 10
        bar.update(done, 10_010, done * 5.0)
    last = last_line(stream)
    rate = float(last.split("steps/s")[0].split(",")[-1])
    left = float(last.split("s left")[0].split(",")[-1])
    assert abs(rate - 100.0) < 1.0, last
    assert abs(left - (10_010 - done) / 100.0) < 1.0, last


def test_the_first_step_promises_nothing(clock):
    """The first step of a run took 60 s (compiling): the bar shows the rate and the time left
    as unknown, not the 11 days that step alone would give, until a second step is drawn."""
    now, stream, bar = clock
    now[0] = 60.0
    bar.update(1, 16_000, 5.0)
    first = last_line(stream)
    assert "-- steps/s" in first and "-- s left" in first, first
    now[0] = 60.01
    bar.update(11, 16_000, 55.0)
    second = last_line(stream)
    assert abs(float(second.split("steps/s")[0].split(",")[-1]) - 1000.0) < 1.0, second


def test_the_points_bar_forgets_the_cluster_start(monkeypatch):
    """A sweep whose cluster took 60 s to start, then a point every 2 s: after 10 points the
    time left is that of 2 s a point (80 s for 40 more), not the 14 s a point of the whole
    run; before a second point it is unknown, not guessed from the first."""
    now = [60.0]
    monkeypatch.setattr(progress.time, "perf_counter", lambda: now[0])
    stream = io.StringIO()
    bar = progress.PointsProgress("sweep", 50, stream=stream, every=0.0)
    bar.update(1, 0)
    assert "-- s left" in last_line(stream), last_line(stream)
    for done in range(2, 11):
        now[0] += 2.0
        bar.update(done, 0)
    left = float(last_line(stream).split("s left")[0].split(",")[-1])
    assert abs(left - 80.0) < 1.0, last_line(stream)


def _shown(stream, text):
    """Wait (up to 60 s, the ticker's thread under load) until ``text`` is on ``stream``."""
    import time

    deadline = time.monotonic() + 60
    while text not in stream.getvalue() and time.monotonic() < deadline:
        time.sleep(0.01)
    return text in stream.getvalue()


def test_a_start_without_steps_shows_itself_until_the_first_step():
    """The Thermal's periodic start took minutes with nothing on the screen (the bar drew at
    the first step): until then the bar shows that the system is initialising and for how
    long, and that Ctrl-C stops it."""
    stream = io.StringIO()
    bar = Progress("run", None, stream=stream, every=0.0, quiet=0.0)
    assert _shown(stream, "run initialising the system, ")
    assert _shown(stream, "s (Ctrl-C stops it)")
    bar.update(1, 10, 5.0)
    drawn = stream.getvalue()
    assert last_line(stream).startswith("run [###"), last_line(stream)
    bar.close()
    assert stream.getvalue().startswith(drawn), "nothing drawn after the first step's bar"


def test_a_phase_shows_itself_only_once_it_lasts(monkeypatch):
    stream = io.StringIO()
    with progress.phase("run", "loading the FMUs", stream=stream):
        pass
    assert stream.getvalue() == "", "a short phase draws nothing"
    monkeypatch.setattr(progress, "QUIET_s", 0.0)
    with progress.phase("run", "loading the FMUs", stream=stream):
        assert _shown(stream, "run loading the FMUs, 0 s (Ctrl-C stops it)")
    assert stream.getvalue().endswith("\n"), "its line ended"
