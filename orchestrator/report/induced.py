"""Thermally induced attitude motion (Figs. 17, 19b, 22): a run's Euler angles minus those of
the same run without δT.

Every run starts from the same initial Euler-angle rates (``initial.rate_fraction`` of the
orbital rate n), which excite a libration with or without δT; what the paper calls the
thermally induced motion is the rest, θ(t) − θ₀(t), θ₀ the Euler angles of the same run with
δT ≡ 0. That run is the same for every amplitude of a Fig. 17 sweep, so ``References`` runs
each distinct one once, or takes it from a paper scenario that already ran with its values.
A simulate sweep keeps its points' histories (``results.histories``), so they are not run
again.
"""
from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import numpy as np

from orchestrator.results.histories import (HISTORIES, History, read_histories,
                                            read_timeseries)
from orchestrator.results.records import AXES
from orchestrator.run.folder import run_into
from orchestrator.run.plan import from_scenario
from orchestrator.scenario.file import Scenario

# δT ≡ 0; the amplitude is then irrelevant, set to its default so that equal runs have equal
# values (fig19b's run without δT is fig19a)
THERMAL_OFF = {"delta_T.profile": "constant", "delta_T.value": 0.0, "delta_T.amplitude": 1.0}
NO_DELTA_T = "no_delta_T"       # sub-folder of the report for the runs without δT
_TIME_TOLERANCE = 1e-9          # relative: both runs sample t = k h on the same step


def has_thermal_input(values: dict[str, Any]) -> bool:
    """The scenario's δT is not identically zero."""
    return values["delta_T.amplitude"] != 0.0 and (
        values["delta_T.profile"] != "constant" or values["delta_T.value"] != 0.0)


def without_thermal_input(scenario: Scenario) -> Scenario:
    """The same run with δT ≡ 0, as a simulate scenario named ``<name>_no_delta_T`` (a sweep
    point's keys other than the sweep's own), alone (no ensemble)."""
    values = {k: v for k, v in scenario.values.items() if not k.startswith("sweep.")}
    values |= THERMAL_OFF | {"ensemble.members": 1, "scenario.kind": "simulate",
                             "scenario.name": f"{scenario.name}_{NO_DELTA_T}",
                             "scenario.description": f"{scenario.description} — without δT"}
    return Scenario(scenario.path, values)


def run_key(values: dict[str, Any]) -> tuple:
    """What makes two runs the same run: every value but the scenario's name, the sweep's
    and the ensemble's (member 0 of an ensemble is the run)."""
    return tuple(sorted((k, repr(v)) for k, v in values.items()
                        if not k.startswith(("scenario.", "sweep.", "ensemble."))))


def induced(history: History, reference: History) -> dict[str, float] | None:
    """max |θ(t) − θ₀(t)| [rad] per axis over the run's times, θ₀ the ``reference`` (the run
    without δT); None when the reference does not cover the run (it stopped early)."""
    n = len(history.times)
    if len(reference.times) < n or not np.allclose(reference.times[:n], history.times,
                                                   rtol=_TIME_TOLERANCE, atol=0.0):
        return None
    difference = history.angles - reference.angles[:n]
    return dict(zip(AXES, np.max(np.abs(difference), axis=0).tolist()))


def rates_within(bound: float, rate_fraction: float, libration: dict[str, float]) -> float:
    """The initial-rate fraction [1] of n whose libration stays within ±``bound`` [rad] on
    every axis: without δT the motion is linear in the initial rates (every tether taut,
    angles ≪ 1 rad), so it scales as ``bound`` / max |θ₀|."""
    return rate_fraction * bound / max(libration.values())


class References:
    """The runs without δT of one report, each computed once.

    ``done``: {run_key: (name, folder)} of the runs already made (a paper scenario without δT
    is its own reference); the others are run into ``folder/no_delta_T/<name>_no_delta_T/``.
    """

    def __init__(self, folder: Path, done: dict[tuple, tuple[str, Path]]):
        self.folder, self.done = folder, dict(done)
        self.histories: dict[tuple, History | None] = {}

    def of(self, scenario: Scenario) -> tuple[str, History | None]:
        """(its folder relative to the report, its History or None if it failed) of the run
        of ``scenario`` without δT."""
        reference = without_thermal_input(scenario)
        key = run_key(reference.values)
        if key not in self.done:
            folder = self.folder / NO_DELTA_T / reference.name
            try:
                with from_scenario(reference) as plan:
                    run_into(plan, folder)
            except Exception as exc:        # recorded in its summary.json; the report goes on
                print(f"ssps reproduce: {reference.name}: {exc}", file=sys.stderr)
            self.done[key] = (f"{NO_DELTA_T}/{reference.name}", folder)
        name, folder = self.done[key]
        if key not in self.histories:
            path = folder / "timeseries.csv"
            self.histories[key] = read_timeseries(path) if path.is_file() else None
        return name, self.histories[key]


def analyse(scenario: Scenario, summary: dict, folder: Path,
            references: References) -> dict | None:
    """The report's ``induced`` entry of a simulation or a simulate sweep whose results are in
    ``folder`` (None for other kinds, or a run that wrote no time series).

    ``reference`` (where the run without δT is), ``libration_rad`` (its max |θ₀| per axis),
    ``rate_fraction`` (the initial rates, of n), and for a run with δT ``max_abs_rad``, its
    thermally induced angles per axis, or for a sweep ``points``, those of each point (None
    where not computed). A run without δT is its own reference.
    """
    if scenario.kind == "simulate":
        return _simulation(scenario, folder / "timeseries.csv", references)
    if scenario.kind == "sweep" and scenario.values["sweep.analysis"] == "simulate":
        return _sweep(scenario, summary.get("sweep", {}).get("points", []),
                      read_histories(folder / HISTORIES, len(scenario.sweep_points())),
                      references)
    return None


def _simulation(scenario: Scenario, path: Path, references: References) -> dict | None:
    if not path.is_file():
        return None
    history = read_timeseries(path)
    if not has_thermal_input(scenario.values):
        return _entry(scenario, scenario.name, history)
    name, reference = references.of(scenario)
    return _entry(scenario, name, reference) | {
        "max_abs_rad": induced(history, reference) if reference else None}


def _sweep(scenario: Scenario, entries: list[dict], histories: list[History | None],
           references: References) -> dict | None:
    """Each finished point with δT, from its kept history, against its run without δT (one
    for all the points of a Fig. 17 sweep: only the amplitude differs)."""
    entry, points = None, []
    for (_, point), result, history in zip(scenario.sweep_points(), entries, histories):
        if ("error" in result or "simulate" not in result or history is None
                or not has_thermal_input(point.values)):
            points.append(None)
            continue
        name, reference = references.of(point)
        entry = entry or _entry(point, name, reference)
        points.append(induced(history, reference) if reference else None)
    return entry | {"points": points} if entry else None


def _entry(scenario: Scenario, reference_name: str, reference: History | None) -> dict:
    return {"reference": reference_name,
            "libration_rad": reference.max_abs() if reference else None,
            "rate_fraction": scenario.values["initial.rate_fraction"]}
