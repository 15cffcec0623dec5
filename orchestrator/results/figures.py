"""PNG figures in the paper's style, drawn on matplotlib ``Figure`` objects (Agg renderer, no
pyplot state, so no display and nothing global).

deformation: Fig. 3 (w over the panel); tension_map: Fig. 4 (bars of tension normalised by the
maximum); mode_shapes: Figs. 5, 6, 8, 9, 12, 15; sweep: Fig. 7 (frequencies against a swept key).
The vertical axis is always "toward the bus" (−z), the sign of the paper's w.
"""
from __future__ import annotations

import itertools
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from mpl_toolkits.mplot3d.art3d import Line3DCollection

from components.frames import dcm_BO
from orchestrator.results.drawing import log_spaced, save
from orchestrator.results.labels import NAMED, labelled_frequencies
from orchestrator.scenario.schema import schema
from orchestrator.results.tables import point_cells, sweep_series

MODE_PANELS = 6              # mode shapes drawn per figure (the paper shows five)
MODE_AMPLITUDE = 0.2         # largest mode displacement drawn, as a fraction of the half-diagonal


def deformation(eq, path: Path, title: str) -> None:
    """Equilibrium w [m] over the panel as a surface (Fig. 3)."""
    fig = Figure(figsize=(7, 5.5))
    ax = fig.add_subplot(projection="3d")
    x, y = np.meshgrid(eq.x_nodes, eq.y_nodes, indexing="ij")
    surface = ax.plot_surface(x, y, eq.w_grid, cmap="viridis", edgecolor="k", linewidth=0.3)
    fig.colorbar(surface, ax=ax, shrink=0.6, pad=0.12, label="w [m] (toward the bus)")
    _axes_labels(ax, "w [m]")
    ax.set_title(f"{title}\nw from {eq.w_grid.min():.3g} to {eq.w_grid.max():.3g} m", fontsize=9)
    save(fig, path)


def tension_map(eq, path: Path, title: str) -> None:
    """Tether tension normalised by its maximum, as vertical bars at the nodes (Fig. 4).

    The bars point toward the bus; the tethers' tilt from the vertical (at most 10° for the
    paper's geometry) is not drawn. Slack tethers are red crosses.
    """
    fig = Figure(figsize=(7, 5.5))
    ax = fig.add_subplot(projection="3d")
    x, y = np.meshgrid(eq.x_nodes, eq.y_nodes, indexing="ij")
    t_max = float(np.max(eq.tension_grid))
    height = eq.tension_grid / t_max if t_max > 0 else np.zeros_like(eq.tension_grid)
    taut = np.asarray(eq.taut, dtype=bool)
    bars = [[(a, b, 0.0), (a, b, h)] for a, b, h in zip(x[taut], y[taut], height[taut])]
    ax.add_collection3d(Line3DCollection(bars, colors="tab:blue", linewidths=2))
    ax.scatter(x[~taut], y[~taut], np.zeros(np.count_nonzero(~taut)), c="tab:red", marker="x",
               label=f"slack ({np.count_nonzero(~taut)})")
    ax.set_zlim(0.0, 1.05)
    ax.set_xlim(x.min(), x.max())
    ax.set_ylim(y.min(), y.max())
    _axes_labels(ax, "normalised tension")
    if not taut.all():
        ax.legend(loc="upper left", fontsize=8)
    ax.set_title(f"{title}\nmax tension {t_max:.3g} N", fontsize=9)
    save(fig, path)


