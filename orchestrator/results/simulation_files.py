"""The files of a simulation: ``timeseries.csv`` (every recorded scalar per step),
``fields.npz`` (w and tension every ``fields_every`` steps, where the nodes are) and the
figures the records allow (``simulation_figures``: Figs. 18, 19, 22, the slack count, the
Sun), each written whole (``orchestrator.safety.atomic``)."""
from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from orchestrator.results import figure_worker, simulation_figures
from orchestrator.results.figure_worker import FigureWorker
from orchestrator.results.records import Simulation
from orchestrator.safety import atomic

# every file ``write`` may write, figures included
FILES = ("timeseries.csv", "fields.npz", "euler_angles.png", "slack.png", "sun.png",
         "deformation_history.png")


def write(sim: Simulation, out_dir: Path, title: str = "",
          workers: list[FigureWorker] = ()) -> None:
    """timeseries.csv (time, then the true anomaly when there is one, then every record by
    name), fields.npz and the figures the records allow — drawn by ``workers`` (those of
    ``out_dir``), each its share, while the tables are written, and here those no worker
    drew. A run that stopped before its first point (a slave that failed to initialise) has
    only the header of timeseries.csv."""
    records = {k: v for k, v in sim.records.items() if v.dtype.kind in "fiub"}
    anomaly_key = simulation_figures.anomaly_key(records)
    names = ([anomaly_key] if anomaly_key else []) + sorted(k for k in records
                                                            if k != anomaly_key)
    figures = anomaly_key is not None and len(sim.times) > 0
    workers = figure_worker.of_folder(workers, out_dir) if figures else []
    for worker in workers:
        worker.send(sim.times, records, sim.fields, title)
    try:
        with atomic.replacing(out_dir / "timeseries.csv") as f:
            csv.writer(f).writerow(["time_s"] + names)
            f.write(csv_rows(np.column_stack([sim.times] + [records[k].astype(float)
                                                            for k in names])))
        if len(sim.times) and sim.fields is not None:
            _write_fields(sim, records.get(anomaly_key), out_dir)
    finally:
        drawn = {name for worker in workers if worker.drawn() for name in worker.share}
    left = [name for name in simulation_figures.FIGURES if name not in drawn]
    if figures and left:
        simulation_figures.draw(sim.times, records, sim.fields, out_dir, title, left)


def _write_fields(sim: Simulation, anomaly: np.ndarray | None, out_dir: Path) -> None:
    """fields.npz: where the nodes are, the true anomaly [rad] of each record when the run
    has one, then the fields' own arrays."""
    nodes = {k: sim.fields[k] for k in ("x_nodes", "y_nodes") if k in sim.fields}
    if anomaly is not None:
        nodes["true_anomaly"] = np.interp(sim.fields["times"], sim.times, anomaly)
    arrays = nodes | {k: v for k, v in sim.fields.items() if k not in nodes}
    atomic.write_with(out_dir / "fields.npz", lambda f: np.savez_compressed(f, **arrays))


def csv_rows(table: np.ndarray) -> str:
    """The rows of the 2-D float ``table`` as CSV lines ending in csv's \\r\\n, each value
    as ``repr(float)`` (the shortest text that reads back to the same double): the same
    bytes as ``csv.writer`` given ``repr`` of each value, from the repr of each row's list,
    made in C (a quarter less time than a repr call per value)."""
    return "".join(f"{repr(row)[1:-1]}\r\n" for row in table.tolist()).replace(", ", ",")
