"""``ssps reproduce``: run every paper scenario and write ``report.md``, the paper's numbers
beside ours with the relative difference and, where the paper is inconsistent, why."""
from __future__ import annotations

import csv
import sys
import traceback
from pathlib import Path
from typing import Any

from orchestrator.engine.cluster import DaskEngine
from orchestrator.report import control as report_control
from orchestrator.report import induced, mesh_dynamics
from orchestrator.report import predictability as report_predictability
from orchestrator.report import sun as report_sun
from orchestrator.report.convergence import convergence_section
from orchestrator.report.markdown import EMPTY, fmt, table
from orchestrator.report.published import PUBLISHED, TABLE1, Published
from orchestrator.report.runlog import RunLog
from orchestrator.report.sweeps import amplitude_trend, bending_vs_attitude, sweep_table
from orchestrator.results.labels import NAMED, labelled_frequencies
from orchestrator.run.folder import run_into
from orchestrator.run.plan import from_scenario
from orchestrator.run.sweep import angle_series, sweep_axis_label
from orchestrator.safety import atomic
from orchestrator.safety.folders import claimed
from orchestrator.scenario.file import Scenario, load
from orchestrator.scenario.schema import RENAMED

PAPER_SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios" / "paper"
TABLE1_SCENARIO = "fig05_modes_leo"     # the paper's nominal configuration
FIGURES = ("deformation", "tension", "modes_undamped", "modes_gyroscopic", "sweep",
           "euler_angles", "slack", "deformation_history", "amplitude_sweep", "predictability")

_TABLE1_OURS = {
    "bus_mass": lambda v: v["bus.mass"], "panel_mass": lambda v: v["panel.mass"],
    "panel_size_x": lambda v: v["panel.nx"] * v["panel.subpanel_size"],
    "panel_size_y": lambda v: v["panel.ny"] * v["panel.subpanel_size"],
    "core_height": lambda v: v["panel.core_height"],
    "skin_thickness": lambda v: v["panel.skin_thickness"],
    "subpanel_size": lambda v: v["panel.subpanel_size"],
    "subpanels": lambda v: (v["panel.nx"], v["panel.ny"]),
    "young_modulus": lambda v: v["panel.young_modulus"],
    "poisson_ratio": lambda v: v["panel.poisson_ratio"],
    "thermal_expansion": lambda v: v["panel.thermal_expansion"],
    "tether_diameter": lambda v: v["tethers.diameter"],
    "tethers": lambda v: (v["panel.nx"] + 1, v["panel.ny"] + 1),
    "tether_vertical_length": lambda v: v["tethers.vertical_length"],
    "tether_young_modulus": lambda v: v["tethers.young_modulus"],
    "damping_ratio_first_mode": lambda v: v["panel.damping_ratio"],
    "leo_altitude": lambda v: v["orbit.altitude"],
}


