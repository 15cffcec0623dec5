"""The figures of predictability (docs/predictability.md), on matplotlib ``Figure`` objects
(Agg, no pyplot state): an ensemble's — per Euler angle its envelope over the members against
the orbits and its spread on a log axis with the threshold f A, the growth window and the
horizon — and a step convergence's, the errors against the step on log–log axes."""
from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from orchestrator.results.drawing import save
from orchestrator.results.figures_dynamics import ANGLES
from orchestrator.results.predictability import Envelope


def ensemble(orbits: np.ndarray, env: Envelope, entry: dict[str, Any], path: Path,
             title: str) -> None:
    """``orbits`` (n,) the times in orbits, ``env`` the envelope [rad] (n, 3), ``entry`` the
    summary's ``ensemble`` (its ``angles``: threshold, window, horizon, exponent)."""
    fig = Figure(figsize=(10, 8))
    # fixed margins: the constrained layout took half of the figure's 1.0 s (its log axes'
    # ticks measured twice), and an ensemble's run waits for this figure last
    fig.subplots_adjust(left=0.09, right=0.985, bottom=0.065, top=0.905, hspace=0.3,
                        wspace=0.22)
    axes = fig.subplots(3, 2, sharex=True)
    for k, ((name, colour, _), (left, right)) in enumerate(zip(ANGLES, axes)):
        a = entry["angles"][name]
        left.fill_between(orbits, env.minimum[:, k], env.maximum[:, k], color=colour,
                          alpha=0.35, linewidth=0, label="min–max of the members")
        left.plot(orbits, env.median[:, k], color=colour, linewidth=0.7, label="median")
        left.set_ylabel(f"{name} [rad]")
        left.grid(True, alpha=0.3)
        spread = env.spread[:, k]
        shown = spread > 0
        if not shown.any():             # no spread at all: a decade about the threshold
            threshold = a["threshold_rad"]
            right.set_yscale("log")
            right.set_ylim(*((threshold / 10, threshold * 10) if threshold > 0
                             else (1e-12, 1.0)))
        right.semilogy(orbits[shown], spread[shown], color=colour, linewidth=0.7)
        right.axhline(a["threshold_rad"], color="k", linestyle="--", linewidth=0.8,
                      label=f"{entry['fraction']:g} × amplitude")
        if a["window_orbits"] is not None:
            right.axvspan(*a["window_orbits"], color="0.85", label="growth window")
        if a["horizon_orbits"] is not None:
            right.axvline(a["horizon_orbits"], color="tab:red", linewidth=1.0,
                          label=f"horizon {a['horizon_orbits']:.2f} orbits")
        right.set_ylabel(f"{name} spread [rad]")
        right.set_title(_growth_label(a), fontsize=8)
        right.grid(True, alpha=0.3)
        right.legend(fontsize=7, loc="lower right")
    axes[0][0].legend(fontsize=7, loc="upper left")
    for ax in axes[-1]:
        ax.set_xlabel("orbits")
    fig.suptitle(f"{title}\n{entry['finished']} members (seed {entry['seed']}); spread = "
                 "max − min over the members", fontsize=9)
    save(fig, path, tight=False)


def _growth_label(angle: dict[str, Any]) -> str:
    """'exponent 2.49 ± 0.24 per orbit' (or that no exponent could be fitted)."""
    rate, error = angle["exponent_per_orbit"], angle["exponent_error_per_orbit"]
    if rate is None:
        return "no growth window"
    return f"exponent {rate:.2f}" + (f" ± {error:.2f}" if error is not None else "") + \
        " per orbit"



def convergence(entry: dict[str, Any], path: Path, title: str) -> None:
    """Log–log against the step [s]: each angle's estimated history error [rad] over the
    window (left) and the energy residual [1] (right), with slopes 1 and 2 through the
    finest point."""
    steps = np.array(entry["steps_s"])
    fig = Figure(figsize=(10, 4.2), layout="constrained")
    left, right = fig.subplots(1, 2)
    for name, colour, marker in ANGLES:
        errors = np.array(entry["angles"][name]["history"]["errors"])
        shown = errors > 0                  # an exact history has no error to draw
        left.loglog(steps[shown], errors[shown], color=colour, marker=marker, label=name)
    _slopes(left, steps, [entry["angles"][a]["history"]["errors"][-1] for a, _, _ in ANGLES])
    left.set_ylabel(f"estimated error over {entry['window_orbits']:.2f} orbits [rad]")
    energy = entry.get("energy_residual")
    if energy:
        right.loglog(steps, energy["values"], color="k", marker="o", label="energy residual")
        _slopes(right, steps, [energy["values"][-1]])
    right.set_ylabel("energy residual |ΔE − W + D| / scale [1]")
    for ax in (left, right):
        ax.set_xticks(steps, [f"{h:g}" for h in steps])
        ax.minorticks_off()
        ax.set_xlabel("step h [s]")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(f"{title}\nstep convergence within the predictable window", fontsize=9)
    save(fig, path)


def _slopes(ax, steps: np.ndarray, finest: list[float]) -> None:
    """Dotted lines of slope 1 and 2 through the largest of the ``finest`` values."""
    anchor = max(f for f in finest if f > 0) if any(f > 0 for f in finest) else None
    if anchor is None:
        return
    for order, style in ((1, ":"), (2, "--")):
        ax.loglog(steps, anchor * (steps / steps[-1]) ** order, color="0.5", linestyle=style,
                  linewidth=0.8, label=f"∝ h^{order}")
