"""``sweep.analysis = "closed_loop"``: control–structure interaction, the closed-loop damping
of each mode from the linear model and from the nonlinear co-simulation side by side
(docs/linearization.md §5).

Per point: the linear model of the point's system (``orchestrator.run.linearize``) gives every
closed-loop pole; the modes the angles see — the attitude modes, and any other whose
attitude share is at least ``VISIBLE`` (an attitude–bending hybrid) — are tracked. The
point's simulation, released from rest at its equilibrium with Table 2's initial rates, is
read at the controller's sample instants, and the eigensystem realisation algorithm (ERA,
Juang & Pappa 1985), which knows nothing of the model, finds the poles in its angles: pitch
alone, roll with yaw (the symmetric panel keeps pitch apart from the gyroscopic pair), each
of twice the order of the tracked modes of that group plus two. Each tracked mode takes the
identified pole nearest it, if within ``MATCH`` and no other tracked mode's; the same ERA on
the linear model's own response from the same release (``era_linear``) is the method's
error bar. Modes the angles do not see (the paper tethers' bending modes, 1–3 % attitude
share, within 3 % of each other in frequency: half an orbit cannot tell them apart) have
their damping from the linear model only.
"""
from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

import numpy as np

from orchestrator.results.records import simulation_summary
from orchestrator.run.linearize import linearize, poles
from orchestrator.run.plan import from_scenario
from orchestrator.safety import atomic
from orchestrator.scenario.schema import schema

VISIBLE = 0.05          # [1]: the attitude share from which a mode is tracked in the angles
MATCH = 0.2             # [1]: |s_ERA − s_linear| / |s_linear| below which they match
TRACKED = 8
MIN_ROWS = 4            # ERA's fewest block rows: a record of 12 samples
ATTITUDE = ("roll", "pitch", "yaw")
GROUPS = {"pitch": ("pitch",), "roll-yaw": ("roll", "yaw")}


