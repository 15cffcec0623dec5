"""Temperature difference δT = T_top − T_bottom [K] of the panel as a function of true anomaly.

Every profile is a callable ``profile(true_anomaly) -> δT`` [rad -> K], vectorised over numpy
arrays and periodic in the true anomaly with period 2π. ``amplitude`` [1] scales the whole profile
(the normalised thermal amplitude of the paper's Fig. 17).
"""
from __future__ import annotations

import csv
import io
import math
import os
import stat
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..ports import shown

TWO_PI = 2.0 * math.pi

# The paper's Fig. 16 is not legible in the transcript; docs/physics.md fixes our default as
# δT(ν) = 4.5 sin ν − 0.5 (1 − cos ν) K: 0 at ν = 0, extremes √20.5 − 0.5 ≈ +4.03 K and
# −√20.5 − 0.5 ≈ −5.03 K (the "+4 K / −5 K" of its shape). We keep the formula verbatim so that
# every tool using the convention computes the same δT.
PAPER_SINE_AMPLITUDE = 4.5     # a [K]
PAPER_MEAN_OFFSET = 0.5        # b [K]

# Anomaly span that counts as a closed period (first row repeated at +2π) [rad].
_PERIOD_TOLERANCE = 1e-9
# What a δT table may be: a row per degree of true anomaly is 360 rows; 100,000 rows (one
# every 6e-5 rad) is beyond any use of a profile, and 4 MiB holds them at ~40 bytes a row.
# A table is read at most that far (a profile of /dev/zero read 6 GB, then crashed the host).
MAX_TABLE_ROWS = 100_000
MAX_TABLE_BYTES = 4 * 2 ** 20


@dataclass(frozen=True)
class ConstantProfile:
    """δT(ν) = amplitude · delta_T [K], independent of the true anomaly."""

    delta_T: float
    amplitude: float = 1.0

    def __call__(self, true_anomaly):
        return np.zeros_like(np.asarray(true_anomaly, dtype=float)) + self.amplitude * self.delta_T


@dataclass(frozen=True)
class PaperProfile:
    """Default Fig. 16 profile δT(ν) = A (a sin ν − b (1 − cos ν)) [K] (see module constants)."""

    amplitude: float = 1.0

    def __call__(self, true_anomaly):
        nu = np.asarray(true_anomaly, dtype=float)
        return self.amplitude * (PAPER_SINE_AMPLITUDE * np.sin(nu)
                                 - PAPER_MEAN_OFFSET * (1.0 - np.cos(nu)))


@dataclass(frozen=True, eq=False)
class TableProfile:
    """Piecewise-linear δT(ν) through tabulated points, wrapped with period 2π.

    Parameters
    ----------
    true_anomaly : ndarray
        Strictly increasing anomalies spanning less than 2π [rad].
    delta_T : ndarray
        δT at those anomalies [K].
    amplitude : float
        Scale factor [1].
    source : str
        Where the table came from (for messages).
    """

    true_anomaly: np.ndarray
    delta_T: np.ndarray
    amplitude: float = 1.0
    source: str = "table"

    def __call__(self, true_anomaly):
        start = self.true_anomaly[0]
        nu = start + np.mod(np.asarray(true_anomaly, dtype=float) - start, TWO_PI)
        # close the period: the segment after the last row runs to the first row at +2π
        nodes = np.append(self.true_anomaly, start + TWO_PI)
        values = np.append(self.delta_T, self.delta_T[0])
        return self.amplitude * np.interp(nu, nodes, values)

    @classmethod
    def from_csv(cls, path, amplitude: float = 1.0) -> "TableProfile":
        """Read ``path``: rows ``true anomaly [rad], δT [K]``, one optional header line.

        A last row at exactly first + 2π repeats the first and must carry the same δT.

        Raises
        ------
        ValueError
            If the file is missing, unreadable, not a regular file, larger than
            ``MAX_TABLE_BYTES`` or ``MAX_TABLE_ROWS`` rows, or not UTF-8 text, a row is not two
            finite numbers, the anomalies are not strictly increasing or span more than 2π;
            the message names file and row.
        """
        name = str(path)
        text = _table_text(name, path)
        rows = _rows(name, text)
        if rows and not _is_numeric(rows[0][1]):
            rows = rows[1:]                       # header line
        points = np.array([_parse_row(name, line, r) for line, r in rows]).reshape(-1, 2)
        lines = [line for line, _ in rows]
        _check_points(name, points, lines)
        if points[-1, 0] - points[0, 0] >= TWO_PI - _PERIOD_TOLERANCE:
            points = points[:-1]                  # closing row, equal to the first (checked)
        return cls(points[:, 0], points[:, 1], amplitude, name)


