"""One run assembly for every simulation, from a scenario file or from an SSP archive: the
algorithm from the settings, the observers of the system, the run (the master, or the
monolithic solve), its summary and the files it writes. Both paths give the same summary keys
for the same system.

Recorded: every scalar output of every slave at every step (not the elements of arrays,
``w[i,j]``, nor structured ones, ``preview.roll``: an algorithm's interface), the sums of the
``energy`` and
``angular_momentum_*`` outputs, and the fields ``w[i,j]``, ``tension[i,j]`` of a slave that has
them every ``fields_every`` steps.
"""
from __future__ import annotations

import csv
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np

from orchestrator.safety import atomic
from orchestrator.master.algorithms import algorithm_for
from orchestrator.master.execution import Master, RunResult
from orchestrator.master.monolithic_execution import run_monolithic
from orchestrator.master.observers import Fields, Observer, Recorder, SumMonitor, field_shape
from orchestrator.engine.progress import Progress
from orchestrator.master.system import System

_AXES = ("roll", "pitch", "yaw")
# the sums recorded: {name: the outputs of every slave it adds}
SUMS = {"energy": ("energy",), "work": ("load_work", "external_work"),
        "dissipated": ("energy_dissipated",),
        **{f"angular_momentum_{ax}": (f"angular_momentum_{ax}",) for ax in "xyz"}}


@dataclass(frozen=True)
class RunSettings:
    """How to run a system: the algorithm and its settings, the communication step [s] and
    the number of steps, the solver, the fields' interval; ``period`` [s], when the system
    has an orbit, for the progress bar and the count of orbits."""

    algorithm: str
    extrapolation: str
    tolerance: float
    max_iterations: int
    step: float
    steps: int
    solver: str = "cosim"
    fields_every: int = 12
    period: float | None = None

    @property
    def t_end(self) -> float:
        return self.steps * self.step


@dataclass
class Run:
    """What a simulation produced: the master's (or the monolithic solve's) result and the
    fields, with the settings it ran with."""

    result: RunResult
    fields: dict[str, np.ndarray] | None
    settings: RunSettings

    @property
    def times(self) -> np.ndarray:
        return self.result.times

    @property
    def records(self) -> dict[str, np.ndarray]:
        return self.result.records

    def __getattr__(self, name: str):
        """The rest of the result (complete, steps, error, iterations, …)."""
        if name == "result":
            raise AttributeError(name)
        return getattr(self.result, name)


def observers_for(system: System, fields_every: int) -> list[Observer]:
    """The recorder of every scalar output, the energy and momentum sums, and the fields."""
    scalars = [f"{name}.{port.name}" for name, slave in system.slaves.items()
               for port in slave.ports().values()
               if port.causality == "output" and not set("[.") & set(port.name)]
    observers: list[Observer] = [Recorder(scalars)]
    for total, outputs in SUMS.items():
        terms = [s for s in scalars if s.partition(".")[2] in outputs]
        if terms:
            observers.append(SumMonitor(total, terms))
    for name, slave in system.slaves.items():
        shape = field_shape(slave.ports())
        if shape is not None:
            observers.append(Fields(name, shape, fields_every))
            break
    return observers


def run(system: System, settings: RunSettings,
        components: Callable[[], dict] | None = None, label: str | None = None) -> Run:
    """Run ``system`` with ``settings``: through its slaves with the master, or — solver
    ``monolithic`` — the components ``components()`` constructs ({name: component}) coupled
    directly. ``label``: show a progress bar under that name."""
    observers = observers_for(system, settings.fields_every)
    bar = Progress(label, settings.period) if label else None
    on_step = bar.update if bar else None
    try:
        if settings.solver == "monolithic":
            result = run_monolithic(system, components, settings.step, settings.t_end,
                                    observers, on_step)
        else:
            algorithm = algorithm_for(settings.algorithm, list(system.slaves),
                                      settings.extrapolation, settings.tolerance,
                                      settings.max_iterations)
            algorithm.check(system)
            before = algorithm.note
            if before:                         # a fallback: say so before the run
                print(f"ssps: {before}", file=sys.stderr)
            result = Master(system, algorithm, settings.step, 0.0, observers).run(
                settings.t_end, on_step)
            if result.note and result.note != before:    # found during the run
                print(f"ssps: {result.note}", file=sys.stderr)
    finally:
        if bar:
            bar.close()
    fields = next((o.fields() for o in observers if isinstance(o, Fields)), None)
    return Run(result, fields, settings)


def _series(records: dict[str, np.ndarray], output: str) -> np.ndarray | None:
    """The record ``"slave.output"`` of the first slave that has ``output``, or None."""
    return next((v for k, v in records.items() if k.partition(".")[2] == output), None)


def euler_angles(records: dict[str, np.ndarray]) -> np.ndarray | None:
    """(n, 3) roll, pitch, yaw [rad] (3-2-1, body frame relative to the orbital frame) of the
    first slave with each output, or None when a run records no attitude."""
    angles = [_series(records, a) for a in _AXES]
    return np.column_stack(angles) if all(a is not None for a in angles) else None


