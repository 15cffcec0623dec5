"""The figures of a simulation on an orbit, against the true anomaly [rad]: the Euler angles
(Figs. 19, 22), the slack count and the largest tension, the Sun (skin temperatures, δT, the
radiation torque) and the panel's deformation (Fig. 18) — the ones the records allow. Drawn
from plain arrays (the records by name, the fields), so that this process or the figure worker
(``figure_worker``) can draw them."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from orchestrator.results.records import euler_angles, series

ANOMALY = "true_anomaly"          # the output the figures are drawn against [rad]


def anomaly_key(records: dict[str, np.ndarray]) -> str | None:
    """The record ``"slave.true_anomaly"`` of the first slave that has one, or None (a run on
    no orbit: no figures)."""
    return next((k for k in records if k.partition(".")[2] == ANOMALY), None)


def draw(times: np.ndarray, records: dict[str, np.ndarray],
         fields: dict[str, np.ndarray] | None, out_dir: Path, title: str) -> None:
    """The figures of a run recorded at ``times`` [s] into ``out_dir``; ``records`` must hold
    the true anomaly."""
    from orchestrator.results import figures_dynamics as fig   # matplotlib: only to draw

    anomaly = series(records, ANOMALY)
    angles = euler_angles(records)
    if angles is not None:
        fig.euler_angles(anomaly, *angles.T, out_dir / "euler_angles.png", title)
    slack, tension = series(records, "slack_count"), series(records, "max_tension")
    if slack is not None and tension is not None:
        fig.slack_history(anomaly, slack, tension, out_dir / "slack.png", title)
    temperatures = [series(records, f"temperature_{face}") for face in ("top", "bottom")]
    torque = [series(records, f"radiation_torque_{ax}") for ax in "xyz"]
    heat = tuple(temperatures) if all(t is not None for t in temperatures) else None
    on = all(t is not None for t in torque) and any(np.any(t) for t in torque)
    pressure = np.array(torque) if on else None
    if heat is not None or pressure is not None:
        fig.sun_history(anomaly, series(records, "shadow_factor"), heat, pressure,
                        out_dir / "sun.png", title)
    if fields is not None and "x_nodes" in fields and len(fields["times"]):
        fig.panel_snapshots(np.interp(fields["times"], times, anomaly),
                            fields["x_nodes"], fields["y_nodes"], fields["w"],
                            out_dir / "deformation_history.png", title)
