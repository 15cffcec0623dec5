"""The files of a simulation: ``timeseries.csv`` (every recorded scalar per step),
``fields.npz`` (w and tension every ``fields_every`` steps, where the nodes are) and the
figures the records allow (Figs. 18, 19, 22, the slack count, the Sun), each written whole
(``orchestrator.safety.atomic``)."""
from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from orchestrator.results.records import Simulation, euler_angles, series
from orchestrator.safety import atomic

# every file ``write`` may write, figures included
FILES = ("timeseries.csv", "fields.npz", "euler_angles.png", "slack.png", "sun.png",
         "deformation_history.png")


def write(sim: Simulation, out_dir: Path, title: str = "") -> None:
    """timeseries.csv (time, then the true anomaly when there is one, then every record by
    name), fields.npz and the figures the records allow. A run that stopped before its first
    point (a slave that failed to initialise) has only the header of timeseries.csv."""
    records = {k: v for k, v in sim.records.items() if v.dtype.kind in "fiub"}
    anomaly_key = next((k for k in records if k.partition(".")[2] == "true_anomaly"), None)
    names = ([anomaly_key] if anomaly_key else []) + sorted(k for k in records
                                                            if k != anomaly_key)
    with atomic.replacing(out_dir / "timeseries.csv") as f:
        csv.writer(f).writerow(["time_s"] + names)
        f.write(csv_rows(np.column_stack([sim.times] + [records[k].astype(float)
                                                        for k in names])))
    if not len(sim.times):
        return
    anomaly = records[anomaly_key] if anomaly_key else None
    if sim.fields is not None:
        nodes = {k: sim.fields[k] for k in ("x_nodes", "y_nodes") if k in sim.fields}
        if anomaly is not None:
            nodes["true_anomaly"] = np.interp(sim.fields["times"], sim.times, anomaly)
        arrays = nodes | {k: v for k, v in sim.fields.items() if k not in nodes}
        atomic.write_with(out_dir / "fields.npz", lambda f: np.savez_compressed(f, **arrays))
    if anomaly is not None:
        _figures(sim, records, anomaly, out_dir, title)


def csv_rows(table: np.ndarray) -> str:
    """The rows of the 2-D float ``table`` as CSV lines ending in csv's \\r\\n, each value
    as ``repr(float)`` (the shortest text that reads back to the same double): the same
    bytes as ``csv.writer`` given ``repr`` of each value, from the repr of each row's list,
    made in C (a quarter less time than a repr call per value)."""
    return "".join(f"{repr(row)[1:-1]}\r\n" for row in table.tolist()).replace(", ", ",")


def _figures(sim: Simulation, records: dict[str, np.ndarray], anomaly: np.ndarray,
             out_dir: Path, title: str) -> None:
    """The figures of a run on an orbit, against the true anomaly [rad]."""
    from orchestrator.results import figures_dynamics as fig   # matplotlib: only to draw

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
    fields = sim.fields
    if fields is not None and "x_nodes" in fields and len(fields["times"]):
        fig.panel_snapshots(np.interp(fields["times"], sim.times, anomaly),
                            fields["x_nodes"], fields["y_nodes"], fields["w"],
                            out_dir / "deformation_history.png", title)