def summary(run: Run) -> dict[str, Any]:
    """The ``simulate`` entry of summary.json (a public interface, see README): the figures
    the recorded outputs allow."""
    r, res, s = run.records, run.result, run.settings
    out: dict[str, Any] = {}
    angles = euler_angles(r)
    if angles is not None and angles.size:
        out["max_abs_rad"] = dict(zip(_AXES, np.max(np.abs(angles), axis=0).tolist()))
    rate = _series(r, "orbit_rate")
    period = s.period or (2 * np.pi / float(rate[0]) if rate is not None and rate.size
                          and rate[0] > 0 else None)
    if period:
        out["orbits"] = res.steps * s.step / period
    out |= {"steps": res.steps, "step_s": s.step,
            "algorithm": s.algorithm if s.solver == "cosim" else None, "solver": s.solver,
            "wall_time_s": res.wall_time_s, "max_interface_residual": res.max_interface_residual,
            "mean_iterations": float(np.mean(res.iterations)) if res.iterations.size else 0.0}
    if r.get("energy") is not None and r["energy"].size:
        out["energy_balance"] = energy_balance(r)
    for key, output, cast in (("max_slack_count", "slack_count", int),
                              ("max_tension_N", "max_tension", float)):
        series = _series(r, output)
        if series is not None and series.size:
            out[key] = cast(np.max(series))
    if run.fields is not None:
        w = run.fields["w"]
        out["max_w_m"] = float(np.max(np.abs(w))) if w.size else 0.0
    if res.note:
        out["algorithm_note"] = res.note
    out["complete"] = res.complete
    if res.error is not None:
        out["error"] = {"slave": res.error.slave, "time_s": res.error.time,
                        "message": res.error.message}
    return out


def energy_balance(records: dict[str, np.ndarray]) -> dict[str, float]:
    """The system's energy balance over a run (docs/physics.md §5): the residual
    R(t) = E(t) − E(0) − W(t) + D(t) of the energy E (the sum of every ``energy`` output), the
    work W of the time-varying loads and of the external torques, and the energy D the damping
    took. Without loads and damping R is the energy's drift; with them it is what the
    integrator and the coupling leave unbalanced. ``residual_rel``: max |R| over the largest of
    max |E|, max |W| and max |D| [1] (E is 0 at the flat, aligned state at rest)."""
    energy = records["energy"]
    change = energy - energy[0]
    work = records.get("work", np.zeros_like(energy))
    dissipated = records.get("dissipated", np.zeros_like(energy))
    residual = change - work + dissipated
    scale = max(float(np.max(np.abs(energy))), float(np.max(np.abs(work))),
                float(np.max(np.abs(dissipated))))
    return {"residual_rel": float(np.max(np.abs(residual)) / scale) if scale else 0.0,
            "max_residual_J": float(np.max(np.abs(residual))),
            "energy_change_J": float(change[-1]), "work_J": float(work[-1]),
            "dissipated_J": float(dissipated[-1])}


def write(run: Run, out_dir: Path, title: str = "",
          nodes: tuple[np.ndarray, np.ndarray] | None = None) -> None:
    """timeseries.csv (time, then the true anomaly when there is one, then every record by
    name), fields.npz and the figures the records allow, each file whole
    (``orchestrator.safety.atomic``); ``nodes``: the x and y [m] of the field nodes, for fields.npz
    and the deformation snapshots. A run that stopped before its first point (a slave that
    failed to initialise) has only the header of timeseries.csv."""
    records = {k: v for k, v in run.records.items() if v.dtype.kind in "fiub"}
    anomaly_key = next((k for k in records if k.partition(".")[2] == "true_anomaly"), None)
    names = ([anomaly_key] if anomaly_key else []) + sorted(k for k in records
                                                            if k != anomaly_key)
    with atomic.replacing(out_dir / "timeseries.csv") as f:
        writer = csv.writer(f)
        writer.writerow(["time_s"] + names)
        columns = [run.times] + [records[k].astype(float) for k in names]
        writer.writerows([repr(float(x)) for x in row] for row in zip(*columns))
    if not len(run.times):
        return
    anomaly = records[anomaly_key] if anomaly_key else None
    if run.fields is not None:
        extra = {} if nodes is None else {"x_nodes": nodes[0], "y_nodes": nodes[1]}
        if anomaly is not None:
            extra["true_anomaly"] = np.interp(run.fields["times"], run.times, anomaly)
        atomic.write_with(out_dir / "fields.npz",
                          lambda f: np.savez_compressed(f, **extra, **run.fields))
    if anomaly is None:
        return
    from orchestrator.results import figures_dynamics as fig

    angles = euler_angles(records)
    if angles is not None:
        fig.euler_angles(anomaly, *angles.T, out_dir / "euler_angles.png", title)
    slack, tension = _series(records, "slack_count"), _series(records, "max_tension")
    if slack is not None and tension is not None:
        fig.slack_history(anomaly, slack, tension, out_dir / "slack.png", title)
    temperatures = [_series(records, f"temperature_{face}") for face in ("top", "bottom")]
    torque = [_series(records, f"radiation_torque_{ax}") for ax in "xyz"]
    heat = tuple(temperatures) if all(t is not None for t in temperatures) else None
    on = all(t is not None for t in torque) and any(np.any(t) for t in torque)
    pressure = np.array(torque) if on else None
    if heat is not None or pressure is not None:
        fig.sun_history(anomaly, _series(records, "shadow_factor"), heat, pressure,
                        out_dir / "sun.png", title)
    if run.fields is not None and nodes is not None and len(run.fields["times"]):
        fig.panel_snapshots(np.interp(run.fields["times"], run.times, anomaly), *nodes,
                            run.fields["w"], out_dir / "deformation_history.png", title)
