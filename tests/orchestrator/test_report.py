"""The reproduction report from given summaries: the paper's value beside ours, the relative
difference, and the reason where the paper is inconsistent."""
import pytest

from orchestrator.published import GEO_TENSION, PUBLISHED
from orchestrator.report import PAPER_SCENARIOS, render
from orchestrator.scenario import load


def mode(frequency_Hz, label):
    return {"frequency_Hz": frequency_Hz, "label": label,
            "shares": {"roll": 0.0, "pitch": 0.0, "yaw": 0.0, "panel": 0.0}}


@pytest.fixture
def scenarios():
    return [load(PAPER_SCENARIOS / f"{name}.toml")
            for name in ("fig05_modes_leo", "fig15_modes_geo_thermal")]


def fig05_summary():
    undamped = [mode(0.46e-4, "yaw"), mode(2.53e-4 * 1.01, "pitch"), mode(3.00e-4, "roll"),
                mode(61.67e-4, "bending"), mode(62.12e-4, "bending"), mode(7e-3, "bending")]
    return {"equilibrium": {"max_tension_N": 35.0 * 0.98, "max_elongation_m": 0.47,
                            "slack_count": 0},
            "modes": {"undamped": undamped, "gyroscopic": undamped}}


def table_row(report, quantity, section):
    text = report.split(f"## {section}")[1].split("\n## ")[0]
    return next(line for line in text.splitlines() if line.startswith(f"| {quantity} |"))


def test_rows_put_paper_beside_ours_with_relative_difference(scenarios, tmp_path):
    report = render(scenarios, {"fig05_modes_leo": fig05_summary(),
                                "fig15_modes_geo_thermal": {"error": "boom"}}, tmp_path)
    assert "+1.00 %" in table_row(report, "pitch", "fig05_modes_leo")
    assert "-2.00 %" in table_row(report, "max_tension_N", "fig05_modes_leo")
    assert "within the bound" in table_row(report, "max_elongation_m", "fig05_modes_leo")
    assert "| equal |" in table_row(report, "slack_count", "fig05_modes_leo")


def test_every_published_value_has_a_row(scenarios, tmp_path):
    report = render(scenarios, {"fig05_modes_leo": fig05_summary(),
                                "fig15_modes_geo_thermal": {}}, tmp_path)
    for scenario in scenarios:
        for published in PUBLISHED[scenario.name]:
            assert table_row(report, published.quantity, scenario.name)


def test_inconsistent_paper_value_says_why(scenarios, tmp_path):
    summary = {"equilibrium": {"max_tension_N": 4.05, "slack_count": 228}}
    report = render(scenarios, {"fig05_modes_leo": fig05_summary(),
                                "fig15_modes_geo_thermal": summary}, tmp_path)
    row = table_row(report, "max_tension_N", "fig15_modes_geo_thermal")
    assert row.endswith("| 1 |"), "the GEO 40 N row must point to its note"
    assert f"1. {GEO_TENSION}" in report


def test_failed_run_is_reported(scenarios, tmp_path):
    report = render(scenarios, {"fig05_modes_leo": fig05_summary(),
                                "fig15_modes_geo_thermal": {"error": "no stable equilibrium"}},
                    tmp_path)
    assert "**Run failed:** no stable equilibrium" in report
    assert "| — |" in table_row(report, "pitch", "fig15_modes_geo_thermal")
