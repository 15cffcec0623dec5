"""How far a run can be trusted: the spread of an ensemble of nudged runs, its growth, and the
predictability horizon (docs/predictability.md). Pure numerics on arrays: members are
(m, n, k) — m runs, n common sample times, k quantities (the Euler angles).

- *spread* s(t) = max − min over the members at each time (for a twin, |x₁ − x₀|);
- *amplitude* A = the median over the members of each member's max |x| over the run;
- *horizon*: the first time s(t) > f A, f the stated fraction (``FRACTION``);
- *finite-time Lyapunov exponent* λ: the least-squares slope of ln (max of s over a block) at
  the time of that maximum, over the *growth window*: the blocks between the floor and
  saturation — from the nudge's own level (the first block, or the first after the last one
  at the round-off floor ``ROUND_OFF`` × A) up to the last block before the spread first
  exceeds f A (beyond it the spread grows as large as the motion and stops growing).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

FRACTION = 0.1           # f: a spread of 10 % of the amplitude ends the deterministic answer
ROUND_OFF = 1e-12        # [1] of the amplitude: below it a spread is rounding, not the nudge
# blocks a fit needs: three give a slope and its error; two orbits of fig19a gave 0.6 per
# orbit in yaw from the rise of its first libration (3.8 orbits long), ten give 0.006
MIN_BLOCKS = 3


@dataclass(frozen=True)
class Envelope:
    """Per time and quantity (n, k): the members' minimum, median, maximum and standard
    deviation (population, over the members)."""

    minimum: np.ndarray
    median: np.ndarray
    maximum: np.ndarray
    std: np.ndarray

    @property
    def spread(self) -> np.ndarray:
        """max − min (n, k), in the members' unit."""
        return self.maximum - self.minimum


def envelope(members: np.ndarray) -> Envelope:
    """The envelope of ``members`` (m, n, k) over its first axis."""
    x = _members(members)
    return Envelope(x.min(axis=0), np.median(x, axis=0), x.max(axis=0), x.std(axis=0))


def spread(members: np.ndarray) -> np.ndarray:
    """s(t) = max − min over the members (n, k)."""
    x = _members(members)
    return x.max(axis=0) - x.min(axis=0)


def maxima(members: np.ndarray) -> np.ndarray:
    """Each member's max |x| over its run (m, k): the reported maximum, per member."""
    return np.max(np.abs(_members(members)), axis=1)


def amplitude(members: np.ndarray) -> np.ndarray:
    """A (k,): the median over the members of their max |x|."""
    return np.median(maxima(members), axis=0)


def distribution(values: np.ndarray) -> dict[str, float | list[float]]:
    """A reported number over the members (m,): min, median, max, std and the values."""
    v = np.asarray(values, float)
    return {"min": float(v.min()), "median": float(np.median(v)), "max": float(v.max()),
            "std": float(v.std()), "values": v.tolist()}


@dataclass(frozen=True)
class Growth:
    """The growth of one quantity's spread: ``exponent`` λ [1/s] with its standard error
    (None with fewer than ``MIN_BLOCKS`` blocks in the window), the ``window``
    (t_start, t_end) [s] it was fitted over, the ``horizon`` [s] (None: the spread stayed
    below the threshold for the whole run), the ``amplitude`` A and ``threshold`` f A."""

    exponent: float | None
    exponent_error: float | None
    window: tuple[float, float] | None
    horizon: float | None
    amplitude: float
    threshold: float
    blocks: int


def block_maxima(times: np.ndarray, s: np.ndarray, block: float
                 ) -> tuple[np.ndarray, np.ndarray]:
    """(time of each block's maximum [s], that maximum) of the series ``s`` (n,): the run cut
    into round(duration / ``block``) equal blocks (at least one), each sample in one."""
    times = np.asarray(times, float)
    duration = times[-1] - times[0]
    count = max(1, int(round(duration / block))) if duration > 0 else 1
    index = np.minimum(((times - times[0]) / duration * count).astype(int), count - 1) \
        if duration > 0 else np.zeros(times.size, int)
    at, peak = [], []
    for b in range(count):
        rows = np.flatnonzero(index == b)
        if rows.size:
            i = rows[np.argmax(s[rows])]
            at.append(times[i])
            peak.append(s[i])
    return np.array(at), np.array(peak)


def growth(times: np.ndarray, s: np.ndarray, amp: float, block: float,
           fraction: float = FRACTION) -> Growth:
    """The exponent, window and horizon of one spread ``s`` (n,) at ``times`` [s] for the
    amplitude ``amp``; ``block`` [s]: the length of the blocks whose maxima are fitted (a
    period of the motion or longer: the orbit)."""
    times, s = np.asarray(times, float), np.asarray(s, float)
    threshold = fraction * amp
    above = np.flatnonzero(s > threshold)
    horizon = float(times[above[0]]) if above.size else None
    at, peak = block_maxima(times, s, block)
    saturated = np.flatnonzero(peak > threshold)
    end = saturated[0] if saturated.size else peak.size
    low = np.flatnonzero(peak[:end] <= ROUND_OFF * amp)
    start = low[-1] + 1 if low.size else 0          # the blocks above the floor, up to end
    window = slice(start, end)
    n = int(end - start)
    if n < MIN_BLOCKS:
        return Growth(None, None, None, horizon, float(amp), float(threshold), n)
    exponent, error = _slope(at[window], np.log(peak[window]))
    return Growth(exponent, error, (float(at[start]), float(at[end - 1])), horizon,
                  float(amp), float(threshold), n)


def _slope(x: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """The least-squares slope of y(x) (three points or more) and its standard error."""
    xm = x - x.mean()
    sxx = float(np.dot(xm, xm))
    slope = float(np.dot(xm, y - y.mean()) / sxx)
    residual = y - y.mean() - slope * xm
    return slope, float(np.sqrt(np.dot(residual, residual) / (x.size - 2) / sxx))


def _members(members: np.ndarray) -> np.ndarray:
    x = np.asarray(members, float)
    if x.ndim != 3 or x.shape[0] < 2 or x.shape[1] < 1:
        raise ValueError(f"members of shape {x.shape}: need (m >= 2 runs, n >= 1 times, k)")
    return x
