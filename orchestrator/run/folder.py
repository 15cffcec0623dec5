"""Run a validated scenario — equilibrium, modes or a sweep — and write its results folder.

Every run writes ``summary.json`` (the public interface, see README), CSV tables and PNG
figures. A run that finds no stable equilibrium, or fails otherwise, still writes
``summary.json`` with an ``error`` entry.
"""
from __future__ import annotations

import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from components.structure.equilibrium import NoStableEquilibrium, solve_equilibrium
from components.structure.floating_frame import FloatingFrameModel
from components.structure.modes import natural_modes
from orchestrator.safety import atomic, interrupts
from orchestrator.results import figures, tables
from orchestrator.report import induced
from orchestrator.safety.interrupts import STOPPED, ctrl_c
from orchestrator.scenario.file import Scenario, schema

DEFINITIONS = ("undamped", "gyroscopic")   # K φ = ω² M φ (the paper's); with G
OUTPUTS = ("summary.json", "equilibrium_nodes.csv", "modes.csv", "sweep.csv", "deformation.png",
           "tension.png", "modes_undamped.png", "modes_gyroscopic.png", "sweep.png",
           "timeseries.csv", "fields.npz", "euler_angles.png", "slack.png",
           "deformation_history.png", "amplitude_sweep.png", "sun.png", induced.HISTORIES)
SHARES = ("roll", "pitch", "yaw", "panel")


@dataclass
class Solution:
    """One analysed configuration: its equilibrium and modes by definition (maybe none)."""

    equilibrium: Any
    modes: dict[str, list] = field(default_factory=dict)


def solve(scenario: Scenario, with_modes: bool) -> Solution:
    """Equilibrium of ``scenario`` and, if asked, both kinds of modes, sorted by frequency."""
    physics = scenario.physics()
    model = FloatingFrameModel(physics.params, physics.orbit.rate)
    equilibrium = solve_equilibrium(model, physics.delta_T)
    if not with_modes:
        return Solution(equilibrium)
    count = scenario.values["modes.count"]
    modes = {d: sorted(natural_modes(model, equilibrium, kind=d, count=count),
                       key=lambda m: m.frequency_Hz) for d in DEFINITIONS}
    return Solution(equilibrium, modes)


def equilibrium_summary(equilibrium) -> dict[str, Any]:
    """The equilibrium's figures, ``eq.summary()`` [m, N, rad, counts], as plain Python."""
    return {k: _plain(v) for k, v in equilibrium.summary().items()}


def modes_summary(modes: dict[str, list]) -> dict[str, list[dict]]:
    """Per definition, the modes as {frequency_Hz, label, shares}, sorted by frequency."""
    return {d: [{"frequency_Hz": float(m.frequency_Hz), "label": m.label,
                 "shares": {s: float(m.shares[s]) for s in SHARES}} for m in ms]
            for d, ms in modes.items()}


def execute(scenario: Scenario, out_dir: Path) -> dict[str, Any]:
    """Run ``scenario`` into the existing folder ``out_dir``; return the summary written.

    Outputs of an earlier run in ``out_dir`` are removed first, so the folder shows this run
    only; every file is written whole, summary.json last, with ``complete`` (the run ended
    and every file was written) and, on a failure, ``error``. NoStableEquilibrium is recorded
    as the ``error``; any other exception (a full disk, Ctrl-C, SIGTERM) is recorded too and
    raised again. Ctrl-C while files are written waits for them (``interrupts.shielded``);
    each runner records its results in the summary before it writes them, so a Ctrl-C then
    (a second one, after the first stopped the run) loses nothing from summary.json.
    """
    for name in OUTPUTS:
        (out_dir / name).unlink(missing_ok=True)
    summary: dict[str, Any] = {
        "scenario": {"name": scenario.name, "kind": scenario.kind,
                     "description": scenario.description, "file": str(scenario.path)},
        "inputs": {k: v for k, v in sorted(scenario.values.items())
                   if not k.startswith("scenario.")},
    }
    physics = scenario.physics()
    summary["orbit"] = {"radius_m": physics.orbit.radius, "rate_rad_s": physics.orbit.rate}
    try:
        _RUNNERS[scenario.kind](scenario, out_dir, summary)
    except NoStableEquilibrium as exc:
        summary["error"] = _no_equilibrium(exc)
    except BaseException as exc:             # a failure, a full disk, Ctrl-C, SIGTERM
        summary["error"] = STOPPED if ctrl_c(exc) else f"{type(exc).__name__}: {exc}"
        raise
    finally:
        summary["complete"] = "error" not in summary and False not in (
            summary.get("simulate", {}).get("complete"), summary.get("sweep", {}).get("complete"))
        with interrupts.shielded():
            atomic.write_json(out_dir / "summary.json", summary, default=_plain)
    return summary


