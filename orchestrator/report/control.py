"""The report's "Beyond the paper: attitude control" section (docs/linearization.md): the runs of
``scenarios/control/`` — the Fig. 16 pair with and without the AttitudeController, and the
bandwidth sweeps whose closed-loop damping per mode comes from the linear model and from the
co-simulation — in numbers read from each run's summary.json and timeseries.csv, with the
figures (closed-loop angles and torque, damping and pole map against the bandwidth)."""
from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from orchestrator.report.markdown import table
from orchestrator.results.records import AXES as ANGLES

CONTROL_SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios" / "control"
PAIR = ("leo_thermal_free", "leo_thermal_controlled")        # without, with the controller
CONTROLLER = "AttitudeController"
FIGURE = "control_angles.png"


def scenario_paths() -> list[Path]:
    """The control scenarios: the pair first, then the sweeps by name."""
    paths = sorted(CONTROL_SCENARIOS.glob("*.toml"))
    return sorted(paths, key=lambda p: (PAIR.index(p.stem) if p.stem in PAIR else len(PAIR),
                                        p.stem))


def section(runs: dict[str, tuple[Any, dict]], out: Path) -> list[str]:
    """The section's lines from the control runs ({name: (scenario, summary)}) in
    ``out/<name>/``; draws the pair's figure into ``out``."""
    lines = ["## Beyond the paper: attitude control", "",
             "A sampled PD controller (the AttitudeController component: PID on the Euler "
             "angles at a stated bandwidth, notches, saturation, zero-order hold) reads the "
             "angles and rates and puts its torque on the bus, about the body axes — where "
             "a control moment gyro would: a generalised force on the angles alone, which "
             "reaches the panel through the coupling of Eq. (2). `ssps linearize` gives the "
             "plant and the closed loop as state space (docs/linearization.md).", ""]
    lines += _pair(runs, out)
    for name, (scenario, summary) in runs.items():
        if scenario.kind == "sweep":
            lines += _sweep(name, scenario, summary, out)
    return lines


def _pair(runs: dict[str, tuple[Any, dict]], out: Path) -> list[str]:
    if not all(name in runs for name in PAIR):
        return []
    (free, free_summary), (controlled, summary) = (runs[name] for name in PAIR)
    lines = ["### Under Fig. 16's δT, with and without the controller", "",
             controlled.description, ""]
    failed = [s["error"] for s in (free_summary, summary) if "error" in s]
    if failed:
        return lines + [f"**Run failed:** {failed[0]}", ""]
    a, b = free_summary.get("simulate", {}), summary.get("simulate", {})
    series = _columns(out / PAIR[1] / "timeseries.csv")
    torque = np.column_stack([series[f"{CONTROLLER}.torque_{ax}"] for ax in "xyz"]) \
        if f"{CONTROLLER}.torque_x" in series else None
    rows = [[f"max abs {x}", "rad", a.get("max_abs_rad", {}).get(x),
             b.get("max_abs_rad", {}).get(x)] for x in ANGLES]
    rows += [["max abs control torque (x, y, z)", "N m", "0",
              " / ".join(f"{v:.3g}" for v in np.max(np.abs(torque), axis=0))
              if torque is not None else "—"],
             ["max slack tethers", "", a.get("max_slack_count"), b.get("max_slack_count")],
             ["energy balance residual", "1", a.get("energy_balance", {}).get("residual_rel"),
              b.get("energy_balance", {}).get("residual_rel")]]
    lines += table(["quantity", "unit", "without control", "with control"], rows) + [""]
    free_series = _columns(out / PAIR[0] / "timeseries.csv")
    if torque is not None and free_series:
        from orchestrator.results.figures_control import controlled_angles

        angles = [np.column_stack([s[f"Attitude.{x}"] for x in ANGLES])
                  for s in (free_series, series)]
        controlled_angles(series["Environment.true_anomaly"], *angles, torque, out / FIGURE,
                          controlled.description)
        lines += [f"![closed-loop angles and torque]({FIGURE})", ""]
    return lines


def _sweep(name: str, scenario, summary: dict, out: Path) -> list[str]:
    """A closed-loop sweep: its description, the damping table per tracked mode (the linear
    model, ERA on the co-simulation, ERA on the linear response), the least-damped pole per
    point and the figure."""
    lines = [f"### {name}", "", scenario.description, ""]
    sweep = summary.get("sweep")
    if not sweep:
        return lines + [f"**Run failed:** {summary.get('error')}", ""]
    rate = summary["orbit"]["rate_rad_s"]
    rows, least = [], []
    for point in sweep["points"]:
        value = point["value"] / rate
        if "error" in point:
            rows.append([f"{value:.3g}", "—", "—", "—", point["error"], "—"])
            continue
        for m in point.get("modes", []):
            rows.append([f"{value:.3g}", m["label"], m["natural_frequency_rad_s"] / rate,
                         m["damping_ratio"], _damping(m["nonlinear"]), _damping(m["era_linear"])])
        worst = min(point["linear"], key=lambda p: p["damping_ratio"])
        least.append(f"{value:.3g} n: ζ = {worst['damping_ratio']:.3g} ({worst.get('label')}"
                     f" at {worst['natural_frequency_rad_s'] / rate:.3g} n; max torque "
                     f"{point.get('max_torque_N_m', float('nan')):.3g} N m, max slack "
                     f"{point.get('simulate', {}).get('max_slack_count')})")
    lines += table(["bandwidth [n]", "mode", "ω_n [n]", "ζ linear model",
                    "ζ co-simulation (ERA)", "ζ ERA on the linear response"], rows) + [""]
    lines += ["Least-damped closed-loop pole of the linear model per bandwidth: "
              + "; ".join(least) + ".", ""]
    if (out / name / "closed_loop.png").is_file():
        lines += [f"![{name}]({name}/closed_loop.png)", ""]
    return lines


def _damping(found: dict | None) -> Any:
    return "—" if not found else found["damping_ratio"]


def _columns(path: Path) -> dict[str, np.ndarray]:
    """Every column of a run's timeseries.csv by name, {} without the file."""
    if not path.is_file():
        return {}
    with path.open(encoding="utf-8") as f:
        names = f.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return {name: data[:, k] for k, name in enumerate(names)} if data.size else {}
