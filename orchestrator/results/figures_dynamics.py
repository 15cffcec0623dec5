"""PNG figures of the dynamic runs in the paper's style (Section 4.2 and 5.2), drawn on
matplotlib ``Figure`` objects like ``figures`` (Agg renderer, no pyplot state).

euler_angles: Figs. 19, 22; thermal_input: Fig. 16; panel_snapshots: Fig. 18; angle_sweep:
Fig. 17 (against the amplitude, or any swept key, with the slack count); slack_history: slack
tethers and maximum tension over the run; sun_history: skin temperatures, δT and the
radiation torque.
Every function takes plain numpy arrays (true anomaly θ [rad], angles [rad], w [m], δT [K],
tension [N]) and writes one PNG. w is positive toward the bus, as in the paper.
"""
from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
from matplotlib.cm import ScalarMappable
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from components.environment.delta_T_profile import PaperProfile
from orchestrator.results.drawing import log_spaced, save

SNAPSHOT_COLUMNS = 5         # Fig. 18 panels per row
LIMIT_MARGIN = 1.05          # headroom over the largest |angle| when the data exceed the limit
ANOMALY_LABEL = "true anomaly θ [rad]"
AMPLITUDE_LABEL = "normalised amplitude of thermal input [-]"
ANGLES = (("roll", "tab:blue", "o"), ("pitch", "tab:orange", "s"), ("yaw", "tab:green", "^"))


def _anomaly_axis(ax, anomaly: np.ndarray) -> None:
    """The true anomaly [rad] as ``ax``'s horizontal axis, over the run's span (a run stopped at
    its first sample has none: matplotlib's own margins then)."""
    if anomaly.size and anomaly[-1] > anomaly[0]:
        ax.set_xlim(anomaly[0], anomaly[-1])
    ax.set_xlabel(ANOMALY_LABEL)


def symmetric_limit(limit: float, *series: np.ndarray) -> float:
    """Half-height [rad] of the Euler-angle axis: ``limit``, or a little more than the largest
    finite |value| in ``series`` when that exceeds it."""
    values = np.abs(np.concatenate([np.ravel(s) for s in series]))
    largest = float(np.max(values[np.isfinite(values)], initial=0.0))
    return limit if largest <= limit else LIMIT_MARGIN * largest