def reproduce(out_dir: str | Path, overrides: list[str] = ()) -> bool:
    """Run the paper scenarios, then those of the Sun (``report_sun``) and of attitude control
    (``report_control``), each simulation with its twin, then the ensembles
    (``report_predictability``), into ``out_dir/<name>/`` on one LocalCluster, and write
    ``out_dir/report.md``.

    ``overrides`` (``key=value``) apply to every scenario that has the key, e.g.
    ``simulation.orbits=0.1`` for a quick pass over the dynamics. The report ends with the
    wall time of each part, the date and the machine. Returns True when every scenario ran
    without error.
    """
    log = RunLog.start()
    order = list(PUBLISHED)
    paths = sorted(PAPER_SCENARIOS.glob("*.toml"),
                   key=lambda p: (order.index(p.stem) if p.stem in order else len(order), p.stem))
    twin = report_predictability.twin
    scenarios = [load(p, twin(load(p)) + _applicable(p, overrides)) for p in paths]
    sun = [load(p, twin(load(p)) + _applicable(p, overrides))
           for p in report_sun.scenario_paths()]
    control = [load(p, twin(load(p)) + _applicable(p, overrides))
               for p in report_control.scenario_paths()]
    ensembles = [load(p, _applicable(p, overrides))
                 for p in report_predictability.scenario_paths()]
    # one LocalCluster for the twins, the ensembles and the sweeps
    with claimed(Path(out_dir)) as out, DaskEngine():
        summaries = {s.name: log.timed(s.name, _run, s, out) for s in scenarios}
        sun_runs = {s.name: (s, log.timed(s.name, _run, s, out)) for s in sun}
        control_runs = {s.name: (s, log.timed(s.name, _run, s, out)) for s in control}
        ensemble_runs = {s.name: (s, log.timed(s.name, _run, s, out)) for s in ensembles}
        _progress("thermally induced motion (the runs without δT)")
        derived = log.timed("thermally induced motion", _with_induced, scenarios, summaries,
                            out)
        _progress("mesh convergence")
        main_job = next((s for s in scenarios if s.name == mesh_dynamics.MAIN_JOB), None)
        convergence = log.timed("mesh convergence", convergence_section, main_job, out)
        path = out / "report.md"
        predictable = report_predictability.section(
            summaries | {name: summary for name, (_, summary)
                         in (*sun_runs.items(), *control_runs.items())},
            ensemble_runs, out)
        report = (render(scenarios, derived, out)
                  + "\n".join(report_sun.section(sun_runs, summaries, out)
                              + report_control.section(control_runs, out) + predictable
                              + convergence + [""] + log.section()))
        atomic.write_text(path, report + "\n")
    _progress(f"report in {path}")
    return all("error" not in s for s in summaries.values()) and all(
        "error" not in s for _, s in (*sun_runs.values(), *control_runs.values(),
                                      *ensemble_runs.values()))


def _progress(text: str) -> None:
    print(f"ssps reproduce: {text}", file=sys.stderr, flush=True)


def _run(scenario: Scenario, out: Path) -> dict:
    """The scenario's summary, run into ``out/<name>/``; an exception is its ``error``."""
    _progress(scenario.name)
    try:
        with from_scenario(scenario) as plan:
            return run_into(plan, out / scenario.name)
    except Exception as exc:
        traceback.print_exc()
        return {"error": f"{type(exc).__name__}: {exc}"}


def _applicable(path: Path, overrides: list[str]) -> list[str]:
    """The overrides whose key the scenario uses (dynamics keys only for simulations)."""
    keys = load(path).values
    return [o for o in overrides
            if RENAMED.get(key := o.partition("=")[0].strip(), key) in keys]


def _with_induced(scenarios: list[Scenario], summaries: dict[str, dict],
                  out: Path) -> dict[str, dict]:
    """The summaries with the report's ``induced`` entry (``induced.analyse``) where it
    applies; a paper run without δT serves as the run without δT of the others."""
    done = {induced.run_key(s.values): (s.name, out / s.name) for s in scenarios
            if s.kind == "simulate" and not induced.has_thermal_input(s.values)}
    references = induced.References(out, done)
    derived = {}
    for s in scenarios:
        entry = induced.analyse(s, summaries[s.name], out / s.name, references)
        derived[s.name] = summaries[s.name] | ({"induced": entry} if entry else {})
    return derived


def render(scenarios: list[Scenario], summaries: dict[str, dict], out: Path) -> str:
    """The Markdown report of the runs in ``out`` (figures linked relative to it)."""
    lines = ["# Ishimura & Higuchi (2007), reproduced", "",
             "Written by `ssps reproduce`. The paper's numbers are copied in "
             "`orchestrator/report/published.py`. *ours* is the undamped definition K φ = ω² M φ "
             "(the paper's); *with G* keeps the gyroscopic coupling (docs/physics.md). "
             "Relative difference = ours / paper − 1. A numbered note below a table says what "
             "our number is where the paper's words need it, and why a published value cannot, "
             "or need not, be matched. *induced* angles are the difference from the same run "
             "without δT (in `no_delta_T/`, or fig19a for fig19b): every run also carries the "
             "libration that its initial rates excite.", ""]
    lines += _table1(next(s.values for s in scenarios if s.name == TABLE1_SCENARIO))
    for scenario in scenarios:
        lines += _section(scenario, summaries[scenario.name], out)
    return "\n".join(lines) + "\n"


def _table1(inputs: dict[str, Any]) -> list[str]:
    rows = [[k, v, _TABLE1_OURS[k](inputs)] for k, v in TABLE1.items()]
    return ["## Model parameters (Table 1)", ""] + table(["parameter", "paper", "ours"],
                                                          rows) + [""]


