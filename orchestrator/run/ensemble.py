"""A simulate scenario as an ensemble (``ensemble.members`` > 1; docs/predictability.md):
member 0 is the run itself — the plan's system, in this process, with its progress bar and its
usual files —; members 1… are the same scenario with the nudged keys (``scenario.members``),
on the active engine (Dask: an embedded LocalCluster, ``--scheduler`` or serially) at the same
time. ``summary["ensemble"]`` gets the members, the seed and the nudges, per angle the spread's
exponent, window and horizon and the distribution of its maximum; ``ensemble.npz`` the
members' Euler angles with their envelope; ``predictability.png`` the figure. Ctrl-C keeps the
members that finished.
"""
from __future__ import annotations

import contextlib
import sys
from pathlib import Path
from typing import Any

import numpy as np

from orchestrator.engine import cluster
from orchestrator.engine.progress import PointsProgress
from orchestrator.results import figure_worker, histories, predictability, simulation_files
from orchestrator.results.records import AXES, simulation_summary, slave_failure
from orchestrator.run.plan import RunPlan, from_scenario
from orchestrator.safety import atomic, interrupts
from orchestrator.safety.interrupts import ctrl_c
from orchestrator.scenario.file import Scenario
from orchestrator.scenario.members import member_values

HISTORIES, FIGURE = "ensemble.npz", figure_worker.ENSEMBLE_FIGURE
FILES = (HISTORIES, FIGURE)


def member(path: str, values: dict[str, Any], recorded: tuple[str, ...] | None = None
           ) -> dict[str, Any]:
    """One member's run, a pure function of the scenario file and its values (for a worker):
    {"history": its Euler angles (``histories.History``), "simulate": its summary entry,
    "complete"} and "error" when a slave failed; Ctrl-C stops it (KeyboardInterrupt).
    ``recorded``: only these outputs recorded (``simulation.observers_for``), the summary
    entry then of them alone."""
    with from_scenario(Scenario(Path(path), values), "simulate") as plan:
        sim = plan.simulate(progress=False, recorded=recorded)
    if not sim.result.complete and sim.result.error is None:
        raise KeyboardInterrupt
    entry = {"history": histories.from_records(sim.times, sim.records),
             "simulate": simulation_summary(sim), "complete": sim.result.complete}
    if sim.result.error is not None:
        entry["error"] = sim.result.error.message
    return entry


def nudges(scenario: Scenario, members: int | None = None) -> list[dict[str, Any]]:
    """Every member's nudged keys {key: value} (member 0's: the scenario's own); ``members``
    of them (default: the scenario's)."""
    v = scenario.values
    return member_values(v, members or v["ensemble.members"], v["ensemble.seed"],
                         v["ensemble.relative"], v["ensemble.absolute"])


# what a member that was stopped, not failed, has as its error
_STOPPED = (cluster.INTERRUPTED, "did not finish")


def run_ensemble(plan: RunPlan, out_dir: Path, out: dict[str, Any],
                 shares: tuple[tuple[str, ...], ...] = ()) -> None:
    """Member 0 as a simulation runs (its summary in ``out["simulate"]``, its files, its
    figures drawn by workers of ``shares``: ``results.figure_worker``), the other members
    beside it — member 0's files are written while they step —, then ``out["ensemble"]`` and
    the ensemble's files."""
    scenario = plan.scenario
    members = nudges(scenario)
    # the others record their Euler angles only, all the ensemble reads of them (a tenth
    # less of a co-simulated step than recording everything, the same bits)
    args = [(str(scenario.path), scenario.values | m, AXES) for m in members[1:]]
    engine = cluster.active_engine()
    # without an engine, a cluster of its own with no more workers than the members beside
    # member 0 (a twin: one, a worker process fewer to start and load the FMUs in)
    own = min(cluster.LOCAL_WORKERS, max(1, len(args)))
    with figure_worker.started(shares, out_dir) as workers, \
            cluster.DaskEngine(workers=own) if engine is None else \
            contextlib.nullcontext(engine) as on:
        batch = on.start(member, args)
        first = plan.simulate(label=f"{plan.name} (member 0 of {len(members)})")
        out["simulate"] = simulation_summary(first)     # recorded before its files
        if first.result.error:
            out["error"] = slave_failure(first.result.error)
        outcomes, stop = None, None
        try:        # member 0's files and figures while the others still step
            with interrupts.shielded():
                if not (first.result.complete or first.result.error is not None):
                    outcomes = batch.cancel()   # Ctrl-C stopped member 0: the others now
                simulation_files.write(first, out_dir, plan.title, workers)
        except BaseException as exc:    # Ctrl-C or SIGTERM (the others stopped), a full disk
            stop = exc
        if outcomes is None and (stop is None or not ctrl_c(stop)):
            progress = PointsProgress(f"{plan.name} members", len(args), unit="members")
            try:
                outcomes = batch.collect(progress)
            finally:
                progress.close()
        with interrupts.shielded():     # a second Ctrl-C: once the ensemble is recorded
            if outcomes is None:        # Ctrl-C in member 0's files: the others too
                outcomes = batch.cancel()
            kept = [histories.from_records(first.times, first.records)
                    if first.result.complete else None]
            kept += [result["history"] if result and result.get("complete") else None
                     for result, _ in outcomes]
            walls = [first.result.wall_time_s] + [
                (result or {}).get("simulate", {}).get("wall_time_s") for result, _ in outcomes]
            out["ensemble"] = summary(scenario, members, outcomes, kept) | {"wall_time_s": walls}
            broken = [f for f in out["ensemble"]["failed"] if f["error"] not in _STOPPED]
            if broken and "error" not in out:   # a failure, not a stop: the run failed (exit 1)
                out["error"] = f"ensemble member {broken[0]['member']}: {broken[0]['error']}"
            if stop is None or ctrl_c(stop):    # not after a failed write: the error, now
                write(out["ensemble"], kept, out_dir, plan.title, workers)
        if stop is not None:
            raise stop


