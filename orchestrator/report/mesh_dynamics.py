"""Mesh convergence of the dynamics: fig19b (10 LEO orbits under the Fig. 16 δT) with each
sub-panel split into e = 2 × 2 plate elements beside the main job's e = 1, compared over the
predictable window only (``WHY``)."""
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
WINDOW_ORBITS = 4.0      # roll and yaw: orbits 0–4, within the horizons of 6.8 and 7.5 orbits
PITCH_ORBIT = 2          # fig19b's largest pitch falls in its 2nd orbit (θ ≈ 7 rad)
FRACTION = 0.1           # a difference above 10 % of the amplitude: no longer the mesh's
WHY = ("Why over a window: fig19b's roll and yaw are sensitive. Two runs whose inputs differ "
       "in the 7th digit part by about 6.8 (roll) and 7.5 (yaw) orbits — their spread grows "
       "about tenfold per orbit (docs/predictability.md) — and a finer mesh is such a change "
       "from the first step: it lowers the first bending frequencies by 0.7 % (the table "
       "above). Beyond the horizon the difference of the two meshes is the amplified "
       "difference of any two nearby runs, whatever the mesh; within it, it is the mesh's. "
       "So the pitch is compared at its maximum, reached in orbit 2, and roll and yaw over "
       f"orbits 0–{WINDOW_ORBITS:g}; the last column says when the two runs part by more than "
       f"{FRACTION:.0%} of the amplitude.")


def refined(scenario: Scenario, e: int = REFINED_E) -> Scenario:
    """The same run with e × e plate elements per sub-panel, named ``<name>_e<e>``."""
    return Scenario(scenario.path, scenario.values | {
        "panel.elements_per_subpanel": e, "scenario.name": f"{scenario.name}_e{e}",
        "scenario.description": f"{scenario.description} — {e} × {e} elements per sub-panel"})


def window_comparison(coarse: History, fine: History, period: float,
                      window_orbits: float = WINDOW_ORBITS) -> dict[str, dict]:
    """Per angle, the coarse and the fine mesh over their common times up to
    ``window_orbits`` × ``period`` [s] (the pitch over its orbit ``PITCH_ORBIT``): each run's
    max |θ| [rad] there (``coarse``, ``fine``), their relative ``change``, the largest
    |θ_fine − θ_coarse| relative to the coarse run's max |θ| over the window
    (``difference``), and ``apart_orbits``, the first time [orbits] over the whole run when
    that difference exceeds ``FRACTION`` of the amplitude (None: never)."""
    n = min(len(coarse.times), len(fine.times))
    if not np.allclose(coarse.times[:n], fine.times[:n], rtol=1e-9, atol=0.0):
        raise ValueError("the two runs do not sample the same times")
    orbit = coarse.times[:n] / period
    delta = np.abs(fine.angles[:n] - coarse.angles[:n])
    out = {}
    for k, axis in enumerate(AXES):
        span = ((orbit >= PITCH_ORBIT - 1) & (orbit <= PITCH_ORBIT) if axis == "pitch"
                else orbit <= window_orbits)
        if not span.any():                          # a run shorter than the pitch's orbit
            span = orbit <= window_orbits
        peak = float(np.max(np.abs(coarse.angles[:n][span, k])))
        fine_peak = float(np.max(np.abs(fine.angles[:n][span, k])))
        apart = np.flatnonzero(delta[:, k] > FRACTION * peak)
        out[axis] = {"coarse": peak, "fine": fine_peak, "change": fine_peak / peak - 1.0,
                     "difference": float(np.max(delta[span, k])) / peak,
                     "apart_orbits": float(orbit[apart[0]]) if apart.size else None,
                     "window": (float(orbit[span][0]), float(orbit[span][-1]))}
    return out


def render(comparison: dict[str, dict], e: int = REFINED_E) -> list[str]:
    """The Markdown table of ``window_comparison`` (no '|' in a cell: Markdown splits there)."""
    rows = [[axis, f"{c['window'][0]:.2g}–{c['window'][1]:.3g}", c["coarse"], c["fine"],
             f"{c['change']:+.2e}", f"{c['difference']:.2e}",
             EMPTY if c["apart_orbits"] is None else f"{c['apart_orbits']:.2f}"]
            for axis, c in comparison.items()]
    return table(["angle", "orbits", "e = 1: largest angle [rad]",
                  f"e = {e}: largest angle [rad]", "change",
                  "largest difference / largest angle",
                  f"difference > {FRACTION:.0%} of the largest angle from orbit"], rows)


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
