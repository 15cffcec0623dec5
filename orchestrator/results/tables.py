"""CSV tables of a run: nodal equilibrium, modes, and one row per sweep point.

Plain ``csv`` with a header row; floats at full precision, booleans as 1 / 0; each file
written whole (``orchestrator.safety.atomic``).
"""
from __future__ import annotations

import csv
from pathlib import Path
from typing import Any, Iterable

from orchestrator.safety import atomic
from orchestrator.results.labels import NAMED, labelled_frequencies

NODE_COLUMNS = ("i", "j", "x_m", "y_m", "w_m", "tension_N", "taut")
MODE_COLUMNS = ("index", "definition", "frequency_Hz", "label",
                "share_roll", "share_pitch", "share_yaw", "share_panel")
SWEEP_EQUILIBRIUM = ("max_tension_N", "total_tether_force_N", "max_elongation_m",
                     "slack_count", "w_min_m", "w_max_m")


def write_nodes(equilibrium, path: Path) -> None:
    """One row per tether node (i along x, j along y): position [m], w [m] (positive toward
    the bus), tether tension [N] and whether the tether is taut."""
    rows = ((i, j, float(x), float(y), float(equilibrium.w_grid[i, j]),
             float(equilibrium.tension_grid[i, j]), int(bool(equilibrium.taut[i, j])))
            for i, x in enumerate(equilibrium.x_nodes)
            for j, y in enumerate(equilibrium.y_nodes))
    _write(path, NODE_COLUMNS, rows)


def write_modes(modes: dict[str, list[dict]], path: Path) -> None:
    """One row per mode and definition (index from 1 in frequency order), with its
    kinetic-energy shares."""
    rows = ((k, definition, m["frequency_Hz"], m["label"],
             *(m["shares"][s] for s in ("roll", "pitch", "yaw", "panel")))
            for definition, items in modes.items()
            for k, m in enumerate(items, start=1))
    _write(path, MODE_COLUMNS, rows)


def write_sweep(sweep: dict[str, Any], path: Path) -> None:
    """One row per sweep value: status, the equilibrium figures and, for a modes sweep, the
    paper's named frequencies [Hz] of the undamped definition (blank where absent)."""
    with_modes = sweep["analysis"] == "modes"
    keys = sweep["parameters"]
    header = [*keys, "status", *SWEEP_EQUILIBRIUM]
    header += [f"{name}_Hz" for name in NAMED] if with_modes else []
    rows = []
    for point in sweep["points"]:
        if "error" in point:
            rows.append([*point_cells(keys, point), point["error"]]
                        + [""] * (len(header) - len(keys) - 1))
            continue
        row = [*point_cells(keys, point), "ok",
               *(point["equilibrium"][k] for k in SWEEP_EQUILIBRIUM)]
        if with_modes:
            named = labelled_frequencies(point["modes"]["undamped"])
            row += [named.get(name, "") for name in NAMED]
        rows.append(row)
    _write(path, header, rows)


def write_simulation_sweep(sweep: dict[str, Any], path: Path) -> None:
    """One row per point: max |roll|, |pitch|, |yaw| [rad] over the run, max slack count."""
    keys = sweep["parameters"]
    header = [*keys, "status", "max_abs_roll_rad", "max_abs_pitch_rad",
              "max_abs_yaw_rad", "max_slack_count", "complete"]
    rows = []
    for point in sweep["points"]:
        s = point["simulate"]
        rows.append([*point_cells(keys, point), point.get("error", "ok"),
                     *(s["max_abs_rad"][a] for a in ("roll", "pitch", "yaw")),
                     s["max_slack_count"], s["complete"]])
    _write(path, header, rows)


def point_cells(keys: list[str], point: dict[str, Any]) -> list[Any]:
    """A sweep point's value of each swept key (a grid point's ``value`` is a table)."""
    value = point["value"]
    return [value[k] for k in keys] if isinstance(value, dict) else [value]


def sweep_series(sweep: dict[str, Any]) -> list[tuple[str, list[dict[str, Any]]]]:
    """The points grouped by the values of every swept key but the first, in order:
    (label, points), the label '' for a one-key sweep; a plot draws one line per group
    against the first key."""
    keys, groups = sweep["parameters"], {}
    for point in sweep["points"]:
        label = ", ".join(f"{k} = {v:g}" for k, v in zip(keys[1:], point_cells(keys, point)[1:]))
        groups.setdefault(label, []).append(point)
    return list(groups.items())


def _write(path: Path, header: Iterable[str], rows: Iterable[Iterable[Any]]) -> None:
    with atomic.replacing(path) as f:                # whole or not at all
        writer = csv.writer(f)
        writer.writerow(header)
        writer.writerows(rows)
