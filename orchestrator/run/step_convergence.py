"""``ssps converge SCENARIO`` (docs/running.md): a simulate scenario rerun at h, h/2, h/4
(``levels``) over its predictable window, with the observed order and Richardson's estimate of
the error of each reported quantity (docs/predictability.md §3): the angles' histories and
maxima within the window, and the energy balance.

The window is ``orbits`` when given, else the run up to the earliest horizon of a twin at h
(``ensemble``: the run and its twin nudged by the scenario's ensemble sizes), else the whole
run when nothing grows. Each step's run covers the same whole number of coarse steps, so all
share the coarse grid. The runs go to the sweeps' engine (Dask by default), the twin's two
first, then the steps'.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from orchestrator.engine import cluster
from orchestrator.results import richardson
from orchestrator.results.records import AXES
from orchestrator.run import ensemble
from orchestrator.safety import atomic, caps, interrupts
from orchestrator.safety.errors import BadInput
from orchestrator.scenario.file import Scenario
from orchestrator.scenario.members import DEFAULT_RELATIVE, member_values

TABLE, FIGURE = "convergence.csv", "convergence.png"
FILES = (TABLE, FIGURE)


def predictable_orbits(scenario: Scenario) -> tuple[float, dict | None]:
    """(the window [orbits], the twin's ``ensemble.analyse`` or None when it did not
    finish): the earliest horizon of the twin, or the whole run without one."""
    v = scenario.values
    nudges = member_values(v, 2, v["ensemble.seed"],
                           v.get("ensemble.relative", DEFAULT_RELATIVE),
                           v.get("ensemble.absolute", {}))
    outcomes = _runs(scenario, [v | n for n in nudges], "twin")
    histories = [r["history"] if r and r.get("complete") else None for r, _ in outcomes]
    if None in histories:
        return v["simulation.orbits"], None
    period = scenario.physics().orbit.period
    angles = ensemble.analyse(ensemble.aligned(histories), period, v["ensemble.fraction"])
    horizons = [a["horizon_orbits"] for a in angles.values() if a["horizon_orbits"]]
    return (min(horizons) if horizons else v["simulation.orbits"]), angles


def level_values(scenario: Scenario, orbits: float, levels: int) -> list[dict[str, Any]]:
    """The scenario's values at h / 2ⁱ (i < ``levels``) over the whole coarse steps in
    ``orbits``: N 2ⁱ steps each (``simulation.orbits`` N h / period)."""
    v, period = scenario.values, scenario.physics().orbit.period
    h = v["simulation.step"]
    steps = max(1, math.floor(orbits * period / h * (1 + 1e-12)))
    return [v | {"simulation.step": h / 2 ** i, "simulation.orbits": steps * h / period,
                 "simulation.fields_every": v["simulation.fields_every"] * 2 ** i}
            for i in range(levels)]


def converge(scenario: Scenario, levels: int = 3, orbits: float | None = None
             ) -> dict[str, Any]:
    """``summary["convergence"]``: the steps [s], the window [orbits] and where it came from,
    the twin's horizons, per angle the maxima and the histories' errors, the energy
    residuals, and ``complete``."""
    window, twin = (orbits, None) if orbits is not None else predictable_orbits(scenario)
    values = level_values(scenario, window, levels)
    outcomes = _runs(scenario, values, "steps")
    out: dict[str, Any] = {
        "steps_s": [x["simulation.step"] for x in values],
        "window_orbits": values[0]["simulation.orbits"],
        "window_from": "given" if orbits is not None else
        ("twin horizon" if twin and window < scenario.values["simulation.orbits"] else "run"),
        "twin": twin, "complete": all(r and r.get("complete") for r, _ in outcomes)}
    failed = [e or r.get("error", "did not finish") for r, e in outcomes
              if e is not None or not (r or {}).get("complete")]
    if failed:
        out["error"] = failed[0]
        return out
    return out | analyse([r["history"].angles for r, _ in outcomes],
                         [r["simulate"].get("energy_balance") for r, _ in outcomes])


def analyse(series: list[np.ndarray], balances: list[dict | None]) -> dict[str, Any]:
    """Per angle: its max |θ| on the coarse grid at each step with Richardson's analysis
    (``max_abs_rad``) and the histories' differences and errors (``history``); the energy
    residual at each step with the orders of its fall (``energy_residual``)."""
    n = len(series[0])
    coarse = [x[::2 ** i][:n] for i, x in enumerate(series)]
    differences = richardson.series_differences(series)
    angles = {}
    for k, name in enumerate(AXES):
        maxima = [float(np.max(np.abs(x[:, k]))) for x in coarse]
        steps = [float(d[k]) for d in differences]
        angles[name] = {"max_abs_rad": {"values": maxima, **richardson.richardson(maxima)},
                        "history": {"differences_rad": steps,
                                    **richardson.series_errors(steps)}}
    out: dict[str, Any] = {"angles": angles}
    if all(b is not None for b in balances):
        residuals = [b["residual_rel"] for b in balances]
        out["energy_residual"] = {"values": residuals,
                                  "orders": richardson.order_of_differences(residuals)}
    return out


def _runs(scenario: Scenario, values: list[dict], label: str) -> list:
    """The outcomes of ``ensemble.member`` at each of ``values`` on the active engine; a
    Ctrl-C or SIGTERM meanwhile (the engine's interrupted outcomes) is raised as the stop it
    is — not a failed run nor a window without a twin — for ``run_into`` to record (exit 130)."""
    outcomes = cluster.run_points(ensemble.member, [(str(scenario.path), v) for v in values],
                                  f"{scenario.name} {label}", "runs")
    if any(error == cluster.INTERRUPTED for _, error in outcomes):
        raise KeyboardInterrupt
    return outcomes


MAX_LEVELS = 5        # h/16: 16 runs' worth of steps in the finest alone


def checked_runner(scenario: Scenario, levels: int, orbits: float | None):
    """The runner of ``run_into`` for ``ssps converge``; BadInput (exit 2) when the
    scenario is not a simulation, ``levels`` is not 3 to ``MAX_LEVELS``, ``orbits`` is not
    > 0, or the finest step's run is beyond the machine (``caps.run_complaint``)."""
    where = f"{scenario.path}"
    if scenario.kind != "simulate":
        raise BadInput(f"{where}: scenario.kind = {scenario.kind!r}: ssps converge reruns "
                            "a simulation (kind 'simulate')")
    if not 3 <= levels <= MAX_LEVELS:
        raise BadInput(f"--levels {levels}: must be in [3, {MAX_LEVELS}]")
    if orbits is not None and not (math.isfinite(orbits) and orbits > 0):
        raise BadInput(f"--orbits {orbits!r}: must be finite and > 0")
    window = scenario.values["simulation.orbits"] if orbits is None else orbits
    finest = level_values(scenario, window, levels)[-1]
    params = scenario.physics().params
    complaint = caps.run_complaint(round(finest["simulation.orbits"]
                                         * scenario.physics().orbit.period
                                         / finest["simulation.step"]),
                                   finest["simulation.fields_every"],
                                   2 * (params.nx + 1) * (params.ny + 1))
    if complaint:
        raise BadInput(f"{where}: step {finest['simulation.step']!r} s over {window} "
                            f"orbits: {complaint}")

    def runner(plan, out_dir: Path, out: dict[str, Any]) -> None:
        entry = out["convergence"] = converge(plan.scenario, levels, orbits)
        if "error" in entry:
            out["error"] = f"a step's run failed: {entry['error']}"
        with interrupts.shielded():
            write(entry, out_dir, plan.title)

    return runner


def rows(entry: dict[str, Any]) -> list[list[Any]]:
    """convergence.csv: per step, its max |angle|, the estimated error of its history per
    angle [rad] and the energy residual [1]."""
    head = ["step_s", *(f"{a}_max_abs_rad" for a in AXES),
            *(f"{a}_history_error_rad" for a in AXES), "energy_residual_rel"]
    table = [head]
    energy = (entry.get("energy_residual") or {}).get("values")
    for i, h in enumerate(entry["steps_s"]):
        table.append([h, *(entry["angles"][a]["max_abs_rad"]["values"][i] for a in AXES),
                      *(entry["angles"][a]["history"]["errors"][i] for a in AXES),
                      energy[i] if energy else ""])
    return table


def write(entry: dict[str, Any], out_dir: Path, title: str) -> None:
    """convergence.csv and convergence.png (when every step ran)."""
    import csv

    from orchestrator.results import figures_predictability     # matplotlib: only to draw

    if "angles" not in entry:
        return
    with atomic.replacing(out_dir / TABLE) as f:
        csv.writer(f).writerows([[repr(x) if isinstance(x, float) else x for x in row]
                                 for row in rows(entry)])
    figures_predictability.convergence(entry, out_dir / FIGURE, title)
