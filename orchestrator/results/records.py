"""What a simulation produced — the master's (or the monolithic solve's) result, the fields and
the settings — and the figures of it that ``summary.json`` reports (a public interface, see
``docs/results.md``): the largest angles, the energy balance, the slack count, the error."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from orchestrator.master.execution import RunResult
from orchestrator.master.settings import RunSettings

AXES = ("roll", "pitch", "yaw")


@dataclass
class Simulation:
    """A simulation's ``result`` (times, records, completion, error …), its ``fields`` (the
    ``Fields`` observer's, or None) and the ``settings`` it ran with."""

    result: RunResult
    fields: dict[str, np.ndarray] | None
    settings: RunSettings

    @property
    def times(self) -> np.ndarray:
        return self.result.times

    @property
    def records(self) -> dict[str, np.ndarray]:
        return self.result.records


def series(records: dict[str, np.ndarray], output: str) -> np.ndarray | None:
    """The record ``"slave.output"`` of the first slave that has ``output``, or None."""
    return next((v for k, v in records.items() if k.partition(".")[2] == output), None)


def euler_angles(records: dict[str, np.ndarray]) -> np.ndarray | None:
    """(n, 3) roll, pitch, yaw [rad] (3-2-1, body frame relative to the orbital frame) of the
    first slave with each output, or None when a run records no attitude."""
    angles = [series(records, a) for a in AXES]
    return np.column_stack(angles) if all(a is not None for a in angles) else None


def slave_failure(error) -> str:
    """The summary's ``error`` text of a slave that failed (``slaves.SlaveError``)."""
    return f"{error.slave} failed at t = {error.time} s: {error.message}"


def simulation_summary(sim: Simulation) -> dict[str, Any]:
    """The ``simulate`` entry of summary.json: the figures the recorded outputs allow."""
    r, res, s = sim.records, sim.result, sim.settings
    out: dict[str, Any] = {}
    angles = euler_angles(r)
    if angles is not None and angles.size:
        out["max_abs_rad"] = dict(zip(AXES, np.max(np.abs(angles), axis=0).tolist()))
    rate = series(r, "orbit_rate")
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
        values = series(r, output)
        if values is not None and values.size:
            out[key] = cast(np.max(values))
    if sim.fields is not None:
        w = sim.fields["w"]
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
