"""One-line progress bars on stderr: a run's (orbits or seconds done, steps per second, time
left) and a sweep's or an ensemble's (points done of the total, failed ones, time left).

Both rates are measured over a recent window, not from the start (``RecentRate``): the first
steps of a run include compiling the kernels, and a sweep's first points the cluster's
start-up; a rate from the start would promise hours at first. The window opens at the first
step (or point) done, so until a second is drawn the rate and the time left are shown as
unknown ("--") rather than guessed from the first one.

A phase with nothing to count — a system's initialisation (the Thermal's periodic start may
take minutes), building and loading the FMUs (the first load compiles the kernels) — shows
its name and the time it has taken once it has lasted a few seconds (``Ticker``, from a
thread of its own: the main thread is inside the phase), and that Ctrl-C stops it.
"""
from __future__ import annotations

import collections
import contextlib
import sys
import threading
import time

WINDOW_s = 10.0           # a run's rate is that of its last ~10 s of steps
POINTS_WINDOW_s = 300.0   # a sweep's, of its last ~5 min of points (each takes seconds)
WIDTH = 30                # characters of the bar
QUIET_s = 3.0             # a phase shows itself once it has lasted this long


class RecentRate:
    """Items per second over the last ``window`` seconds [1/s], from two marks on."""

    def __init__(self, window: float):
        self.window = window
        self._marks: collections.deque = collections.deque()

    def __call__(self, now: float, done: int) -> float | None:
        """The rate with the mark (``now`` [s], ``done``); None before two marks."""
        marks = self._marks
        marks.append((now, done))
        while len(marks) > 2 and now - marks[1][0] > self.window:
            marks.popleft()
        then, before = marks[0]
        return (done - before) / max(now - then, 1e-9) if len(marks) > 1 else None


def _left(rate: float | None, remaining: int) -> str:
    """The time left [s] at ``rate``, or '--' when it is not known yet."""
    if rate is None:
        return f"{'--':>5}"
    return f"{remaining / rate:5.0f}" if rate > 0 else f"{'inf':>5}"


def _bar(done: int, total: int) -> str:
    filled = int(WIDTH * done / max(total, 1))
    return f"[{'#' * filled}{'.' * (WIDTH - filled)}]"


class _Line:
    """One line on ``stream`` (stderr) of the items done, redrawn at most every ``every``
    seconds, with their rate over the last ``window`` seconds; ``close()`` ends it."""

    def __init__(self, label: str, window: float, stream=None, every: float = 0.5):
        self.label, self.every, self.drawn = label, every, 0.0
        self.stream = stream if stream is not None else sys.stderr
        self.rate = RecentRate(window)

    def draw(self, text: str) -> None:
        self.stream.write(f"\r{self.label} {text}")
        self.stream.flush()

    def close(self) -> None:
        self.stream.write("\n")
        self.stream.flush()


class Ticker:
    """``what`` and the seconds it has taken on ``line``, redrawn every ``every`` seconds
    once it has lasted ``after``, until ``stop()`` (which ends the line if it drew)."""

    def __init__(self, line: _Line, what: str, after: float | None = None,
                 every: float = 1.0):
        self.line, self.what, self.every = line, what, every
        self.after = QUIET_s if after is None else after
        self._stopped, self.drew = threading.Event(), False
        self._started = time.perf_counter()
        self._thread = threading.Thread(target=self._run, name="ssps ticker", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        if self._stopped.wait(self.after):
            return
        while not self._stopped.is_set():
            self.line.draw(f"{self.what}, {time.perf_counter() - self._started:.0f} s "
                           "(Ctrl-C stops it)")
            self.drew = True
            self._stopped.wait(self.every)

    def stop(self) -> None:
        self._stopped.set()
        self._thread.join()


@contextlib.contextmanager
def phase(label: str | None, what: str, stream=None):
    """``what`` shown under ``label`` once it has lasted ``QUIET_s`` (nothing if ``label``
    is None), its line ended after the block."""
    if label is None:
        yield
        return
    line = _Line(label, WINDOW_s, stream)
    ticker = Ticker(line, what)
    try:
        yield
    finally:
        ticker.stop()
        if ticker.drew:
            line.close()


class Progress(_Line):
    """A run's bar: call ``update(steps_done, total_steps, t)`` after each step; ``close()``
    at the end. ``period`` [s] is the orbital period (for "orbits done"; None: simulated
    seconds)."""

    def __init__(self, label: str, period: float | None, stream=None, every: float = 0.5,
                 quiet: float | None = None):
        super().__init__(label, WINDOW_s, stream, every)
        self.period = period
        # until the first step: the system's initialisation
        self._ticker: Ticker | None = Ticker(self, "initialising the system", quiet)

    def update(self, done: int, total: int, t: float) -> None:
        if self._ticker is not None:
            self._ticker.stop()
            self._ticker = None
        now = time.perf_counter()
        if now - self.drawn < self.every and done < total:
            return
        self.drawn = now
        rate = self.rate(now, done)
        speed = f"{'--':>6}" if rate is None else f"{rate:6.1f}"
        where = f"{t / self.period:5.2f} orbits" if self.period else f"{t:9.0f} s"
        self.draw(f"{_bar(done, total)} {where}, {speed} steps/s, "
                  f"{_left(rate, total - done)} s left")


    def close(self) -> None:
        if self._ticker is not None:
            self._ticker.stop()
            self._ticker = None
        super().close()


class PointsProgress(_Line):
    """A sweep's bar: points (or ``unit``: an ensemble's members) done of the total, failed
    ones, time left."""

    def __init__(self, label: str, total: int, stream=None, every: float = 0.5,
                 unit: str = "points"):
        super().__init__(label, POINTS_WINDOW_s, stream, every)
        self.total, self.unit = total, unit

    def update(self, done: int, failed: int) -> None:
        now = time.perf_counter()
        rate = self.rate(now, done) if done else None
        if now - self.drawn < self.every and done < self.total:
            return
        self.drawn = now
        self.draw(f"{_bar(done, self.total)} {done}/{self.total} {self.unit}, {failed} failed, "
                  f"{_left(rate, self.total - done)} s left")
