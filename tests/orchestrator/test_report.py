"""The reproduction report from given summaries: the paper's value beside ours, the relative
difference, the reason where the paper is inconsistent, and tables with nothing empty.

The synthetic summaries carry the figures of a full ``ssps reproduce`` (2026-12-16) rounded,
so the report they give has the same verdicts: Fig. 22's largest yaw, the libration from the
initial rates, exceeds the bound and its thermally induced part does not."""
import re

import pytest

from orchestrator.results.labels import NAMED
from orchestrator.report.markdown import EMPTY, table
from orchestrator.report.published import GEO_TENSION, PUBLISHED
from orchestrator.report.reproduce import PAPER_SCENARIOS, render
from orchestrator.scenario.file import load

LIBRATION = {"roll": 6.57e-4, "pitch": 6.96e-4, "yaw": 3.956e-3}     # fig19a [rad]
AMPLITUDES = [0.1, 0.4, 0.7, 1.0]


def mode(frequency_Hz, label):
    return {"frequency_Hz": frequency_Hz, "label": label,
            "shares": {"roll": 0.0, "pitch": 0.0, "yaw": 0.0, "panel": 0.0}}


def modes(scale=1.001):
    """Every named mode, and a third bending mode (the paper names two)."""
    f = dict(zip(NAMED, (0.46e-4, 2.53e-4, 3.00e-4, 61.67e-4, 62.12e-4)))
    undamped = [mode(f[n] * scale, n.rstrip("12")) for n in NAMED] + [mode(7e-3, "bending")]
    return {"undamped": undamped, "gyroscopic": undamped}


def equilibrium(**figures):
    return {"max_tension_N": 34.9, "total_tether_force_N": 6820.0, "max_elongation_m": 0.47,
            "slack_count": 0, "w_min_m": -0.47, "w_max_m": 0.0} | figures


def simulate(max_abs, slack=0, solver="cosim"):
    return {"max_abs_rad": dict(zip(("roll", "pitch", "yaw"), max_abs)), "orbits": 10.00004,
            "steps": 11356, "step_s": 5.0, "algorithm": "iterative" if solver == "cosim" else None,
            "solver": solver, "wall_time_s": 9.8, "max_slack_count": slack, "complete": True}


def induced_entry(reference, angles=None, **more):
    entry = {"reference": reference, "libration_rad": LIBRATION, "rate_fraction": 1e-3}
    if angles:
        entry["max_abs_rad"] = dict(zip(("roll", "pitch", "yaw"), angles))
    return entry | more


def sweep(parameter, values, analysis, points):
    return {"parameters": [parameter], "parameter": parameter, "values": values,
            "analysis": analysis, "points": points, "complete": True}


def full_summaries():
    """A summary per paper scenario, shaped like a full run's (figures rounded)."""
    diameters = [1e-4, 2.8e-3, 1e-2]
    fig07 = [{"value": 1e-4, "error": "no stable equilibrium: weak tethers"}] + [
        {"value": d, "equilibrium": equilibrium(), "modes": modes()} for d in diameters[1:]]
    fig17_points = [{"value": a, "simulate": simulate((6.6e-4, 7e-4 + 8e-3 * a ** 3, 3.9e-3),
                                                      int(60 + 160 * a), "monolithic")}
                    for a in AMPLITUDES]
    fig17_induced = [dict(zip(("roll", "pitch", "yaw"), (1e-5 * a, 1e-2 * a ** 2, 8e-3 * a ** 3)))
                     for a in AMPLITUDES]
    return {
        "fig05_modes_leo": {"equilibrium": equilibrium(), "modes": modes()},
        "fig06_modes_geo": {"equilibrium": equilibrium(max_elongation_m=2.05e-3), "modes": modes()},
        "fig07_diameter_sweep_leo": {"sweep": sweep("tethers.diameter", diameters, "modes", fig07)},
        "fig07_diameter_sweep_geo": {"sweep": sweep("tethers.diameter", diameters[1:], "modes",
                                                    fig07[1:])},
        "fig08_modes_leo_thin": {"equilibrium": equilibrium(), "modes": modes()},
        "fig09_modes_geo_thin": {"equilibrium": equilibrium(), "modes": modes()},
        "fig12_modes_leo_thermal": {"equilibrium": equilibrium(max_tension_N=176.2,
                                                               slack_count=162),
                                    "modes": modes(0.9)},
        "fig15_modes_geo_thermal": {"equilibrium": equilibrium(max_tension_N=4.05,
                                                               slack_count=228),
                                    "modes": modes()},
        "fig21_modes_leo_pinned_thermal": {"equilibrium": equilibrium(), "modes": modes()},
        "fig19a_dynamics_leo": {"simulate": simulate(LIBRATION.values()),
                                "induced": induced_entry("fig19a_dynamics_leo")},
        "fig19b_dynamics_leo_thermal": {
            "simulate": simulate((2.1e-3, 9.25e-3, 4.75e-3), 222),
            "induced": induced_entry("fig19a_dynamics_leo", (1.9e-3, 9.7e-3, 7.9e-3))},
        "fig22_dynamics_leo_pinned_thermal": {
            "simulate": simulate((6.57e-4, 1.28e-3, 3.955e-3)),
            "induced": induced_entry("no_delta_T/fig22_no_delta_T", (1e-6, 6.3e-4, 2e-6))},
        "fig17_amplitude_sweep_leo": {
            "sweep": sweep("delta_T.amplitude", AMPLITUDES, "simulate", fig17_points),
            "induced": induced_entry("no_delta_T/fig17_no_delta_T", points=fig17_induced)},
    }


