"""The report's "Beyond the paper" section: the runs of ``scenarios/sun/`` (the Sun's δT from
the Thermal component, the eclipse, the solar radiation pressure) beside the paper's runs with
its assumed δT profile, in numbers read from each run's summary.json and timeseries.csv."""
from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

import numpy as np

from orchestrator.report.markdown import table
from orchestrator.results.records import AXES as ANGLES

SUN_SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios" / "sun"
ORDER = ("leo_pinned", "leo_original", "geo_equinox", "geo_solstice")   # then any other
FIGURES = ("sun", "euler_angles", "slack")
# the paper's run with its assumed δT profile that a sun run replaces the profile of
COUNTERPARTS = {"sun_leo_pinned": "fig22_dynamics_leo_pinned_thermal",
                "sun_leo_original": "fig19b_dynamics_leo_thermal"}
_COLUMNS = ("Thermal.temperature_difference", "Environment.temperature_difference",
            "Structure.radiation_torque_x",
            "Structure.radiation_torque_y", "Structure.radiation_torque_z",
            "Environment.shadow_factor")


def scenario_paths() -> list[Path]:
    """The sun scenarios, in ``ORDER``, then any other in the folder by name."""
    paths = sorted(SUN_SCENARIOS.glob("*.toml"))
    return sorted(paths, key=lambda p: (ORDER.index(p.stem) if p.stem in ORDER else len(ORDER),
                                        p.stem))


def section(sun: dict[str, tuple[Any, dict]], paper: dict[str, dict], out: Path) -> list[str]:
    """The section's lines: per sun run ({name: (scenario, summary)}), what it ran and a table
    of its extremes, beside the paper run it replaces the δT of (``paper``: {name: summary});
    its figures, linked relative to ``out``."""
    lines = ["## Beyond the paper: the Sun", "",
             "The paper prescribes δT (Fig. 16, 4.5 sin ν − 0.5 (1 − cos ν) K). Here the "
             "Thermal component computes it from the Sun the panel sees (eclipse, attitude, the "
             "Earth's infrared and albedo; docs/thermal.md) and the Structure adds the solar "
             "radiation pressure on the deformed panel. Values are the extremes over the run.",
             ""]
    for name, (scenario, summary) in sun.items():
        lines += [f"### {name}", "", scenario.description, ""]
        if "error" in summary:
            lines += [f"**Run failed:** {summary['error']}", ""]
            continue
        counterpart = COUNTERPARTS.get(name)
        lines += table(["quantity", "unit", name] + ([counterpart] if counterpart else []),
                       _rows(summary, out / name, counterpart and paper.get(counterpart),
                             counterpart and out / counterpart))
        lines.append("")
        for figure in FIGURES:
            if (out / name / f"{figure}.png").is_file():
                lines += [f"![{name} {figure}]({name}/{figure}.png)", ""]
    return lines


def _rows(summary: dict, folder: Path, counterpart: dict | None,
          counterpart_folder: Path | None) -> list[list[Any]]:
    """The table's rows: this run's extremes, and the counterpart's where it has them."""
    s = summary.get("simulate", {})
    other = (counterpart or {}).get("simulate")
    series = _series(folder / "timeseries.csv")
    delta_T = series.get("Thermal.temperature_difference")
    rows = [[f"max abs {a}", "rad", s.get("max_abs_rad", {}).get(a)]
            + ([other["max_abs_rad"][a]] if other else []) for a in ANGLES]
    if delta_T is not None:
        rows.append(["δT", "K", _span(delta_T)] + (
            [_span(_series(counterpart_folder / "timeseries.csv").get(
                "Environment.temperature_difference"))] if counterpart else []))
    torques = [series.get(f"Structure.radiation_torque_{ax}") for ax in "xyz"]
    if all(t is not None for t in torques):
        rows.append(["max abs radiation torque (x, y, z)", "N m",
                     " / ".join(f"{np.max(np.abs(t)):.3g}" for t in torques)]
                    + (["0"] if counterpart else []))
    shadow = series.get("Environment.shadow_factor")
    if shadow is not None and "time_s" in series:
        dark = float(np.sum(np.diff(series["time_s"]) * (shadow[1:] < 1.0)))
        rows.append(["time in the Earth's shadow", "min", dark / 60.0]
                    + (["—"] if counterpart else []))
    rows.append(["max slack tethers", "", s.get("max_slack_count")]
                + ([other.get("max_slack_count")] if other else []))
    rows.append(["max w", "m", s.get("max_w_m")] + ([other.get("max_w_m")] if other else []))
    balance = s.get("energy_balance", {})
    rows.append(["energy balance residual", "1", balance.get("residual_rel")]
                + ([other.get("energy_balance", {}).get("residual_rel")] if other else []))
    return rows


def _span(values: np.ndarray | None) -> str:
    """``min … max`` of a series [K], "—" without one."""
    return "—" if values is None else f"{values.min():+.1f} … {values.max():+.1f}"


def _series(path: Path) -> dict[str, np.ndarray]:
    """The report's columns of a run's timeseries.csv (and time_s), {} without the file."""
    if not path.is_file():
        return {}
    with path.open(encoding="utf-8", newline="") as f:
        reader = csv.reader(f)
        header = next(reader, [])
        wanted = [i for i, name in enumerate(header) if name in _COLUMNS or name == "time_s"]
        rows = [[float(row[i]) for i in wanted] for row in reader]
    if not rows:
        return {}
    data = np.array(rows)
    return {header[i]: data[:, k] for k, i in enumerate(wanted)}