def _section(scenario: Scenario, summary: dict, out: Path) -> list[str]:
    lines = [f"## {scenario.name}", "", scenario.description, ""]
    if "error" in summary:
        lines += [f"**Run failed:** {summary['error']}", ""]
    lines += _simulated(summary)
    lines += report_predictability.twin_lines(summary)
    lines += _published_table(PUBLISHED.get(scenario.name, ()), summary, out / scenario.name)
    if "sweep" in summary:
        lines += sweep_table(summary["sweep"], summary.get("induced"))
    for name in FIGURES:
        if (out / scenario.name / f"{name}.png").is_file():
            lines += [f"![{scenario.name} {name}]({scenario.name}/{name}.png)", ""]
    lines += _induced_sweep_figure(scenario, summary, out)
    reference = (summary.get("induced") or {}).get("reference", "")
    figure = f"{reference}/euler_angles.png"
    if reference.startswith(induced.NO_DELTA_T) and (out / figure).is_file():
        lines += [f"![{scenario.name} without δT euler_angles]({figure})", ""]
    return lines


INDUCED_SWEEP = "induced_sweep"    # figure of a simulate sweep's thermally induced angles


def _induced_sweep_figure(scenario: Scenario, summary: dict, out: Path) -> list[str]:
    """The figure of a simulate sweep's thermally induced angles max |θ − θ₀| per point (what
    Fig. 17 plots; ``amplitude_sweep`` has the largest angles, libration included), written
    beside the run's figures; its markdown link, or nothing without induced angles (or
    without the run's folder)."""
    from orchestrator.results import figures_dynamics

    found = (summary.get("induced") or {}).get("points") or []
    sweep = summary.get("sweep", {})
    kept = [p | {"simulate": p["simulate"] | {"max_abs_rad": angles}}
            for p, angles in zip(sweep.get("points", []), found) if angles]
    if not kept or not (out / scenario.name).is_dir():
        return []
    name = f"{scenario.name}/{INDUCED_SWEEP}.png"
    figures_dynamics.angle_sweep(
        angle_series(sweep | {"points": kept}), sweep_axis_label(sweep), out / name,
        f"{scenario.name}: thermally induced angles, θ₀ the same run without δT",
        "max |θ − θ₀| over the run [rad]")
    return [f"![{scenario.name} thermally induced angles]({name})", ""]


def _simulated(summary: dict) -> list[str]:
    """What a simulation (or each point of a simulate sweep) ran: length, step, solver."""
    points = summary.get("sweep", {}).get("points", [])
    s = summary.get("simulate") or next((p["simulate"] for p in points if "simulate" in p), None)
    if not s:
        return []
    solver = f"co-simulation ({s['algorithm']})" if s["solver"] == "cosim" else "monolithic"
    run = (f"{s['orbits']:.4g} orbits, {s['steps']} steps of {s['step_s']:g} s, {solver}, "
           f"{s['wall_time_s']:.1f} s")
    return [f"Simulated per point: {run} (the first point)." if points else
            f"Simulated: {run}{'' if s['complete'] else ', stopped before the end'}.", ""]


def _published_table(published: tuple[Published, ...], summary: dict, folder: Path) -> list[str]:
    """The paper's values beside ours, then the numbered notes. *with G* only where the paper
    prints frequencies, *rel. diff.* only where it prints a number, *note* only with notes."""
    if not published:
        return []
    texts = [note_text(p, summary) for p in published]
    notes = list(dict.fromkeys(t for t in texts if t))
    with_g = any(p.quantity in NAMED for p in published)
    numeric = any(not isinstance(p.value, str) for p in published)
    header = ["quantity", "source", "paper", "ours"] + ["with G"] * with_g \
        + ["rel. diff."] * numeric + ["note"] * bool(notes)
    rows = []
    for p, text in zip(published, texts):
        ours, ours_g = _ours(p.quantity, summary, folder)
        paper = f"{fmt(p.value)} (bound)" if p.bound else fmt(p.value)
        rows.append([p.quantity, p.source, paper, fmt(ours)] + [fmt(ours_g)] * with_g
                    + [_difference(p, ours)] * numeric
                    + [str(notes.index(text) + 1) if text else ""] * bool(notes))
    return table(header, rows) + [""] + [f"{k}. {n}" for k, n in enumerate(notes, 1)] \
        + ([""] if notes else [])


