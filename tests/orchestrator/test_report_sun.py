"""The report's "Beyond the paper" section from given runs: the extremes of each sun run read
from its summary and its timeseries, beside the paper run whose δT profile it replaces."""
import csv
import json

import numpy as np

from orchestrator.report import sun as report_sun
from orchestrator.scenario.file import load

ANGLES = ("roll", "pitch", "yaw")


def run_folder(folder, max_abs, columns):
    folder.mkdir()
    summary = {"simulate": {"max_abs_rad": dict(zip(ANGLES, max_abs)), "max_slack_count": 3,
                            "max_w_m": 0.45, "energy_balance": {"residual_rel": 2e-8}}}
    (folder / "summary.json").write_text(json.dumps(summary))
    with (folder / "timeseries.csv").open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["time_s", *columns])
        writer.writerows(zip(*[np.arange(5) * 60.0, *columns.values()]))
    return summary


def test_the_sun_section_puts_the_sun_runs_beside_the_paper_runs(tmp_path):
    pinned = load(report_sun.SUN_SCENARIOS / "leo_pinned.toml")
    sun = run_folder(tmp_path / pinned.name, (1e-4, 2e-3, 3e-4), {
        "Thermal.temperature_difference": [-7.3, 27.3, 5.0, -22.9, 0.0],
        "Structure.radiation_torque_x": [0.0] * 5,
        "Structure.radiation_torque_y": [0.0, -741.0, 300.0, 0.0, 0.0],
        "Structure.radiation_torque_z": [0.0] * 5,
        "Environment.shadow_factor": [1.0, 1.0, 0.0, 0.0, 1.0]})
    paper = run_folder(tmp_path / "fig22_dynamics_leo_pinned_thermal", (1e-4, 9e-4, 4e-3), {
        "Environment.temperature_difference": [0.0, 4.0, -5.0, 1.0, 0.0]})
    lines = report_sun.section({pinned.name: (pinned, sun)},
                               {"fig22_dynamics_leo_pinned_thermal": paper}, tmp_path)
    text = "\n".join(lines)
    assert "| quantity | unit | sun_leo_pinned | fig22_dynamics_leo_pinned_thermal |" in text
    assert "| max abs pitch | rad | 0.002 | 0.0009 |" in text
    assert "| δT | K | -22.9 … +27.3 | -5.0 … +4.0 |" in text
    assert "| max abs radiation torque (x, y, z) | N m | 0 / 741 / 0 | 0 |" in text
    # shadowed at the ends of the steps to 120 s and 180 s: two minutes
    assert "| time in the Earth's shadow | min | 2 | — |" in text


def test_a_failed_sun_run_is_said_and_its_table_left_out(tmp_path):
    geo = load(report_sun.SUN_SCENARIOS / "geo_equinox.toml")
    lines = report_sun.section({geo.name: (geo, {"error": "ValueError: no"})}, {}, tmp_path)
    assert "**Run failed:** ValueError: no" in lines and not any("| quantity" in x for x in lines)


def test_the_sun_scenarios_come_in_the_report_order():
    assert [p.stem for p in report_sun.scenario_paths()][:4] == list(report_sun.ORDER)
