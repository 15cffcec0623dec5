"""PNG figures of the attitude control study (docs/linearization.md §5), drawn on matplotlib
``Figure`` objects like ``figures`` (Agg renderer, no pyplot state).

closed_loop_sweep: the closed-loop damping ratio per tracked mode against the swept key, from
the linear model (filled) and the nonlinear co-simulation (open), beside the pole map of
every point (the root locus against the gain); controlled_angles: the Euler angles with and
without the controller, and the torque it used.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.cm import ScalarMappable
from matplotlib.colors import LogNorm, Normalize
from matplotlib.figure import Figure

from orchestrator.results.drawing import log_spaced, save
from orchestrator.results.figures_dynamics import ANGLES, _anomaly_axis

MARKERS = {"roll": "o", "pitch": "s", "yaw": "^", "bending": "D"}
POLE_MAP_LIMIT = 60.0          # [orbital rates]: the pole map's reach


def closed_loop_sweep(sweep: dict[str, Any], path: Path, title: str, label: str) -> None:
    """Left: ζ of each tracked mode against the swept key (``label`` its axis; linear filled,
    nonlinear open; symmetric-log, so that an unstable mode's ζ < 0 shows); right: the linear
    poles s/n of every point, coloured by the key's value."""
    key = sweep["parameters"][0]
    points = [p for p in sweep["points"] if "linear" in p]
    values = np.array([p["value"][key] if isinstance(p["value"], dict) else p["value"]
                       for p in points], float)
    rate = _orbit_rate(points)
    fig = Figure(figsize=(11, 4.5))
    left, right = fig.add_subplot(1, 2, 1), fig.add_subplot(1, 2, 2)
    for x, point in zip(values, points):
        for m in point.get("modes", []):
            marker = MARKERS.get(m["label"], "x")
            left.plot(x, m["damping_ratio"], marker, color="tab:blue", markersize=5)
            if m["nonlinear"]:
                left.plot(x, m["nonlinear"]["damping_ratio"], marker, color="tab:red",
                          markerfacecolor="none", markersize=8)
    if len(values) and log_spaced(values):
        left.set_xscale("log")
    left.set_yscale("symlog", linthresh=1e-2)
    left.axhline(0.0, color="black", linewidth=0.8)
    left.set_xlabel(label)
    left.set_ylabel("closed-loop damping ratio ζ [-]")
    left.plot([], [], "o", color="tab:blue", label="linear model")
    left.plot([], [], "o", color="tab:red", markerfacecolor="none", label="co-simulation")
    for mode, marker in MARKERS.items():
        left.plot([], [], marker, color="grey", label=mode)
    left.legend(fontsize=7, ncol=2)
    left.grid(True, alpha=0.3, which="both")
    low, high = (values.min(), values.max()) if len(values) else (1.0, 1.0)
    norm = (LogNorm if len(values) and log_spaced(values) else Normalize)(vmin=low,
                                                                          vmax=high)
    colours = ScalarMappable(norm=norm, cmap="viridis")
    for x, point in zip(values, points):
        s = np.array([complex(p["real_rad_s"], p["imag_rad_s"]) for p in point["linear"]])
        s = s[np.abs(s) < POLE_MAP_LIMIT * rate] / rate
        right.plot(s.real, s.imag, ".", color=colours.to_rgba(x), markersize=6)
    fig.colorbar(colours, ax=right, label=label)
    right.set_xlabel("Re s / n [-]")
    right.set_ylabel("Im s / n [-]")
    right.set_xscale("symlog", linthresh=0.01)
    right.set_xticks([-10.0, -1.0, -0.1, 0.0, 0.1, 1.0])
    right.set_xticklabels(["−10", "−1", "−0.1", "0", "0.1", "1"])
    right.grid(True, alpha=0.3)
    fig.suptitle(f"{title}\nclosed-loop poles against {key}", fontsize=9)
    save(fig, path)


def _orbit_rate(points: list[dict]) -> float:
    """n [rad/s] of the points' simulations (the orbital rate scales the pole map)."""
    for p in points:
        orbits, steps, step = (p.get("simulate", {}).get(k) for k in ("orbits", "steps",
                                                                      "step_s"))
        if orbits and steps and step:
            return 2.0 * np.pi * orbits / (steps * step)
    return 1.0


def controlled_angles(anomaly: np.ndarray, free: np.ndarray, controlled: np.ndarray,
                      torque: np.ndarray, path: Path, title: str) -> None:
    """Top: the Euler angles (k, 3) [rad] without (thin) and with (thick) the controller
    against the true anomaly [rad]; bottom: the controller's torque (k, 3) [N m]."""
    fig = Figure(figsize=(8, 6.5))
    top, bottom = fig.add_subplot(2, 1, 1), fig.add_subplot(2, 1, 2, sharex=None)
    for k, (name, colour, _) in enumerate(ANGLES):
        top.plot(anomaly[:len(free)], free[:, k], color=colour, linewidth=0.6, alpha=0.6,
                 label=f"{name}, free")
        top.plot(anomaly[:len(controlled)], controlled[:, k], color=colour, linewidth=1.6,
                 label=f"{name}, controlled")
        bottom.plot(anomaly[:len(torque)], torque[:, k], color=colour, linewidth=0.9,
                    label=f"torque about {'xyz'[k]}")
    top.set_ylabel("Euler angle [rad]")
    top.legend(fontsize=7, ncol=3)
    top.grid(True, alpha=0.3)
    bottom.set_ylabel("control torque [N m]")
    bottom.legend(fontsize=7, ncol=3)
    bottom.grid(True, alpha=0.3)
    _anomaly_axis(bottom, anomaly)
    top.set_title(title, fontsize=9)
    save(fig, path)
