"""The figures of a simulation on an orbit, against the true anomaly [rad]: the Euler angles
(Figs. 19, 22), the slack count and the largest tension, the Sun (skin temperatures, δT, the
radiation torque) and the panel's deformation (Fig. 18) — the ones the records allow. Drawn
from plain arrays (the records by name, the fields), so that this process or the figure
workers (``figure_worker``) can draw them, each its share (``shares``)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from orchestrator.results.records import euler_angles, series

ANOMALY = "true_anomaly"          # the output the figures are drawn against [rad]


def anomaly_key(records: dict[str, np.ndarray]) -> str | None:
    """The record ``"slave.true_anomaly"`` of the first slave that has one, or None (a run on
    no orbit: no figures)."""
    return next((k for k in records if k.partition(".")[2] == ANOMALY), None)


def _angles(fig, anomaly, times, records, fields, path, title) -> None:
    angles = euler_angles(records)
    if angles is not None:
        fig.euler_angles(anomaly, *angles.T, path, title)


def _slack(fig, anomaly, times, records, fields, path, title) -> None:
    slack, tension = series(records, "slack_count"), series(records, "max_tension")
    if slack is not None and tension is not None:
        fig.slack_history(anomaly, slack, tension, path, title)


def _sun(fig, anomaly, times, records, fields, path, title) -> None:
    temperatures = [series(records, f"temperature_{face}") for face in ("top", "bottom")]
    torque = [series(records, f"radiation_torque_{ax}") for ax in "xyz"]
    heat = tuple(temperatures) if all(t is not None for t in temperatures) else None
    on = all(t is not None for t in torque) and any(np.any(t) for t in torque)
    pressure = np.array(torque) if on else None
    if heat is not None or pressure is not None:
        fig.sun_history(anomaly, series(records, "shadow_factor"), heat, pressure, path, title)


def _deformation(fig, anomaly, times, records, fields, path, title) -> None:
    if fields is not None and "x_nodes" in fields and len(fields["times"]):
        fig.panel_snapshots(np.interp(fields["times"], times, anomaly), fields["x_nodes"],
                            fields["y_nodes"], fields["w"], path, title)


# each figure's file and how it is drawn (when the records allow it)
FIGURES = {"euler_angles.png": _angles, "slack.png": _slack, "sun.png": _sun,
           "deformation_history.png": _deformation}


def shares(cpus: int | None, load: float = 0.0) -> tuple[tuple[str, ...], ...]:
    """The figures in shares, one per figure worker: Fig. 18 apart from the rest (about equal
    drawing time: the main job's 0.5 s and 0.4 s) when a CPU is idle besides the one that
    steps (``cpus`` less the 1-minute ``load`` average more than 1), else all in one.
    Measured on this 2-core machine, a 1-orbit fig19b run: quiet, two workers drew in 0.41 s
    where one took 0.82-0.92 s, the stepping no slower; at a load of 7 the second worker's
    0.8 s of CPU (its interpreter, numpy and matplotlib) cost the main job wall time."""
    if (cpus or 1) - load <= 1.0:
        return (tuple(FIGURES),)
    return (("deformation_history.png",), ("euler_angles.png", "slack.png", "sun.png"))


def draw(times: np.ndarray, records: dict[str, np.ndarray],
         fields: dict[str, np.ndarray] | None, out_dir: Path, title: str,
         names=tuple(FIGURES)) -> None:
    """The figures ``names`` of a run recorded at ``times`` [s] into ``out_dir``; ``records``
    must hold the true anomaly."""
    from orchestrator.results import figures_dynamics as fig   # matplotlib: only to draw

    anomaly = series(records, ANOMALY)
    for name in names:
        FIGURES[name](fig, anomaly, times, records, fields, out_dir / name, title)
