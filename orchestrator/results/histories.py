"""The Euler angles of runs as a results format: ``History`` (times, angles), read from a
run's records or its ``timeseries.csv``, and a simulate sweep's ``sweep_histories.npz``
(every point's angles, arrays only: read with ``allow_pickle=False``)."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from orchestrator.results.records import AXES, euler_angles
from orchestrator.safety import atomic

HISTORIES = "sweep_histories.npz"   # a simulate sweep's Euler angles, point by point


@dataclass(frozen=True)
class History:
    """The Euler angles of a run: ``times`` [s] (n,), ``angles`` [rad] (n, 3) = roll, pitch,
    yaw (3-2-1, body frame relative to the orbital frame)."""

    times: np.ndarray
    angles: np.ndarray

    def max_abs(self) -> dict[str, float]:
        """max |θ| over the run [rad] per axis."""
        return dict(zip(AXES, np.max(np.abs(self.angles), axis=0).tolist()))


def from_records(times: np.ndarray, records: dict[str, np.ndarray]) -> History | None:
    """The History of a simulation's records (``<slave>.roll`` … [rad]; None without them)."""
    angles = euler_angles(records)
    return None if angles is None else History(np.asarray(times, float), angles)


def write_histories(histories: list[History | None], path: Path) -> None:
    """A sweep's histories, the k-th point's (k in the order of ``summary["sweep"]["points"]``)
    as ``time_s_<k>`` (n,) [s] and ``euler_angles_rad_<k>`` (n, 3) [rad] (roll, pitch, yaw);
    a point without one (it failed to start, or Ctrl-C stopped it) has no arrays."""
    arrays = {}
    for k, h in enumerate(histories):
        if h is not None:
            arrays |= {f"time_s_{k}": h.times, f"euler_angles_rad_{k}": h.angles}
    atomic.write_with(path, lambda f: np.savez_compressed(f, **arrays))


def read_histories(path: Path, count: int) -> list[History | None]:
    """The ``count`` points' histories in ``path`` (``write_histories``; arrays only, no
    pickle); all None when the file is missing."""
    if not path.is_file():
        return [None] * count
    with np.load(path, allow_pickle=False) as data:
        return [History(data[f"time_s_{k}"], data[f"euler_angles_rad_{k}"])
                if f"time_s_{k}" in data else None for k in range(count)]


def read_timeseries(path: Path) -> History:
    """The History in a run's ``timeseries.csv`` (header row; ``time_s``, ``Attitude.roll`` …)."""
    with path.open(encoding="utf-8") as f:
        names = f.readline().strip().split(",")
    table = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    column = {name: table[:, k] for k, name in enumerate(names)}
    return from_records(column["time_s"], column)
