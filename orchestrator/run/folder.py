"""The one folder protocol of every run, from a scenario file or an SSP archive.

``run_into(plan, out)`` claims the results folder (one run at a time: ``safety.folders``),
removes what an earlier run left there (``OUTPUTS``, so the folder shows this run only), runs
the plan's kind, and writes ``summary.json`` last — whole, with ``complete`` (the run ended and
every file was written) and, on a failure, ``error`` — with Ctrl-C and SIGTERM held while the
files are written (``interrupts.shielded``). Each runner records its results in the summary
before it writes its files, so a second Ctrl-C then loses nothing from summary.json.
NoStableEquilibrium is recorded as the ``error``; any other exception (a full disk, Ctrl-C,
SIGTERM) is recorded too and raised again.

summary.json is reserved first (``atomic.reserve``: 16 KiB saying the run did not end, which
is what a run killed by SIGKILL leaves): when the disk is full at the end, the summary —
whole if it fits, else its head with ``complete`` and ``error`` — is written in place into
those blocks (a full disk during a sweep, or ``ulimit -f``, left no summary at all). No room
for the reserve itself is a ``MachineFailure`` before any work.
"""
from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any, Callable

from components.structure.equilibrium import NoStableEquilibrium
from orchestrator.results import figure_worker
from orchestrator.results import histories, simulation_figures, simulation_files, tables
from orchestrator.results.records import simulation_summary, slave_failure
from orchestrator.run import ensemble, step_convergence
from orchestrator.run.plan import RunPlan
from orchestrator.run.statics import (DEFINITIONS, equilibrium_summary, modes_summary,
                                      no_equilibrium, solve)
from orchestrator.run.sweep import run_sweep
from orchestrator.safety import atomic, interrupts
from orchestrator.safety.errors import MachineFailure
from orchestrator.safety.folders import claimed, clear_outputs
from orchestrator.safety.interrupts import STOPPED, ctrl_c

# every file a run may write, whatever its kind and origin
OUTPUTS = ("summary.json", "equilibrium_nodes.csv", "modes.csv", "sweep.csv",
           "deformation.png", "tension.png",
           *(f"modes_{definition}.png" for definition in DEFINITIONS), "sweep.png",
           *simulation_files.FILES, "amplitude_sweep.png", histories.HISTORIES,
           "closed_loop.csv", "closed_loop.png", *ensemble.FILES, *step_convergence.FILES)
# summary entries that say whether they completed
PARTS = ("simulate", "sweep", "ensemble", "convergence")


def run_into(plan: RunPlan, out: str | Path, runner: Callable | None = None,
             draw_apart: bool = False) -> dict[str, Any]:
    """Run ``plan`` into the folder ``out`` (created and claimed) — with ``runner`` (a function
    like those of ``_RUNNERS``: ``ssps converge``'s) or its kind's —; return its summary.
    ``draw_apart``: a simulation's figures are drawn by worker processes started before
    it steps (``results.figure_worker``: what a one-run process such as ``ssps run`` gains
    by; a process that has drawn once already has matplotlib imported)."""
    with claimed(Path(out)) as folder:
        clear_outputs(folder, OUTPUTS)
        summary = dict(plan.head)
        _reserve_summary(folder / "summary.json", summary)
        try:
            if runner is not None:
                runner(plan, folder, summary)
            elif plan.kind == "simulate":
                _run_simulation(plan, folder, summary, draw_apart)
            else:
                _RUNNERS[plan.kind](plan, folder, summary)
        except NoStableEquilibrium as exc:
            summary["error"] = no_equilibrium(exc)
        except BaseException as exc:             # a failure, a full disk, Ctrl-C, SIGTERM
            summary["error"] = STOPPED if ctrl_c(exc) else f"{type(exc).__name__}: {exc}"
            raise
        finally:
            summary["complete"] = "error" not in summary and False not in (
                summary.get(part, {}).get("complete") for part in PARTS)
            with interrupts.shielded():
                _write_summary(folder / "summary.json", summary)
    return summary


def _reserve_summary(path: Path, head: dict[str, Any]) -> None:
    unfinished = {"complete": False, "error": f"the run did not end (pid {os.getpid()}: still "
                  "running, or killed)"}
    try:
        atomic.reserve(path, json.dumps(head | unfinished, indent=2, default=atomic.plain),
                       json.dumps(unfinished))
    except OSError as exc:
        raise MachineFailure(f"{path}: no room for the run's summary ({exc.strerror}): "
                             "nothing was run") from None


def _write_summary(path: Path, summary: dict[str, Any]) -> None:
    """summary.json written whole; on a full disk (or ``ulimit -f``) the failure added to
    its ``error`` and what fits of it written into its reserve."""
    try:
        atomic.write_json(path, summary, default=atomic.plain)
        return
    except OSError as exc:
        failure = f"summary.json: {type(exc).__name__}: {exc}"
    summary["error"] = f"{summary['error']}; then {failure}" if "error" in summary else failure
    summary["complete"] = False
    whole = json.dumps(summary, indent=2, default=atomic.plain)
    head = {k: summary[k] for k in ("scenario", "ssp", "complete", "error") if k in summary}
    cut = head | {"cut": f"the whole summary ({len(whole.encode()):,} bytes) did not fit in "
                  "the space reserved for it"}
    for text in (whole, json.dumps(summary, default=atomic.plain), json.dumps(cut, default=atomic.plain)):
        try:
            atomic.overwrite_reserved(path, text)
            return
        except ValueError:
            continue


def _run_statics(plan: RunPlan, out_dir: Path, out: dict[str, Any]) -> None:
    from orchestrator.results import figures      # matplotlib: only to draw

    scenario = plan.scenario
    with_modes = scenario.kind == "modes"
    solution = solve(scenario, with_modes)
    eq = solution.equilibrium
    out["equilibrium"] = equilibrium_summary(eq)
    if with_modes:
        out["modes"] = modes_summary(solution.modes)
    with interrupts.shielded():
        tables.write_nodes(eq, out_dir / "equilibrium_nodes.csv")
        figures.deformation(eq, out_dir / "deformation.png", plan.title)
        figures.tension_map(eq, out_dir / "tension.png", plan.title)
        if with_modes:
            tables.write_modes(out["modes"], out_dir / "modes.csv")
            for definition, modes in solution.modes.items():
                figures.mode_shapes(modes, eq, out_dir / f"modes_{definition}.png",
                                    f"{plan.title} — {definition}")


def _run_simulation(plan: RunPlan, out_dir: Path, out: dict[str, Any],
                    draw_apart: bool) -> None:
    # an ensemble's other members step beside member 0 (on this machine's cores, with the
    # embedded cluster): one CPU more is busy
    busy = os.getloadavg()[0] + (1.0 if plan.parallel else 0.0)
    shares = simulation_figures.shares(os.cpu_count(), busy) if draw_apart else ()
    if plan.parallel:                    # an ensemble (run.ensemble)
        ensemble.run_ensemble(plan, out_dir, out, shares)
        return
    with figure_worker.started(shares, out_dir) as workers:
        sim = plan.simulate()
        out["simulate"] = simulation_summary(sim)
        if sim.result.error:
            out["error"] = slave_failure(sim.result.error)
        with interrupts.shielded():
            simulation_files.write(sim, out_dir, plan.title, workers)


# each runner records its results in the summary (its third argument), then writes its files
_RUNNERS = {"equilibrium": _run_statics, "modes": _run_statics, "sweep": run_sweep}
