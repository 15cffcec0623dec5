"""A sweep: one analysis — equilibrium, modes or a simulation — per value of one key or per
point of a grid, on the active engine (``orchestrator.engine.cluster``: Dask by default), into
``summary["sweep"]``, ``sweep.csv`` and its figure; a simulate sweep also keeps each point's
Euler angles (``results.histories``)."""
from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import numpy as np

from components.structure.equilibrium import NoStableEquilibrium
from orchestrator.engine import cluster
from orchestrator.results import histories, tables
from orchestrator.results.records import simulation_summary
from orchestrator.run import closed_loop
from orchestrator.run.plan import RunPlan, from_scenario
from orchestrator.run.statics import equilibrium_summary, modes_summary, no_equilibrium, solve
from orchestrator.safety import interrupts
from orchestrator.scenario.file import Scenario
from orchestrator.scenario.schema import schema


def sweep_point(path: str, values: dict[str, Any], analysis: str) -> dict[str, Any]:
    """The results of one sweep point, as its entry of ``summary["sweep"]["points"]`` without
    the ``value``: a pure function of the scenario file and the point's complete values, so
    that a Dask worker can run it; a simulation's also has its ``history`` (a
    ``histories.History``, kept beside the summary). NoStableEquilibrium, or a simulation that
    fails, is the entry's ``error``; any other exception is the engine's to report."""
    point = Scenario(Path(path), values)
    if analysis == "closed_loop":
        return closed_loop.sweep_point(point)
    if analysis == "simulate":
        with from_scenario(point, "simulate") as plan:
            sim = plan.simulate(progress=False)      # the sweep draws its own bar
        if not sim.result.complete and sim.result.error is None:
            raise KeyboardInterrupt       # Ctrl-C stopped the run: stop the sweep too
        entry = {"simulate": simulation_summary(sim),
                 "history": histories.from_records(sim.times, sim.records)}
        if sim.result.error:
            entry["error"] = sim.result.error.message
        return entry
    try:
        solution = solve(point, analysis == "modes")
    except NoStableEquilibrium as exc:
        return {"error": no_equilibrium(exc)}
    entry = {"equilibrium": equilibrium_summary(solution.equilibrium)}
    if analysis == "modes":
        entry["modes"] = modes_summary(solution.modes)
    return entry


def entries(scenario: Scenario) -> list[dict[str, Any]]:
    """Every point's entry, in the order of the values, from the active sweep engine; the
    failed ones are named on stderr with their value and error."""
    analysis = scenario.values["sweep.analysis"]
    pairs = scenario.sweep_points()
    outcomes = cluster.run_points(
        sweep_point, [(str(point.path), point.values, analysis) for _, point in pairs],
        scenario.name)
    found = [{"value": value} | (result if error is None else {"error": error})
             for (value, _), (result, error) in zip(pairs, outcomes)]
    stopped = sum(entry.get("error") == cluster.INTERRUPTED for entry in found)
    if stopped:
        print(f"ssps: {scenario.name}: interrupted (Ctrl-C): {stopped} of {len(found)} "
              f"points not finished", file=sys.stderr)
    for entry in found:
        if "error" in entry and entry["error"] != cluster.INTERRUPTED:
            print(f"ssps: {scenario.name}: "
                  f"{_point_label(scenario.sweep_keys(), entry['value'])}: {entry['error']}",
                  file=sys.stderr)
    return found


def _point_label(keys: list[str], value: Any) -> str:
    """``key = value``; a grid point's value is a {key: value} table (one pair per key)."""
    pairs = value.items() if isinstance(value, dict) else [(keys[0], value)]
    return ", ".join(f"{k} = {v!r}" for k, v in pairs)


def sweep_summary(scenario: Scenario, points: list[dict]) -> dict[str, Any]:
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
    complete = all(p.get("error") != cluster.INTERRUPTED for p in points)
    return sweep | {"analysis": v["sweep.analysis"], "points": points, "complete": complete}


def run_sweep(plan: RunPlan, out_dir: Path, out: dict[str, Any]) -> None:
    """The sweep's summary entry (into ``out``), then its table and figure."""
    from orchestrator.results import figures      # matplotlib: only to draw

    scenario = plan.scenario
    if scenario.values["sweep.analysis"] == "simulate":
        _run_simulation_sweep(scenario, out_dir, out)
        return
    if scenario.values["sweep.analysis"] == "closed_loop":
        out["sweep"] = sweep_summary(scenario, entries(scenario))
        with interrupts.shielded():
            closed_loop.write_sweep(out["sweep"], out_dir, scenario.description)
        return
    sweep = out["sweep"] = sweep_summary(scenario, entries(scenario))
    if sweep["complete"] and all("error" in p for p in sweep["points"]):
        out["error"] = f"no value of {', '.join(sweep['parameters'])} has a stable equilibrium"
    with interrupts.shielded():
        tables.write_sweep(sweep, out_dir / "sweep.csv")
        figures.sweep(sweep, out_dir / "sweep.png", scenario.description)


def _run_simulation_sweep(scenario: Scenario, out_dir: Path, out: dict[str, Any]) -> None:
    """One simulation per point; max |angle| over each run against the (first) swept key
    (Fig. 17)."""
    from orchestrator.results import figures_dynamics     # matplotlib: only to draw

    found = entries(scenario)
    kept = [entry.pop("history", None) for entry in found]
    sweep = out["sweep"] = sweep_summary(scenario, found)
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
        histories.write_histories(kept, out_dir / histories.HISTORIES)


def sweep_axis_label(sweep: dict[str, Any]) -> str:
    """The label of a simulate sweep's horizontal axis: its first key, with the unit."""
    from orchestrator.results.figures_dynamics import AMPLITUDE_LABEL   # matplotlib

    key = sweep["parameters"][0]
    unit = schema()[key].unit
    return AMPLITUDE_LABEL if key == "delta_T.amplitude" else \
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