def _run_configuration(scenario: Scenario, out_dir: Path, out: dict[str, Any]) -> None:
    with_modes = scenario.kind == "modes"
    solution = solve(scenario, with_modes)
    eq = solution.equilibrium
    out["equilibrium"] = equilibrium_summary(eq)
    if with_modes:
        out["modes"] = modes_summary(solution.modes)
    with interrupts.shielded():
        tables.write_nodes(eq, out_dir / "equilibrium_nodes.csv")
        figures.deformation(eq, out_dir / "deformation.png", scenario.description)
        figures.tension_map(eq, out_dir / "tension.png", scenario.description)
        if with_modes:
            tables.write_modes(out["modes"], out_dir / "modes.csv")
            for definition, modes in solution.modes.items():
                figures.mode_shapes(modes, eq, out_dir / f"modes_{definition}.png",
                                    f"{scenario.description} — {definition}")


def sweep_point(path: str, values: dict[str, Any], analysis: str) -> dict[str, Any]:
    """The results of one sweep point, as its entry of ``summary["sweep"]["points"]`` without
    the ``value``: a pure function of the scenario file and the point's complete values, so
    that a Dask worker can run it; a simulation's also has its ``history`` (an
    ``induced.History``, kept beside the summary). NoStableEquilibrium, or a simulation that
    fails, is the entry's ``error``; any other exception is the engine's to report."""
    point = Scenario(Path(path), values)
    if analysis == "simulate":
        from orchestrator.run import simulate

        run = simulate.simulate(point, progress=False)   # the sweep draws its own bar
        if not run.result.complete and run.result.error is None:
            raise KeyboardInterrupt       # Ctrl-C stopped the run: stop the sweep too
        entry = {"simulate": simulate.summary(point, run),
                 "history": induced.from_records(run.times, run.records)}
        if run.result.error:
            entry["error"] = run.result.error.message
        return entry
    try:
        solution = solve(point, analysis == "modes")
    except NoStableEquilibrium as exc:
        return {"error": _no_equilibrium(exc)}
    entry = {"equilibrium": equilibrium_summary(solution.equilibrium)}
    if analysis == "modes":
        entry["modes"] = modes_summary(solution.modes)
    return entry


def _sweep_entries(scenario: Scenario) -> list[dict[str, Any]]:
    """Every point's entry, in the order of the values, from the active sweep engine; the
    failed ones are named on stderr with their value and error."""
    from orchestrator.engine import cluster as distributed

    analysis = scenario.values["sweep.analysis"]
    pairs = scenario.sweep_points()
    outcomes = distributed.run_points(
        sweep_point, [(str(point.path), point.values, analysis) for _, point in pairs],
        scenario.name)
    entries = [{"value": value} | (result if error is None else {"error": error})
               for (value, _), (result, error) in zip(pairs, outcomes)]
    stopped = sum(entry.get("error") == distributed.INTERRUPTED for entry in entries)
    if stopped:
        print(f"ssps: {scenario.name}: interrupted (Ctrl-C): {stopped} of {len(entries)} "
              f"points not finished", file=sys.stderr)
    for entry in entries:
        if "error" in entry and entry["error"] != distributed.INTERRUPTED:
            print(f"ssps: {scenario.name}: "
                  f"{_point_label(scenario.sweep_keys(), entry['value'])}: {entry['error']}",
                  file=sys.stderr)
    return entries


def _point_label(keys: list[str], value: Any) -> str:
    """``key = value``; a grid point's value is a {key: value} table (one pair per key)."""
    pairs = value.items() if isinstance(value, dict) else [(keys[0], value)]
    return ", ".join(f"{k} = {v!r}" for k, v in pairs)


