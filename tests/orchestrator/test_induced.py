"""Thermally induced attitude motion: the difference from the same run without δT, that run
found or made once per report, and the scaling of the libration with the initial rates."""
import os
from datetime import datetime, timezone

import numpy as np
import pytest

from orchestrator.report import induced
from orchestrator.results import histories
from orchestrator.engine.cluster import Engine
from orchestrator.report.reproduce import PAPER_SCENARIOS
from orchestrator.report.runlog import RunLog
from orchestrator.scenario.file import load
from tests.runs import run_scenario, simulated

MONOLITHIC = "simulation.solver='monolithic'"


def paper(name, *overrides):
    return load(PAPER_SCENARIOS / f"{name}.toml", list(overrides))


def history(times, angles):
    return histories.History(np.asarray(times, float), np.asarray(angles, float))


def test_induced_angle_is_the_largest_difference_from_the_run_without_delta_T():
    t = 5.0 * np.arange(100)
    libration = np.column_stack([1e-3 * np.sin(t / 900), 2e-3 * np.cos(t / 800),
                                 4e-3 * np.sin(t / 3000)])
    thermal = np.column_stack([0 * t, 1e-4 * np.cos(t / 90), -3e-5 * t / t[-1]])
    run, reference = history(t, libration + thermal), history(t, libration)
    got = induced.induced(run, reference)
    assert got == pytest.approx({"roll": 0.0, "pitch": 1e-4, "yaw": 3e-5}, abs=1e-9)
    assert run.max_abs()["yaw"] > 10 * got["yaw"], "the libration dominates the largest angle"


def test_no_induced_angle_from_a_reference_that_does_not_cover_the_run():
    t = 5.0 * np.arange(10)
    run = history(t, np.zeros((10, 3)))
    assert induced.induced(run, history(t[:9], np.zeros((9, 3)))) is None, "stopped early"
    assert induced.induced(run, history(2 * t, np.zeros((10, 3)))) is None, "another step"
    assert induced.induced(run, history(np.append(t, 50.0), np.ones((11, 3)))) == \
        dict.fromkeys(induced.AXES, 1.0), "a longer reference is compared where both ran"


def test_the_run_without_delta_T_of_fig19b_is_fig19a_and_fig17_has_one():
    fig19a = paper("fig19a_dynamics_leo")
    fig19b = paper("fig19b_dynamics_leo_thermal")
    assert not induced.has_thermal_input(fig19a.values)
    assert induced.has_thermal_input(fig19b.values)
    assert induced.run_key(induced.without_thermal_input(fig19b).values) == \
        induced.run_key(fig19a.values)
    points = [p for _, p in paper("fig17_amplitude_sweep_leo").sweep_points()]
    keys = {induced.run_key(induced.without_thermal_input(p).values) for p in points}
    assert len(points) == 10 and len(keys) == 1, "one run without δT for every amplitude"
    assert induced.run_key(points[0].values) != induced.run_key(points[1].values)


def test_fig17_sweep_points_get_induced_angles_against_one_run_without_delta_T(tmp_path):
    """Two amplitudes over 23 steps: the run without δT is made once; each point's history,
    kept by the sweep in sweep_histories.npz (arrays only), is the point's run — its
    largest angles are the summary's and a run of the point alone gives it to the last
    digit (deterministic) — and the induced angle grows with the amplitude."""
    sweep = paper("fig17_amplitude_sweep_leo", "simulation.orbits=0.02", "sweep.values=[0.5, 1.0]")
    with Engine():
        summary = run_scenario(sweep, tmp_path / "fig17")
    kept = histories.read_histories(tmp_path / "fig17" / histories.HISTORIES, 2)
    references = induced.References(tmp_path, {})
    entry = induced.analyse(sweep, summary, tmp_path / "fig17", references)
    assert [p.name for p in (tmp_path / induced.NO_DELTA_T).iterdir()] == \
        ["fig17_amplitude_sweep_leo_no_delta_T"]
    assert entry["reference"] == "no_delta_T/fig17_amplitude_sweep_leo_no_delta_T"
    for (_, point), result, history in zip(sweep.sweep_points(), summary["sweep"]["points"],
                                           kept):
        assert history.max_abs() == result["simulate"]["max_abs_rad"]
        alone = simulated(point)
        np.testing.assert_array_equal(history.times, alone.times)
        np.testing.assert_array_equal(
            history.angles, histories.from_records(alone.times, alone.records).angles)
    half, full = entry["points"]
    assert 0.0 < half["pitch"] < full["pitch"], entry["points"]
    assert entry["libration_rad"] == histories.read_timeseries(
        tmp_path / entry["reference"] / "timeseries.csv").max_abs()


def test_sweep_histories_round_trip_with_gaps(tmp_path):
    """A point without a history (it failed to start, or Ctrl-C stopped it) reads back as
    None; a missing file (results of an older version) as no history at all."""
    t = 5.0 * np.arange(4)
    kept = [history(t, np.arange(12.0).reshape(4, 3)), None, history(t[:2], np.ones((2, 3)))]
    path = tmp_path / histories.HISTORIES
    histories.write_histories(kept, path)
    back = histories.read_histories(path, 3)
    assert back[1] is None
    for a, b in ((kept[0], back[0]), (kept[2], back[2])):
        np.testing.assert_array_equal(a.times, b.times)
        np.testing.assert_array_equal(a.angles, b.angles)
    assert histories.read_histories(tmp_path / "absent.npz", 2) == [None, None]


def test_reference_read_from_timeseries_csv_is_the_run(tmp_path):
    scenario = paper("fig19a_dynamics_leo", MONOLITHIC, "simulation.orbits=0.02")
    run_scenario(scenario, tmp_path)
    run = simulated(scenario)
    read = histories.read_timeseries(tmp_path / "timeseries.csv")
    np.testing.assert_array_equal(read.times, run.times)
    np.testing.assert_allclose(read.angles, histories.from_records(run.times, run.records).angles,
                               rtol=1e-15, err_msg="timeseries.csv keeps full precision")


def test_rates_within_the_bound_keep_the_libration_at_the_bound():
    """The report's claim: without δT the largest angle is linear in the initial rates, so
    rates_within(0.002 rad) brings it to 0.002 rad. Over 4 orbits (one yaw period, 3.8
    orbits). 1e-3: halving the rates halved the motion to 3e-4 of its size over 10 orbits
    (every tether taut; the attitude's nonlinearity is of the order of the angle)."""
    nominal = paper("fig19a_dynamics_leo", MONOLITHIC, "simulation.orbits=4")
    run = simulated(nominal)
    libration = histories.from_records(run.times, run.records).max_abs()
    fraction = induced.rates_within(0.002, nominal.values["initial.rate_fraction"], libration)
    assert fraction == pytest.approx(0.5e-3, rel=0.02), "about half the runs' rates (yaw)"
    slower = simulated(nominal.with_value("initial.rate_fraction", fraction))
    largest = max(histories.from_records(slower.times, slower.records).max_abs().values())
    assert largest == pytest.approx(0.002, rel=1e-3)


def test_runlog_names_date_machine_every_part_and_the_total():
    log = RunLog.start()
    assert log.timed("first", lambda x: 2 * x, 21) == 42
    with pytest.raises(ZeroDivisionError):
        log.timed("failing", lambda: 1 / 0)
    text = "\n".join(log.section())
    assert f"Started {datetime.now(timezone.utc):%Y-%m-%d}" in text
    assert f"{os.cpu_count()} CPUs" in text
    assert "| first |" in text and "| failing |" in text, "a part that raised is timed too"
    assert "| **total** |" in text