def era(samples: np.ndarray, period: float, order: int, rows: int = 20) -> np.ndarray:
    """The poles s [1/s] of the free response ``samples`` (k, p) taken every ``period`` [s]:
    ERA's realisation of ``order`` states from the block Hankel matrix of ``rows`` block rows
    (each output scaled to its largest |value|; fewer block rows when the record is shorter
    than three times them, none below ``MIN_ROWS``), s = ln z / period."""
    y = samples / np.maximum(np.max(np.abs(samples), axis=0), 1e-300)
    rows = min(rows, len(y) // 3)
    if rows < MIN_ROWS:
        return np.zeros(0, complex)
    cols = len(y) - rows
    hankel = np.vstack([y[i:i + cols].T for i in range(rows)])
    shifted = np.vstack([y[i + 1:i + 1 + cols].T for i in range(rows)])
    u, s, vt = np.linalg.svd(hankel, full_matrices=False)
    order = min(order, int(np.sum(s > 1e-12 * s[0])))
    root = np.diag(s[:order] ** -0.5)
    z = np.linalg.eigvals(root @ u[:, :order].T @ shifted @ vt[:order].T @ root)
    return np.log(z.astype(complex)) / period


def tracked(poles: list[dict], period: float) -> list[dict]:
    """The modes the angles see (module docstring), oscillating, below half the Nyquist
    frequency π/T, the slowest ``TRACKED``; each with its ``group``."""
    out = []
    for p in poles:
        shares = p.get("shares", {})
        seen = sum(shares.get(a, 0.0) for a in ATTITUDE)
        if p["imag_rad_s"] > 0 and p["natural_frequency_rad_s"] < 0.5 * np.pi / period and \
                (p.get("label") in ATTITUDE or seen >= VISIBLE):
            group = "pitch" if shares["pitch"] >= max(shares["roll"], shares["yaw"]) \
                else "roll-yaw"
            out.append(p | {"group": group})
    return out[:TRACKED]


def identified(angles: dict[str, np.ndarray], modes: list[dict], period: float
               ) -> list[dict | None]:
    """Per tracked mode, ERA's pole in the ``angles`` ({axis: samples every ``period`` [s]})
    nearest it (module docstring) as {frequency_Hz, damping_ratio, distance}, or None."""
    out: list[dict | None] = [None] * len(modes)
    for group, axes in GROUPS.items():
        members = [k for k, m in enumerate(modes) if m["group"] == group]
        if not members:
            continue
        found = era(np.column_stack([angles[a] for a in axes]), period, 2 * len(members) + 2)
        found = found[found.imag > 0]
        if not found.size:
            continue
        chosen = {}
        for k in members:
            s = complex(modes[k]["real_rad_s"], modes[k]["imag_rad_s"])
            distance = np.abs(found - s) / abs(s)
            j = int(np.argmin(distance))
            if distance[j] <= MATCH:
                chosen[k] = (j, float(distance[j]))
        taken = [j for j, _ in chosen.values()]
        for k, (j, distance) in chosen.items():
            if taken.count(j) == 1:             # one identified pole, one mode
                out[k] = {"frequency_Hz": float(found[j].imag / (2 * np.pi)),
                          "damping_ratio": float(-found[j].real / abs(found[j])),
                          "distance": distance}
    return out


def released(model, rates: dict[str, float], samples: int) -> dict[str, np.ndarray]:
    """The sampled linear ``model``'s angles at its first ``samples`` instants, released from
    its operating point with the Euler-angle ``rates`` ({state name: rad/s})."""
    x = np.zeros(len(model.states))
    for name, rate in rates.items():
        x[model.states.index(name)] = rate
    rows = {a: next(i for i, o in enumerate(model.outputs) if o.endswith(f".{a}"))
            for a in ATTITUDE}
    out = {a: np.empty(samples) for a in ATTITUDE}
    for k in range(samples):
        for a, i in rows.items():
            out[a][k] = model.C[i] @ x
        x = model.A @ x
    return out


def sampled(scenario) -> tuple[str, float]:
    """(name, sample period [s]) of the system's sampled component (the controller)."""
    found = [(n, e.parameters["sample_period"]) for n, e in scenario.structure().elements.items()
             if "sample_period" in e.parameters]
    if len(found) != 1:
        raise ValueError("sweep.analysis = 'closed_loop': the system needs one sampled "
                         f"controller (a sample_period), found {len(found)}")
    return found[0]


def sweep_point(point) -> dict[str, Any]:
    """A closed-loop sweep point's entry: the linear poles (``linear``: the slowest 24), the
    tracked modes with ERA's poles in the co-simulation (``nonlinear``) and in the linear
    model's own response (``era_linear``), the simulation's summary and the largest control
    torque [N m]."""
    controller, period = sampled(point)
    lin = linearize(point)
    all_poles = poles(lin)
    with from_scenario(point, "simulate") as plan:
        run = plan.simulate(progress=False)          # the sweep draws its own bar
    if not run.result.complete and run.result.error is None:
        raise KeyboardInterrupt
    entry = {"linear": all_poles[:24], "simulate": simulation_summary(run)}
    if run.result.error:
        return entry | {"error": run.result.error.message}
    at = np.nonzero(np.isclose(np.mod(run.times + 0.5 * period, period), 0.5 * period,
                               atol=1e-6 * period))[0]
    body = next(n for n, c in lin.components.items()
                if getattr(c, "coupling_role", None) == "rigid_body")
    angles = {a: run.records[f"{body}.{a}"][at] for a in ATTITUDE}
    modes = tracked(all_poles, period)
    ours = identified(released(lin.system, _rates(point, body), len(at)), modes, period)
    theirs = identified(angles, modes, period)
    entry["modes"] = [m | {"nonlinear": nl, "era_linear": el}
                      for m, nl, el in zip(modes, theirs, ours)]
    torque = [run.records[f"{controller}.torque_{ax}"] for ax in "xyz"
              if f"{controller}.torque_{ax}" in run.records]
    if torque:
        entry["max_torque_N_m"] = float(np.max(np.abs(np.array(torque))))
    return entry


def _rates(point, body: str) -> dict[str, float]:
    """{state: initial Euler-angle rate [rad/s]} of the simulation's release: the
    Attitude's parameters as the point's system gives them (Table 2's fraction)."""
    parameters = point.structure().elements[body].parameters
    return {f"{body}.{a}_rate": parameters[f"{a}_rate0"] for a in ATTITUDE}


def write_sweep(sweep: dict[str, Any], out_dir: Path, title: str) -> None:
    """closed_loop.csv (a row per point and tracked mode: the linear model's frequency and
    damping, ERA's in the co-simulation and in the linear response) and closed_loop.png (the
    damping against the swept key, and the pole map)."""
    from orchestrator.results.figures_control import closed_loop_sweep   # matplotlib

    key = sweep["parameters"][0]
    with atomic.replacing(out_dir / "closed_loop.csv") as f:
        writer = csv.writer(f)
        writer.writerow([key, "label", "frequency_Hz", "damping_ratio",
                         "cosim_frequency_Hz", "cosim_damping_ratio",
                         "era_linear_frequency_Hz", "era_linear_damping_ratio"])
        for point in sweep["points"]:
            for m in point.get("modes", []):
                cells = [_value(point["value"], key), m["label"], repr(m["frequency_Hz"]),
                         repr(m["damping_ratio"])]
                for found in (m["nonlinear"], m["era_linear"]):
                    cells += [repr(found[k]) if found else "" for k in ("frequency_Hz",
                                                                        "damping_ratio")]
                writer.writerow(cells)
    unit = schema()[key].unit
    closed_loop_sweep(sweep, out_dir / "closed_loop.png", title,
                      f"{key} [{unit}]" if unit else key)


def _value(value: Any, key: str) -> Any:
    return value[key] if isinstance(value, dict) else value
