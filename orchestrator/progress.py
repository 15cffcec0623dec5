"""A one-line progress bar on stderr: orbits done, steps per second, time left."""
from __future__ import annotations

import sys
import time


class Progress:
    """Call ``update(steps_done, total_steps, t)`` after each step; ``close()`` at the end.

    ``period`` [s] is the orbital period (for "orbits done"); redraws at most every 0.5 s.
    """

    def __init__(self, label: str, period: float, stream=None, every: float = 0.5):
        self.label, self.period = label, period
        self.stream = stream if stream is not None else sys.stderr
        self.every, self.started, self.drawn = every, time.perf_counter(), 0.0

    def update(self, done: int, total: int, t: float) -> None:
        now = time.perf_counter()
        if now - self.drawn < self.every and done < total:
            return
        self.drawn = now
        elapsed = max(now - self.started, 1e-9)
        rate = done / elapsed
        left = (total - done) / rate if rate > 0 else float("inf")
        width = 30
        filled = int(width * done / max(total, 1))
        self.stream.write(f"\r{self.label} [{'#' * filled}{'.' * (width - filled)}] "
                          f"{t / self.period:5.2f} orbits, {rate:6.1f} steps/s, "
                          f"{left:5.0f} s left")
        self.stream.flush()

    def close(self) -> None:
        self.stream.write("\n")
        self.stream.flush()