def _table_text(name: str, path) -> str:
    """The text of the table file ``path``, read at most ``MAX_TABLE_BYTES`` far; ValueError
    for anything else than a regular file of UTF-8 text within that size (a FIFO is opened
    without waiting for a writer)."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
        with os.fdopen(fd, "rb") as handle:
            info = os.fstat(handle.fileno())
            if not stat.S_ISREG(info.st_mode):
                raise ValueError(f"thermal table {name!r}: not a regular file")
            raw = handle.read(MAX_TABLE_BYTES + 1)
    except OSError as err:
        raise ValueError(f"thermal table {name!r}: cannot read ({err.strerror})") from err
    if len(raw) > MAX_TABLE_BYTES:
        raise ValueError(f"thermal table {name!r}: larger than {MAX_TABLE_BYTES:,} bytes")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as err:
        raise ValueError(f"thermal table {name!r}: not UTF-8 text (byte {err.start}: a binary "
                         f"file?)") from None
    if "\0" in text:
        raise ValueError(f"thermal table {name!r}: holds a NUL byte (a binary file?)")
    return text


def _rows(name: str, text: str) -> list[tuple[int, list[str]]]:
    """(line number, fields) of the non-blank rows of ``text``, at most ``MAX_TABLE_ROWS``
    and a header; ValueError naming the file otherwise."""
    rows, reader = [], csv.reader(io.StringIO(text, newline=""))
    try:
        for r in reader:
            if r and any(field.strip() for field in r):
                rows.append((reader.line_num, r))
                if len(rows) > MAX_TABLE_ROWS + 1:
                    raise ValueError(f"thermal table {name!r}: more than {MAX_TABLE_ROWS:,} "
                                     "rows")
    except csv.Error as err:                  # a field over csv's 128 kB limit
        raise ValueError(f"thermal table {name!r}, row {reader.line_num}: not a CSV row "
                         f"({err})") from None
    return rows


def _is_numeric(fields: list[str]) -> bool:
    try:
        [float(f) for f in fields]
    except ValueError:
        return False
    return True


def _parse_row(name: str, line: int, fields: list[str]) -> tuple[float, float]:
    if len(fields) != 2 or not _is_numeric(fields):
        raise ValueError(f"thermal table {name!r}, row {line}: expected two numbers "
                         f"'true anomaly [rad], delta_T [K]', got {shown(','.join(fields))}")
    nu, delta_T = (float(f) for f in fields)
    if not (math.isfinite(nu) and math.isfinite(delta_T)):
        raise ValueError(f"thermal table {name!r}, row {line}: non-finite value "
                         f"{shown(','.join(fields))}")
    return nu, delta_T


def _check_points(name: str, points: np.ndarray, lines: list[int]) -> None:
    if len(points) < 2:
        raise ValueError(f"thermal table {name!r}: needs at least two rows, has {len(points)}")
    steps = np.diff(points[:, 0])
    if np.any(steps <= 0.0):
        k = int(np.argmax(steps <= 0.0)) + 1
        raise ValueError(f"thermal table {name!r}, row {lines[k]}: true anomaly "
                         f"{float(points[k, 0])!r} rad does not increase (previous row: "
                         f"{float(points[k - 1, 0])!r} rad)")
    span = float(points[-1, 0] - points[0, 0])
    if span > TWO_PI + _PERIOD_TOLERANCE:
        raise ValueError(f"thermal table {name!r}: true anomalies span {span!r} rad, more than "
                         f"one period 2 pi (are they in degrees?)")
    if span >= TWO_PI - _PERIOD_TOLERANCE and points[-1, 1] != points[0, 1]:
        raise ValueError(f"thermal table {name!r}, row {lines[-1]}: closes the period at "
                         f"first + 2 pi but delta_T {float(points[-1, 1])!r} K differs from the "
                         f"first row's {float(points[0, 1])!r} K")


def thermal_profile(kind: str, amplitude: float = 1.0, delta_T: float = 0.0, table=None):
    """Build a δT(true anomaly) profile.

    Parameters
    ----------
    kind : str
        "constant" (δT = amplitude · delta_T), "paper" (the default Fig. 16 profile) or
        "table" (a CSV file, see ``TableProfile.from_csv``).
    amplitude : float
        Scale factor of the profile [1].
    delta_T : float
        The constant temperature difference [K]; used by "constant" only.
    table : str or path-like, optional
        CSV file; required by "table" only.

    Returns
    -------
    callable
        ``profile(true_anomaly [rad]) -> δT [K]``.
    """
    if not math.isfinite(amplitude):
        raise ValueError(f"thermal amplitude = {amplitude!r}: must be finite")
    if not math.isfinite(delta_T):
        raise ValueError(f"delta_T = {delta_T!r} K: must be finite")
    if kind == "constant":
        return ConstantProfile(delta_T, amplitude)
    if kind == "paper":
        return PaperProfile(amplitude)
    if kind == "table":
        if table is None:
            raise ValueError("thermal profile 'table' needs a CSV file (table=...)")
        return TableProfile.from_csv(Path(table), amplitude)
    raise ValueError(f"thermal profile kind = {kind!r}: expected 'constant', 'paper' or 'table'")