class _Fields(dict):
    """The fields of a note; one the runs did not give reads "not computed"."""

    def __missing__(self, key: str) -> str:
        return "not computed"


def note_text(p: Published, summary: dict) -> str:
    """``p``'s note with its fields (``published``) filled from the report's ``induced``
    entry: ``reference``, ``libration`` (max |θ₀| per axis), ``rate`` (the initial rates, of
    n) and, for a bound [rad], ``bound`` and ``rates_within`` (``induced.rates_within``)."""
    if not p.note:
        return ""
    entry, fields = summary.get("induced") or {}, _Fields()
    if entry.get("reference"):
        fields["reference"] = f"`{entry['reference']}/`"
    libration, fraction = entry.get("libration_rad"), entry.get("rate_fraction")
    if libration:
        fields["libration"] = "max " + ", ".join(f"|{a}| {fmt(v)}" for a, v in
                                                 libration.items()) + " rad"
        fields["rate"] = f"{fraction * 100:.3g} %"
    if p.bound:
        fields["bound"] = fmt(p.value)
        if libration:
            rates = induced.rates_within(p.value, fraction, libration)
            fields["rates_within"] = f"{rates * 100:.2g} % of n ({rates / fraction:.2g} × ours)"
    return p.note.format_map(fields)


def _ours(quantity: str, summary: dict, folder: Path) -> tuple[Any, Any]:
    """(our value, our value with G) of a published quantity; None where not computed."""
    if quantity in NAMED:
        modes = summary.get("modes", {})
        return tuple(labelled_frequencies(modes.get(d, [])).get(quantity)
                     for d in ("undamped", "gyroscopic"))
    if quantity == "slack_pattern":
        return _slack_pattern(folder / "equilibrium_nodes.csv"), None
    if quantity.startswith("max_abs_"):
        angles = summary.get("simulate", {}).get("max_abs_rad", {})
        return angles.get(quantity[len("max_abs_"):-len("_rad")]), None
    if quantity.startswith("induced_"):
        angles = (summary.get("induced") or {}).get("max_abs_rad") or {}
        return angles.get(quantity[len("induced_"):-len("_rad")]), None
    if quantity == "max_slack_count":
        return summary.get("simulate", {}).get("max_slack_count"), None
    if quantity == "amplitude_trend":
        return (amplitude_trend(summary["sweep"], summary.get("induced"))
                if "sweep" in summary else None), None
    if quantity == "bending_vs_attitude":
        return (bending_vs_attitude(summary["sweep"]) if "sweep" in summary else None), None
    return summary.get("equilibrium", {}).get(quantity), None


def _difference(p: Published, ours: Any) -> str:
    if ours is None or isinstance(p.value, str):
        return EMPTY
    if p.bound:
        return "within the bound" if ours <= p.value else "**exceeds the bound**"
    if p.value == 0:
        return "equal" if ours == 0 else f"{ours - p.value:+g}"
    return f"{(ours / p.value - 1) * 100:+.2f} %"


def _slack_pattern(nodes_csv: Path) -> str | None:
    """Where the slack tethers are: counts overall and on the outer ring, extent of the taut."""
    if not nodes_csv.is_file():
        return None
    with nodes_csv.open(encoding="utf-8") as f:
        nodes = list(csv.DictReader(f))
    last_i = max(int(n["i"]) for n in nodes)
    last_j = max(int(n["j"]) for n in nodes)
    ring = [n for n in nodes if int(n["i"]) in (0, last_i) or int(n["j"]) in (0, last_j)]
    taut = [n for n in nodes if n["taut"] == "1"]
    text = (f"{len(nodes) - len(taut)} of {len(nodes)} slack; outer ring: "
            f"{sum(n['taut'] == '0' for n in ring)} of {len(ring)} slack")
    if taut:
        x = max(abs(float(n["x_m"])) for n in taut)
        y = max(abs(float(n["y_m"])) for n in taut)
        text += f"; taut tethers within abs(x) ≤ {x:.0f} m, abs(y) ≤ {y:.0f} m"
    return text
