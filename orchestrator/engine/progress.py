"""A one-line progress bar on stderr: orbits (or seconds) done, steps per second, time left.

The rate is measured over a recent window, not from the start: the first steps of a run
include compiling the kernels, and a rate from the start would promise hours at first. The
window opens at the first step done, so until a second is drawn the rate and the time left
are shown as unknown ("--") rather than guessed from the first step.
"""
from __future__ import annotations

import collections
import sys
import time

WINDOW_s = 10.0       # the rate is that of the last ~10 s of steps


class Progress:
    """Call ``update(steps_done, total_steps, t)`` after each step; ``close()`` at the end.

    ``period`` [s] is the orbital period (for "orbits done"; None: simulated seconds);
    redraws at most every ``every`` seconds.
    """

    def __init__(self, label: str, period: float | None, stream=None, every: float = 0.5):
        self.label, self.period = label, period
        self.stream = stream if stream is not None else sys.stderr
        self.every, self.drawn = every, 0.0
        self._marks: collections.deque = collections.deque()

    def rate(self, now: float, done: int) -> float | None:
        """Steps per second over the recent window [1/s]; None before two marks."""
        marks = self._marks
        marks.append((now, done))
        while len(marks) > 2 and now - marks[1][0] > WINDOW_s:
            marks.popleft()
        then, before = marks[0]
        return (done - before) / max(now - then, 1e-9) if len(marks) > 1 else None

    def update(self, done: int, total: int, t: float) -> None:
        now = time.perf_counter()
        if now - self.drawn < self.every and done < total:
            return
        self.drawn = now
        rate = self.rate(now, done)
        if rate is None:
            speed, left = f"{'--':>6}", f"{'--':>5}"
        else:
            speed = f"{rate:6.1f}"
            left = f"{(total - done) / rate:5.0f}" if rate > 0 else f"{'inf':>5}"
        width = 30
        filled = int(width * done / max(total, 1))
        where = f"{t / self.period:5.2f} orbits" if self.period else f"{t:9.0f} s"
        self.stream.write(f"\r{self.label} [{'#' * filled}{'.' * (width - filled)}] "
                          f"{where}, {speed} steps/s, {left} s left")
        self.stream.flush()

    def close(self) -> None:
        self.stream.write("\n")
        self.stream.flush()