def euler_angles(anomaly: np.ndarray, roll: np.ndarray, pitch: np.ndarray, yaw: np.ndarray,
                 path: Path, title: str, limit: float = 0.01) -> None:
    """Roll, pitch and yaw [rad] against the true anomaly [rad] (Figs. 19, 22), on ±``limit``
    unless the angles exceed it (then on a symmetric range that holds them)."""
    fig = Figure(figsize=(7, 4.5))
    ax = fig.add_subplot()
    for (name, colour, _), angle in zip(ANGLES, (roll, pitch, yaw)):
        ax.plot(anomaly, angle, color=colour, linewidth=0.9, label=f"{name} angle")
    half = symmetric_limit(limit, roll, pitch, yaw)
    ax.set_ylim(-half, half)
    _anomaly_axis(ax, anomaly)
    ax.set_ylabel("Euler angle [rad]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="upper center", ncol=3)
    ax.set_title(title, fontsize=9)
    save(fig, path)


def thermal_input(anomaly: np.ndarray, delta_T: np.ndarray, path: Path, title: str) -> None:
    """Temperature difference δT = T_top − T_bottom [K] against the true anomaly [rad] (Fig. 16)."""
    fig = Figure(figsize=(7, 4))
    ax = fig.add_subplot()
    ax.plot(anomaly, delta_T, color="tab:red")
    ax.axhline(0.0, color="k", linewidth=0.6)
    _anomaly_axis(ax, anomaly)
    ax.set_ylabel("δT = T_top − T_bottom [K] (top faces the bus)")
    ax.grid(True, alpha=0.3)
    ax.set_title(title, fontsize=9)
    save(fig, path)


def nearest_indices(anomaly: np.ndarray, at) -> np.ndarray:
    """Index of the recorded true anomaly [rad] nearest each requested one (ties: the earlier)."""
    anomaly = np.asarray(anomaly, dtype=float)
    requested = np.asarray(at, dtype=float)
    return np.abs(anomaly[np.newaxis, :] - requested[:, np.newaxis]).argmin(axis=1)


def panel_snapshots(anomaly: np.ndarray, x_nodes: np.ndarray, y_nodes: np.ndarray,
                    w: np.ndarray, path: Path, title: str,
                    at=(0.0, 1.1, 2.2, 3.3, 4.4, 5.5, 6.7, 7.8, 8.9, 10.0)) -> None:
    """Panel deformation w [m] (toward the bus; shape (n_times, nx+1, ny+1), [k, i, j] with
    i along x = roll, j along y = pitch) at the records nearest the true anomalies ``at`` [rad],
    one surface per record on one common w scale and colour map (Fig. 18). The scales are
    drawn once, on the first panel of the last row: ticks are most of the drawing's time (the
    ten 3-D axes with theirs took 3× as long), and every panel shares them."""
    w = np.asarray(w, dtype=float)
    if w.shape != (len(anomaly), len(x_nodes), len(y_nodes)):
        raise ValueError(f"w has shape {w.shape}, expected "
                         f"{(len(anomaly), len(x_nodes), len(y_nodes))} (times, x nodes, y nodes)")
    shown = nearest_indices(anomaly, at)
    low, high = float(w[shown].min()), float(w[shown].max())
    if low == high:                      # a flat panel: give the axis some height
        low, high = low - 1.0, high + 1.0
    norm = Normalize(low, high)
    columns = min(SNAPSHOT_COLUMNS, len(shown))
    rows = -(-len(shown) // columns)
    fig = Figure(figsize=(3.4 * columns, 3.2 * rows))
    fig.subplots_adjust(left=0.01, right=0.97, bottom=0.05, top=0.9, wspace=0.05, hspace=0.1)
    x, y = np.meshgrid(x_nodes, y_nodes, indexing="ij")
    span = max(np.ptp(x_nodes), np.ptp(y_nodes))
    axes = []
    for n, k in enumerate(shown):
        ax = fig.add_subplot(rows, columns, n + 1, projection="3d", facecolor="none")
        ax.plot_surface(x, y, w[k], cmap="viridis", norm=norm, edgecolor="k", linewidth=0.15)
        ax.set_zlim(low, high)
        ax.set_box_aspect((np.ptp(x_nodes), np.ptp(y_nodes), 0.4 * span), zoom=0.85)
        if n == (rows - 1) * columns:
            _panel_scales(ax)
        else:
            ax.set(xticks=[], yticks=[], zticks=[])
        ax.set_title(f"true anomaly θ = {anomaly[k]:.1f} rad", fontsize=8)
        axes.append(ax)
    fig.colorbar(ScalarMappable(norm=norm, cmap="viridis"), ax=axes, shrink=0.6, pad=0.04,
                 label="w [m] (toward the bus)")
    fig.suptitle(title, fontsize=10)
    save(fig, path, tight=False)


def _panel_scales(ax) -> None:
    """The axis labels and ticks of one panel of Fig. 18."""
    ax.set_xlabel("roll: x [m]", fontsize=7, labelpad=2)
    ax.set_ylabel("pitch: y [m]", fontsize=7, labelpad=2)
    ax.set_zlabel("w [m]", fontsize=7, labelpad=-3)
    ax.tick_params(labelsize=5, pad=0)
    ax.zaxis.set_major_locator(MaxNLocator(4))


def angle_sweep(series, xlabel: str, path: Path, title: str,
                ylabel: str = "max |Euler angle| over the run [rad]") -> None:
    """Largest |roll|, |pitch|, |yaw| over the run [rad] (or what ``ylabel`` says, e.g. the
    thermally induced angles) against a swept key: one colour per angle, one line style per
    series (label, x, max_roll, max_pitch, max_yaw, max_slack); below, the largest number of
    slack tethers over the run."""
    fig = Figure(figsize=(7, 6.5))
    ax, slack_ax = fig.subplots(2, 1, sharex=True, height_ratios=(2, 1))
    for (label, x, *peaks, slack), style in zip(series, itertools.cycle(("-", "--", ":", "-."))):
        for (name, colour, marker), peak in zip(ANGLES, peaks):
            ax.plot(x, peak, color=colour, marker=marker, linestyle=style,
                    label=f"{label}: {name}" if label else name)
        slack_ax.plot(x, slack, color="tab:red", marker="o", linestyle=style,
                      label=label or None)
    if log_spaced(np.concatenate([x for _, x, *_ in series])):
        ax.set_xscale("log")
    ax.set_ylim(bottom=0.0)
    ax.set_ylabel(ylabel)
    slack_ax.set_ylim(bottom=0.0)
    slack_ax.yaxis.set_major_locator(MaxNLocator(integer=True))
    slack_ax.set_ylabel("max slack tethers")
    slack_ax.set_xlabel(xlabel)
    for axis in (ax, slack_ax):
        axis.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    if any(label for label, *_ in series):
        slack_ax.legend(fontsize=8)
    ax.set_title(title, fontsize=9)
    save(fig, path)


def slack_history(anomaly: np.ndarray, slack_count: np.ndarray, max_tension: np.ndarray,
                  path: Path, title: str) -> None:
    """Number of slack tethers [count] and the largest tether tension [N] against the true
    anomaly [rad], on two stacked axes sharing θ."""
    fig = Figure(figsize=(7, 5.5))
    top, bottom = fig.subplots(2, 1, sharex=True)
    top.plot(anomaly, slack_count, color="tab:red", drawstyle="steps-post")
    top.set_ylim(bottom=0.0)
    top.yaxis.set_major_locator(MaxNLocator(integer=True))
    top.set_ylabel("slack tethers [count]")
    bottom.plot(anomaly, max_tension, color="tab:blue")
    bottom.set_ylabel("max tension [N]")
    _anomaly_axis(bottom, anomaly)
    for ax in (top, bottom):
        ax.grid(True, alpha=0.3)
    top.set_title(title, fontsize=9)
    save(fig, path)


def sun_history(anomaly: np.ndarray, shadow: np.ndarray | None,
                temperatures: tuple[np.ndarray, np.ndarray] | None,
                radiation_torque: np.ndarray | None, path: Path, title: str) -> None:
    """The Sun's part of a run against the true anomaly [rad], on stacked axes sharing θ: the
    skin temperatures T_top, T_bottom [K] and their difference δT [K] beside the paper's
    assumed Fig. 16 profile (when the run has a thermal model), and the radiation torque
    (3, n) [N m] (when it has the pressure); the Earth's shadow (``shadow`` factor < 1)
    shaded on every axis."""
    rows = ([("temperatures", "skin temperature [K]"), ("delta_T", "δT = T_top − T_bottom [K]")]
            if temperatures is not None else [])
    rows += [("torque", "radiation torque [N m]")] if radiation_torque is not None else []
    fig = Figure(figsize=(7, 2.4 * len(rows) + 0.8))
    axes = np.atleast_1d(fig.subplots(len(rows), 1, sharex=True))
    for ax, (kind, label) in zip(axes, rows):
        if kind == "temperatures":
            ax.plot(anomaly, temperatures[0], color="tab:red", label="top (cells, toward the bus)")
            ax.plot(anomaly, temperatures[1], color="tab:blue", label="bottom")
        elif kind == "delta_T":
            ax.plot(anomaly, temperatures[0] - temperatures[1], color="tab:red",
                    label="this run")
            ax.plot(anomaly, PaperProfile()(anomaly), color="0.4", linestyle="--",
                    label="the paper's assumed profile (Fig. 16)")
        else:
            for axis, (name, colour, _) in zip("xyz", ANGLES):
                ax.plot(anomaly, radiation_torque["xyz".index(axis)], color=colour,
                        label=f"about {axis}_B ({name})")
        if shadow is not None and np.any(shadow < 1.0):
            ax.fill_between(anomaly, 0.0, 1.0, where=shadow < 1.0, color="0.85",
                            transform=ax.get_xaxis_transform(), label="Earth's shadow")
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    _anomaly_axis(axes[-1], anomaly)
    axes[0].set_title(title, fontsize=9)
    save(fig, path)
