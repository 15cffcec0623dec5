"""The whole reproduction, read as a user reads report.md. Slow: about 2 minutes here."""
import math

import pytest

from orchestrator.report.reproduce import reproduce
from tests.orchestrator.test_report import (assert_no_empty_column, cells, exceeded_bounds,
                                            section, table_row)

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    assert reproduce(out), "every paper scenario must run"
    return (out / "report.md").read_text(encoding="utf-8")


def test_every_table_is_filled_and_every_exceeded_bound_explained(report):
    assert_no_empty_column(report)
    for name, row, note in exceeded_bounds(report):
        assert row[0].startswith("max_abs_") and "libration" in note, (name, row, note)


def test_the_thermally_induced_motion_meets_the_papers_bounds(report):
    """Fig. 22: induced within ±0.002 rad; Fig. 17: the induced angle grows with the
    amplitude to the order of Fig. 17's 0.01 rad at 1 (a factor 2 either way: the paper's
    model and ours differ in the δT profile, unreadable in the transcript, docs/physics.md)."""
    for axis in ("roll", "pitch", "yaw"):
        row = cells(table_row(report, f"induced_{axis}_rad", "fig22_dynamics_leo_pinned_thermal"))
        assert row[4] == "within the bound", row
    trend = cells(table_row(report, "amplitude_trend", "fig17_amplitude_sweep_leo"))[3]
    assert trend.startswith("the largest induced angle grows"), trend
    at_one = float(trend.split(" rad at 1 ")[0].rsplit(" ", 1)[1])
    assert 5e-3 < at_one < 2e-2, trend


def test_the_report_says_when_where_and_how_long(report):
    text = section(report, "Runs")
    assert "Started 20" in text and "CPUs" in text and "| **total** |" in text


def test_the_predictability_numbers_issue_19_asks_for(report):
    """At the default step and a 1e-7 nudge, fig19b's roll and yaw horizons lie between 4 and
    8 orbits and its exponents within a factor 2 of ln 10 per orbit (measured 2.4–2.7,
    horizons 6.8 and 7.5: docs/predictability.md §2); fig19a and fig22 grow at most 0.1 per
    orbit (measured ≤ 0.006)."""
    text = section(report, "Predictability: the paper's conclusion (ii)")

    def row(run):
        found = cells(next(line for line in text.splitlines() if line.startswith(f"| {run} |")))
        exponents = [float(c.split(" ± ")[0]) for c in found[2:5]]
        return exponents, found[5:8]

    exponents, horizons = row("fig19b_dynamics_leo_thermal")
    for k in (0, 2):                                   # roll, yaw
        assert 4.0 <= float(horizons[k]) <= 8.0, horizons
        assert math.log(10) / 2 <= exponents[k] <= 2 * math.log(10), exponents
    for run in ("fig19a_dynamics_leo", "fig22_dynamics_leo_pinned_thermal", "fig22_ensemble"):
        exponents, horizons = row(run)
        assert max(exponents) <= 0.1 and horizons == ["none"] * 3, (run, exponents, horizons)