def summary(scenario: Scenario, members: list[dict], outcomes: list, kept: list
            ) -> dict[str, Any]:
    """``summary["ensemble"]``: the settings and nudges, the members that did not finish
    (``failed``: member, error; named on stderr), and per angle the predictability
    (``angles``) of those that did; ``complete`` unless a member was stopped (a member that
    failed is the run's ``error``)."""
    v = scenario.values
    failed = [{"member": i + 1, "error": error or result.get("error", "did not finish")}
              for i, (result, error) in enumerate(outcomes)
              if error is not None or not (result or {}).get("complete")]
    if kept[0] is None:
        failed.insert(0, {"member": 0, "error": "did not finish"})
    for f in failed:
        if f["error"] != cluster.INTERRUPTED:
            print(f"ssps: {scenario.name}: ensemble member {f['member']}: {f['error']}",
                  file=sys.stderr)
    done = [h for h in kept if h is not None]
    period = scenario.physics().orbit.period
    return {"members": v["ensemble.members"], "seed": v["ensemble.seed"],
            "relative": v["ensemble.relative"], "absolute": v["ensemble.absolute"],
            "fraction": v["ensemble.fraction"], "nudged": members, "failed": failed,
            "finished": len(done), "orbit_s": period,
            "complete": not any(f["error"] in _STOPPED for f in failed),
            "angles": analyse(aligned(done), period, v["ensemble.fraction"])
            if len(done) >= 2 else None}


def aligned(kept: list[histories.History]) -> tuple[np.ndarray, np.ndarray]:
    """(times (n,) [s], members (m, n, 3) [rad]) over the times every history has."""
    n = min(len(h.times) for h in kept)
    return kept[0].times[:n], np.stack([h.angles[:n] for h in kept])


def analyse(series: tuple[np.ndarray, np.ndarray], period: float, fraction: float
            ) -> dict[str, dict[str, Any]]:
    """Per angle: the amplitude and threshold [rad], the exponent and its standard error
    [1/orbit], the growth window and the horizon [orbits, and s], and the distribution of
    the members' max |angle| [rad] (``results.predictability``)."""
    times, members = series
    spread, amplitude = predictability.spread(members), predictability.amplitude(members)
    maxima = predictability.maxima(members)
    out = {}
    for k, name in enumerate(AXES):
        g = predictability.growth(times, spread[:, k], amplitude[k], period, fraction)
        out[name] = {
            "amplitude_rad": g.amplitude, "threshold_rad": g.threshold,
            "exponent_per_orbit": None if g.exponent is None else g.exponent * period,
            "exponent_error_per_orbit": None if g.exponent_error is None
            else g.exponent_error * period,
            "window_orbits": None if g.window is None else [w / period for w in g.window],
            "horizon_orbits": None if g.horizon is None else g.horizon / period,
            "horizon_s": g.horizon,
            "max_abs_rad": predictability.distribution(maxima[:, k])}
    return out


def write(entry: dict[str, Any], kept: list, out_dir: Path, title: str,
          workers: list[figure_worker.FigureWorker] = ()) -> None:
    """ensemble.npz — ``time_s`` (n,) [s], ``member`` (m,) the indices of the members kept,
    ``euler_angles_rad`` (m, n, 3), the envelope ``minimum_rad``, ``median_rad``,
    ``maximum_rad``, ``std_rad`` and the ``spread_rad`` (n, 3), roll, pitch, yaw — and the
    figure, when two members or more finished: drawn by the first of ``workers`` that has
    not failed (matplotlib imported there already), else here."""
    if entry["angles"] is None:
        return
    index = [i for i, h in enumerate(kept) if h is not None]
    times, members = aligned([kept[i] for i in index])
    env = predictability.envelope(members)
    arrays = {"time_s": times, "member": np.array(index), "euler_angles_rad": members,
              "minimum_rad": env.minimum, "median_rad": env.median,
              "maximum_rad": env.maximum, "std_rad": env.std, "spread_rad": env.spread}
    orbits = times / entry["orbit_s"]
    drawer = next(iter(figure_worker.of_folder(workers, out_dir)), None)
    if drawer is not None:
        drawer.send_ensemble(orbits, env, entry, title)
    atomic.write_with(out_dir / HISTORIES, lambda f: np.savez_compressed(f, **arrays))
    if drawer is not None and drawer.drawn():
        return
    from orchestrator.results import figures_predictability     # matplotlib: only to draw

    figures_predictability.ensemble(orbits, env, entry, out_dir / FIGURE, title)