@pytest.fixture(scope="module")
def paper():
    return [load(p) for p in sorted(PAPER_SCENARIOS.glob("*.toml"))]


@pytest.fixture(scope="module")
def full_report(paper, tmp_path_factory):
    return render(paper, full_summaries(), tmp_path_factory.mktemp("report"))


@pytest.fixture
def scenarios():
    return [load(PAPER_SCENARIOS / f"{name}.toml")
            for name in ("fig05_modes_leo", "fig15_modes_geo_thermal")]


def section(report, name):
    return report.split(f"## {name}\n")[1].split("\n## ")[0]


def table_row(report, quantity, name):
    return next(line for line in section(report, name).splitlines()
                if line.startswith(f"| {quantity} |"))


def cells(line):
    """A table row's cells, split as Markdown does: at every '|' but an escaped one."""
    return [c.strip().replace("\\|", "|")
            for c in re.split(r"(?<!\\)\|", line.strip()[1:-1])]


def test_a_bar_in_a_cell_keeps_the_columns():
    """The control section's header "|s| [n]" split into three cells and emptied the columns
    after it; a '|' in a cell is escaped and read back whole."""
    header, rule, row = table(["bandwidth", "|s| [n]", "ζ"], [["1", "a|b", "0.5"]])
    assert rule.count("|") == 4
    assert cells(header) == ["bandwidth", "|s| [n]", "ζ"] and cells(row) == ["1", "a|b", "0.5"]


def tables(report):
    """(section title, header cells, rows of cells) of every Markdown table."""
    found, title, block = [], "", []
    for line in report.splitlines() + [""]:
        if line.startswith("|"):
            block.append(cells(line))
            continue
        if block:
            found.append((title, block[0], block[2:]))
            block = []
        if line.startswith("## "):
            title = line[3:]
    return found


def notes(text):
    """{number: note} of a section's numbered notes."""
    return {int(line.split(".")[0]): line.partition(". ")[2] for line in text.splitlines()
            if line[:1].isdigit() and ". " in line}


def assert_no_empty_column(report):
    found = tables(report)
    assert len(found) >= 15, "a table per section, and the sweep tables"
    for title, header, rows in found:
        for k, name in enumerate(header):
            filled = [r[k] for r in rows if k < len(r) and r[k] not in ("", EMPTY)]
            assert filled, f"{title}: column {name!r} is empty in every row"


def exceeded_bounds(report):
    """(section, row cells, its note) of every row that says "exceeds the bound"; each row
    must point to a note of its section."""
    found = []
    for name in PUBLISHED:
        text = section(report, name)
        for line in text.splitlines():
            if "exceeds the bound" in line:
                number = cells(line)[-1]
                assert number.isdigit(), f"{name}: no note for {line}"
                found.append((name, cells(line), notes(text)[int(number)]))
    return found


def test_no_table_has_an_empty_column(full_report):
    assert_no_empty_column(full_report)


def test_every_exceeded_bound_is_explained(full_report):
    """Each "exceeds the bound" row points to a note; Fig. 22's largest yaw exceeds ±0.002 rad
    and its note names the libration, its size and the rates that would keep it within."""
    exceeded = exceeded_bounds(full_report)
    assert [(name, row[0]) for name, row, _ in exceeded] == [
        ("fig22_dynamics_leo_pinned_thermal", "max_abs_yaw_rad")]
    explanation = exceeded[0][2]
    assert "libration" in explanation and "|yaw| 0.003956 rad" in explanation, explanation
    # 1e-3 of n × 0.002 rad / 0.003956 rad = 5.06e-4 of n
    assert "rates up to 0.051 % of n (0.51 × ours)" in explanation, explanation


def test_bounds_on_induced_motion_are_checked_on_the_induced_angle(full_report):
    name = "fig22_dynamics_leo_pinned_thermal"
    row = cells(table_row(full_report, "induced_yaw_rad", name))
    assert row[2:5] == ["0.002 (bound)", "2e-06", "within the bound"], row
    explanation = notes(section(full_report, name))[int(row[-1])]
    assert "θ₀ the same run without δT (`no_delta_T/fig22_no_delta_T/`)" in explanation