def _sweep_summary(scenario: Scenario, points: list[dict]) -> dict[str, Any]:
    """``summary["sweep"]``: ``parameters`` (the swept keys), then ``parameter`` and
    ``values`` for one key or ``grid`` ({key: values}) for several, the analysis, the points
    (each with its ``value``: a number, or a {key: value} table on a grid) and ``complete``
    (False when Ctrl-C stopped the sweep: the unfinished points' error says so)."""
    v, keys = scenario.values, scenario.sweep_keys()
    sweep: dict[str, Any] = {"parameters": keys}
    if v.get("sweep.grid"):
        sweep["grid"] = {k: list(xs) for k, xs in v["sweep.grid"].items()}
    else:
        sweep |= {"parameter": keys[0], "values": list(v["sweep.values"])}
    from orchestrator.engine.cluster import INTERRUPTED

    complete = all(p.get("error") != INTERRUPTED for p in points)
    return sweep | {"analysis": v["sweep.analysis"], "points": points, "complete": complete}


def _run_sweep(scenario: Scenario, out_dir: Path, out: dict[str, Any]) -> None:
    if scenario.values["sweep.analysis"] == "simulate":
        _run_simulation_sweep(scenario, out_dir, out)
        return
    sweep = out["sweep"] = _sweep_summary(scenario, _sweep_entries(scenario))
    if sweep["complete"] and all("error" in p for p in sweep["points"]):
        out["error"] = f"no value of {', '.join(sweep['parameters'])} has a stable equilibrium"
    with interrupts.shielded():
        tables.write_sweep(sweep, out_dir / "sweep.csv")
        figures.sweep(sweep, out_dir / "sweep.png", scenario.description)


def _run_simulation_sweep(scenario: Scenario, out_dir: Path, out: dict[str, Any]) -> None:
    """One simulation per point; max |angle| over each run against the (first) swept key
    (Fig. 17)."""
    from orchestrator.results import figures_dynamics

    entries = _sweep_entries(scenario)
    histories = [entry.pop("history", None) for entry in entries]
    sweep = out["sweep"] = _sweep_summary(scenario, entries)
    if sweep["complete"] and all("error" in p for p in sweep["points"]):
        out["error"] = f"no point of {', '.join(sweep['parameters'])} ran to the end"
    # A point whose worker raised has no "simulate" entry: blank cells in its table row.
    blank = {"max_abs_rad": dict.fromkeys(("roll", "pitch", "yaw"), ""),
             "max_slack_count": "", "complete": False}
    with interrupts.shielded():
        tables.write_simulation_sweep(
            sweep | {"points": [{"simulate": blank} | p for p in sweep["points"]]},
            out_dir / "sweep.csv")
        figures_dynamics.angle_sweep(angle_series(sweep), sweep_axis_label(sweep),
                                     out_dir / "amplitude_sweep.png", scenario.description)
        induced.write_histories(histories, out_dir / induced.HISTORIES)


def sweep_axis_label(sweep: dict[str, Any]) -> str:
    """The label of a simulate sweep's horizontal axis: its first key, with the unit."""
    from orchestrator.results import figures_dynamics

    key = sweep["parameters"][0]
    unit = schema()[key].unit
    return figures_dynamics.AMPLITUDE_LABEL if key == "thermal.amplitude" else \
        (f"{key} [{unit}]" if unit else key)


def angle_series(sweep: dict[str, Any]) -> list[tuple]:
    """(label, first key's values, max |roll|, |pitch|, |yaw| [rad], max slack count) per
    group of a simulation sweep's finished points (``tables.sweep_series``)."""
    series = []
    for label, members in tables.sweep_series(sweep):
        done = [p for p in members if "error" not in p]
        series.append((label, np.array([tables.point_cells(sweep["parameters"], p)[0]
                                        for p in done]),
                       *(np.array([p["simulate"]["max_abs_rad"][a] for p in done])
                         for a in ("roll", "pitch", "yaw")),
                       np.array([p["simulate"].get("max_slack_count", 0) for p in done])))
    return series


def _run_simulation(scenario: Scenario, out_dir: Path, out: dict[str, Any]) -> None:
    from orchestrator.run import simulate

    run = simulate.simulate(scenario)
    out["simulate"] = simulate.summary(scenario, run)
    error = run.result.error
    if error:
        out["error"] = f"{error.slave} failed at t = {error.time} s: {error.message}"
    with interrupts.shielded():
        simulate.write(scenario, run, out_dir)


# each runner records its results in the summary (its third argument), then writes its files
_RUNNERS = {"equilibrium": _run_configuration, "modes": _run_configuration, "sweep": _run_sweep,
            "simulate": _run_simulation}


def _no_equilibrium(exc: NoStableEquilibrium) -> str:
    text = str(exc)
    return text if text.startswith("no stable equilibrium") else f"no stable equilibrium: {text}"


def _plain(value: Any) -> Any:
    """numpy scalars and arrays as plain Python for JSON."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return value
