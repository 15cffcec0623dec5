"""The report's sweep tables and verdicts: per point what the sweep computed — the named
frequencies of a modes sweep, the equilibrium figures of an equilibrium sweep, the largest and
the thermally induced angles of a simulate sweep (Fig. 17) — and the trends of Figs. 7, 17."""
from __future__ import annotations

from typing import Any, Callable

from orchestrator.results.records import AXES as ANGLES
from orchestrator.results.labels import NAMED, labelled_frequencies
from orchestrator.report.markdown import fmt, table
from orchestrator.results.tables import point_cells

SAME_ORDER = 3.0        # "of the same order": bending1 within this factor of the attitude
EQUILIBRIUM = {"max tension [N]": "max_tension_N", "slack count": "slack_count",
               "max elongation [m]": "max_elongation_m"}
Column = tuple[str, Callable[[int, dict], Any]]     # header, cell of (index, point)


def sweep_table(sweep: dict, induced: dict | None = None) -> list[str]:
    """One row per point: the swept values, then the analysis' columns; a failed point's
    error in the first of them. ``induced``: the report's thermally induced angles of a
    simulate sweep (``induced.analyse``), a column per axis. A failed point shows its error
    alone (a simulation that failed has only part of a run's figures)."""
    columns = _columns(sweep["analysis"], induced)
    rows = []
    for k, point in enumerate(sweep["points"]):
        cells = point_cells(sweep["parameters"], point)
        if "error" in point:
            rows.append(cells + [point["error"].split(":")[0]])
        else:
            rows.append(cells + [cell(k, point) for _, cell in columns])
    return table([*sweep["parameters"], *(header for header, _ in columns)], rows) + [""]


def _columns(analysis: str, induced: dict | None) -> list[Column]:
    if analysis == "modes":
        return [(f"{n} [Hz]", lambda k, p, n=n: labelled_frequencies(
            p["modes"]["undamped"]).get(n)) for n in NAMED]
    if analysis == "equilibrium":
        return [(h, lambda k, p, key=key: p["equilibrium"][key]) for h, key in EQUILIBRIUM.items()]
    columns: list[Column] = [(f"max abs {a} [rad]",
                              lambda k, p, a=a: p["simulate"]["max_abs_rad"][a]) for a in ANGLES]
    columns.append(("max slack count", lambda k, p: p["simulate"]["max_slack_count"]))
    if induced:
        columns += [(f"induced {a} [rad]", lambda k, p, a=a: (induced["points"][k] or {}).get(a))
                    for a in ANGLES]
    return columns


def bending_vs_attitude(sweep: dict) -> str:
    """The ratio of the first bending to the highest attitude frequency over a sweep of the
    tether diameter d [m] (Fig. 7)."""
    ratios = []
    for p in sweep["points"]:
        named = labelled_frequencies(p.get("modes", {}).get("undamped", []))
        attitude = [named[k] for k in ("yaw", "pitch", "roll") if k in named]
        if "bending1" in named and attitude:
            ratios.append((p["value"], named["bending1"] / max(attitude)))
    unstable = [p["value"] for p in sweep["points"] if "error" in p]
    parts = []
    if ratios:
        low = min(ratios, key=lambda r: r[1])
        high = max(ratios, key=lambda r: r[1])
        parts.append(f"bending1 / highest attitude frequency from {low[1]:.3g} "
                     f"(d = {low[0]:.3g} m) to {high[1]:.3g} (d = {high[0]:.3g} m)")
        close = [v for v, r in ratios if r <= SAME_ORDER]
        parts.append(f"within a factor {SAME_ORDER:g} for d ≤ {max(close):.3g} m" if close
                     else f"never within a factor {SAME_ORDER:g}")
    if unstable:
        parts.append("no stable equilibrium at d = " + ", ".join(f"{v:.3g}" for v in unstable)
                     + " m")
    return "; ".join(parts)


def amplitude_trend(sweep: dict, induced: dict | None) -> str:
    """Whether the thermally induced angle [rad] grows with the swept amplitude (Fig. 17):
    the largest over the axes, then the axes that do not grow."""
    pairs = [(p["value"], angles) for p, angles in
             zip(sweep["points"], (induced or {}).get("points", ())) if angles]
    if not pairs:
        return "not computed: no point has induced angles"
    values = [v for v, _ in pairs]
    largest = [max(angles.values()) for _, angles in pairs]
    text = (f"the largest induced angle {_growth(values, largest)}: {fmt(largest[0])} rad at "
            f"{fmt(values[0])} to {fmt(largest[-1])} rad at {fmt(values[-1])} ("
            + ", ".join(f"{a} {fmt(pairs[-1][1][a])}" for a in ANGLES) + " rad)")
    for a in ANGLES:
        series = [angles[a] for _, angles in pairs]
        if _growth(values, series) != "grows":
            text += f"; {a} {_growth(values, series)}"
    return text


def _growth(values: list, series: list[float]) -> str:
    """"grows" if ``series`` never falls along ``values``, else where it first falls."""
    for (v0, s0), (v1, s1) in zip(zip(values, series), zip(values[1:], series[1:])):
        if s1 < s0:
            return (f"does not grow monotonically (falls from {fmt(s0)} rad at {fmt(v0)} to "
                    f"{fmt(s1)} rad at {fmt(v1)})")
    return "grows"