def test_fig17_shows_what_was_simulated_and_reads_the_trend_on_the_induced_angle(full_report):
    text = section(full_report, "fig17_amplitude_sweep_leo")
    title, header, rows = next(t for t in tables(full_report)
                               if t[0] == "fig17_amplitude_sweep_leo" and "max slack count"
                               in t[1])
    assert header[0] == "delta_T.amplitude" and not any("[Hz]" in h for h in header)
    assert [r[header.index("induced pitch [rad]")] for r in rows] == \
        ["0.0001", "0.0016", "0.0049", "0.01"]
    assert [r[header.index("max slack count")] for r in rows] == ["76", "124", "172", "220"]
    trend = cells(table_row(full_report, "amplitude_trend", "fig17_amplitude_sweep_leo"))[3]
    assert trend.startswith("the largest induced angle grows: 0.0001 rad at 0.1 to 0.01 rad at 1")
    assert "Simulated per point: 10 orbits, 11356 steps of 5 s, monolithic" in text


def test_amplitude_trend_names_the_axis_that_falls(paper, tmp_path):
    summaries = full_summaries()
    summaries["fig17_amplitude_sweep_leo"]["induced"]["points"][2]["roll"] = 1.0   # at 0.7
    trend = cells(table_row(render(paper, summaries, tmp_path), "amplitude_trend",
                            "fig17_amplitude_sweep_leo"))[3]
    assert "roll does not grow monotonically (falls from 1 rad at 0.7 to 1e-05 rad at 1)" in trend


def test_missing_reference_run_reads_not_computed(paper, tmp_path):
    summaries = full_summaries()
    del summaries["fig22_dynamics_leo_pinned_thermal"]["induced"]
    report = render(paper, summaries, tmp_path)
    name = "fig22_dynamics_leo_pinned_thermal"
    assert cells(table_row(report, "induced_yaw_rad", name))[3] == EMPTY
    assert "(not computed)" in section(report, name)


def test_rows_put_paper_beside_ours_with_relative_difference(scenarios, tmp_path):
    summary = {"equilibrium": equilibrium(max_tension_N=35.0 * 0.98), "modes": modes(1.01)}
    report = render(scenarios, {"fig05_modes_leo": summary,
                                "fig15_modes_geo_thermal": {"error": "boom"}}, tmp_path)
    assert "+1.00 %" in table_row(report, "pitch", "fig05_modes_leo")
    assert "-2.00 %" in table_row(report, "max_tension_N", "fig05_modes_leo")
    assert "within the bound" in table_row(report, "max_elongation_m", "fig05_modes_leo")
    assert "| equal |" in table_row(report, "slack_count", "fig05_modes_leo")


def test_every_published_value_has_a_row(full_report):
    for name, published in PUBLISHED.items():
        for p in published:
            assert table_row(full_report, p.quantity, name)


def test_inconsistent_paper_value_says_why(full_report):
    row = table_row(full_report, "max_tension_N", "fig15_modes_geo_thermal")
    assert row.endswith("| 1 |"), "the GEO 40 N row must point to its note"
    assert f"1. {GEO_TENSION}" in full_report


def test_failed_run_is_reported(scenarios, tmp_path):
    report = render(scenarios, {"fig05_modes_leo": {"equilibrium": equilibrium()},
                                "fig15_modes_geo_thermal": {"error": "no stable equilibrium"}},
                    tmp_path)
    assert "**Run failed:** no stable equilibrium" in report
    assert f"| {EMPTY} |" in table_row(report, "pitch", "fig15_modes_geo_thermal")


def test_section_links_the_euler_angles_of_its_run_without_delta_T(paper, tmp_path):
    figure = tmp_path / "no_delta_T" / "fig22_no_delta_T" / "euler_angles.png"
    figure.parent.mkdir(parents=True)
    figure.write_bytes(b"png")
    text = section(render(paper, full_summaries(), tmp_path), "fig22_dynamics_leo_pinned_thermal")
    assert "](no_delta_T/fig22_no_delta_T/euler_angles.png)" in text


def test_fig17_section_draws_the_thermally_induced_angles(paper, tmp_path):
    """Fig. 17 plots the induced motion: the section links a figure of max |θ − θ₀| per
    amplitude, drawn beside the sweep's own (which has the largest angles, libration
    included); a point without an induced angle is left out of it."""
    (tmp_path / "fig17_amplitude_sweep_leo").mkdir()
    summaries = full_summaries()
    summaries["fig17_amplitude_sweep_leo"]["induced"]["points"][1] = None
    text = section(render(paper, summaries, tmp_path), "fig17_amplitude_sweep_leo")
    assert "](fig17_amplitude_sweep_leo/induced_sweep.png)" in text
    png = tmp_path / "fig17_amplitude_sweep_leo" / "induced_sweep.png"
    assert png.read_bytes().startswith(b"\x89PNG")
