"""Mesh convergence of the dynamics: fig19b (10 LEO orbits under the Fig. 16 δT) with each
sub-panel split into e = 2 × 2 plate elements beside the main job's e = 1, compared over the
first orbits only, until the two runs part (``WHY``)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from orchestrator.report.markdown import EMPTY, table
from orchestrator.results.histories import History, read_timeseries
from orchestrator.results.records import AXES
from orchestrator.run.folder import run_into
from orchestrator.run.plan import from_scenario
from orchestrator.scenario.file import Scenario

MAIN_JOB = "fig19b_dynamics_leo_thermal"
REFINED_E = 2
FRACTION = 0.1           # runs part when they differ by 10 % of the largest angle
# per angle, the windows compared [orbits]: the first orbit, where both meshes are
# predictable, then the pitch's maximum (fig19b's falls in orbit 2, θ ≈ 7 rad) and roll and
# yaw over orbits 0–4
WINDOWS = {"roll": ((0.0, 1.0), (0.0, 4.0)), "pitch": ((0.0, 1.0), (1.0, 2.0)),
           "yaw": ((0.0, 1.0), (0.0, 4.0))}
WHY = ("fig19b's motion is sensitive: a perturbation grows about tenfold per orbit (two runs "
       "whose inputs differ in the 7th digit part by 10 % of the amplitude after 6.8 orbits in "
       "roll and 7.5 in yaw). A finer mesh is a perturbation from the first step, and a large "
       "one — it lowers the first bending frequencies by 0.7 % (the table above) — so the two "
       "meshes compare only until they part: the largest angles over the first orbit, the "
       "pitch's maximum (reached in orbit 2), roll and yaw over orbits 0–4, and in the last "
       f"column the time at which the two histories first differ by more than {FRACTION:.0%} "
       "of the angle's largest value over the first orbit. Before it the difference is the mesh's discretisation error; "
       "after it, that error amplified by the sensitivity, as any input's last digits are "
       "after about 7 orbits.")


def refined(scenario: Scenario, e: int = REFINED_E) -> Scenario:
    """The same run with e × e plate elements per sub-panel, named ``<name>_e<e>``, alone
    (without the main job's twin: the comparison is of the two runs)."""
    return Scenario(scenario.path, scenario.values | {
        "panel.elements_per_subpanel": e, "scenario.name": f"{scenario.name}_e{e}",
        "ensemble.members": 1,
        "scenario.description": f"{scenario.description} — {e} × {e} elements per sub-panel"})


def window_comparison(coarse: History, fine: History, period: float) -> list[dict]:
    """The coarse and the fine mesh over their common times, per angle and window of
    ``WINDOWS`` (orbits of ``period`` [s], cut to the runs' length, once): each run's largest
    |θ| [rad] there (``coarse``, ``fine``), their relative ``change``, the largest
    |θ_fine − θ_coarse| relative to the coarse run's largest |θ| there (``difference``), and
    ``apart``, the first time [orbits] of the whole run when the two differ by more than
    ``FRACTION`` of the coarse run's largest |θ| over the first orbit (None: never)."""
    n = min(len(coarse.times), len(fine.times))
    if not np.allclose(coarse.times[:n], fine.times[:n], rtol=1e-9, atol=0.0):
        raise ValueError("the two runs do not sample the same times")
    orbit, a, b = coarse.times[:n] / period, coarse.angles[:n], fine.angles[:n]
    delta, rows = np.abs(b - a), []
    for k, axis in enumerate(AXES):
        first = np.max(np.abs(a[orbit <= 1.0, k]))
        parted = np.flatnonzero(delta[:, k] > FRACTION * first)
        for low, high in WINDOWS[axis]:
            span = (orbit >= low) & (orbit <= high)
            window = (float(orbit[span][0]), float(orbit[span][-1])) if span.any() else None
            if window is None or rows and (rows[-1]["axis"], rows[-1]["window"]) == (
                    axis, window):                   # the run ends before the window
                continue
            peak, fine_peak = np.max(np.abs(a[span, k])), np.max(np.abs(b[span, k]))
            rows.append({"axis": axis, "window": window,
                         "coarse": float(peak), "fine": float(fine_peak),
                         "change": float(fine_peak / peak - 1.0),
                         "difference": float(np.max(delta[span, k]) / peak),
                         "apart": float(orbit[parted[0]]) if parted.size else None})
    return rows


def render(rows: list[dict], e: int = REFINED_E) -> list[str]:
    """The Markdown table of ``window_comparison`` (no '|' in a cell: Markdown splits there)."""
    cells = [[r["axis"], f"{r['window'][0]:.2g}–{r['window'][1]:.3g}", r["coarse"], r["fine"],
              f"{r['change']:+.2e}", f"{r['difference']:.2e}",
              EMPTY if r["apart"] is None else f"{r['apart']:.2f}"] for r in rows]
    return table(["angle", "orbits", "e = 1: largest angle [rad]",
                  f"e = {e}: largest angle [rad]", "change",
                  "largest difference / largest angle",
                  f"the runs part ({FRACTION:.0%}) at orbit"], cells)


def section(main_job: Scenario, out: Path) -> list[str]:
    """The report's lines: the main job's run in ``out/<name>/`` (already run) beside the
    refined one, run here into ``out/<name>_e2/``."""
    fine = refined(main_job)
    lines = [f"### Dynamics: {MAIN_JOB} at e = 1 and e = {REFINED_E}", "", WHY, ""]
    try:
        with from_scenario(fine) as plan:
            summary = run_into(plan, out / fine.name)
        if "error" in summary:
            raise RuntimeError(f"the e = {REFINED_E} run: {summary['error']}")
        comparison = window_comparison(
            read_timeseries(out / main_job.name / "timeseries.csv"),
            read_timeseries(out / fine.name / "timeseries.csv"),
            2.0 * np.pi / summary["orbit"]["rate_rad_s"])
    except Exception as exc:          # the report still gets written
        return lines + [f"**Failed:** {type(exc).__name__}: {exc}", ""]
    s = summary["simulate"]
    return lines + render(comparison) + [
        "", f"The e = {REFINED_E} run: {s['orbits']:.4g} orbits, {s['steps']} steps, "
        f"{s['wall_time_s']:.1f} s; its figures are in `{fine.name}/`.", ""]