def mode_shapes(modes: list, eq, path: Path, title: str) -> None:
    """The lowest modes (Fig. 5): the panel, bent by the mode's w and turned by its attitude
    angles about the mass centre, one scale for both, over the undeformed outline (dashed)."""
    shown = modes[:MODE_PANELS]
    columns = min(3, len(shown))
    rows = -(-len(shown) // columns)
    fig = Figure(figsize=(4.2 * columns, 3.8 * rows))
    x, y = np.meshgrid(eq.x_nodes, eq.y_nodes, indexing="ij")
    half_diagonal = float(np.hypot(np.ptp(eq.x_nodes), np.ptp(eq.y_nodes))) / 2
    for k, mode in enumerate(shown):
        ax = fig.add_subplot(rows, columns, k + 1, projection="3d")
        px, py, pz = _mode_surface(mode, x, y, half_diagonal)
        ax.plot_surface(px, py, pz, cmap="coolwarm", edgecolor="k", linewidth=0.2, alpha=0.9)
        outline_x = [x.min(), x.max(), x.max(), x.min(), x.min()]
        outline_y = [y.min(), y.min(), y.max(), y.max(), y.min()]
        ax.plot(outline_x, outline_y, np.zeros(5), "k--", linewidth=0.8)
        ax.set_zlim(-half_diagonal * 0.4, half_diagonal * 0.4)
        ax.set_box_aspect((np.ptp(eq.x_nodes), np.ptp(eq.y_nodes), half_diagonal * 0.8))
        ax.set_title(f"{k + 1}. {mode.label}: {mode.frequency_Hz:.3e} Hz", fontsize=9)
        ax.set_xticklabels([])
        ax.set_yticklabels([])
        ax.set_zticklabels([])
    fig.suptitle(title, fontsize=10)
    save(fig, path)


def _mode_surface(mode, x: np.ndarray, y: np.ndarray, half_diagonal: float):
    """Node positions of the drawn mode: (x, y, toward-bus) [m] in the orbital frame."""
    angles = np.asarray(mode.attitude, dtype=float)
    w = np.asarray(mode.w_grid, dtype=float)
    size = max(float(np.max(np.abs(angles))) * half_diagonal, float(np.max(np.abs(w))))
    scale = MODE_AMPLITUDE * half_diagonal / size if size > 0 else 0.0
    body = np.stack([x, y, -scale * w])                  # B components; w is along −z
    orbital = np.einsum("ji,j...->i...", dcm_BO(scale * angles), body)
    return orbital[0], orbital[1], -orbital[2]


def sweep(summary: dict[str, Any], path: Path, title: str) -> None:
    """Frequencies of the undamped definition against the (first) swept key (Fig. 7), or, for
    an equilibrium sweep, the maximum tension, one colour per value of the other keys of a
    grid; points without a stable equilibrium are dotted lines."""
    fig = Figure(figsize=(7, 5))
    ax = fig.add_subplot()
    keys = summary["parameters"]
    for (group, members), colour in zip(sweep_series(summary), _colours()):
        points = [p for p in members if "error" not in p]
        values = np.array([point_cells(keys, p)[0] for p in points], dtype=float)
        prefix = f"{group}: " if group else ""
        if summary["analysis"] == "modes":
            named = [labelled_frequencies(p["modes"]["undamped"]) for p in points]
            for name, marker in zip(NAMED, "v^os+"):
                found = [(v, n[name]) for v, n in zip(values, named) if name in n]
                if found:
                    ax.plot(*zip(*found), marker=marker, label=prefix + name,
                            color=colour if group else None)
        else:
            ax.plot(values, [p["equilibrium"]["max_tension_N"] for p in points], "o-",
                    color=colour, label=group or None)
        failed = [point_cells(keys, p)[0] for p in members
                  if p.get("error", "").startswith("no stable equilibrium")]
        for x in failed:
            ax.axvline(x, color=colour if group else "0.6", linestyle=":", linewidth=2)
        if failed:
            ax.plot([], [], color=colour if group else "0.6", linestyle=":", linewidth=2,
                    label=prefix + "no stable equilibrium")
    if summary["analysis"] == "modes":
        ax.set_ylabel("natural frequency [Hz] (undamped definition)")
        ax.set_yscale("log")
    else:
        ax.set_ylabel("max tension [N]")
    if log_spaced([point_cells(keys, p)[0] for p in summary["points"]]):
        ax.set_xscale("log")
    unit = schema()[keys[0]].unit
    ax.set_xlabel(f"{keys[0]} [{unit}]" if unit else keys[0])
    ax.grid(True, which="both", alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8)
    ax.set_title(title, fontsize=9)
    save(fig, path)


def _colours():
    """An endless cycle of distinct line colours (one per grid group)."""
    return itertools.cycle(f"C{k}" for k in range(10))


def _axes_labels(ax, vertical: str) -> None:
    ax.set_xlabel("roll: x [m]")
    ax.set_ylabel("pitch: y [m]")
    ax.set_zlabel(vertical, labelpad=8)
