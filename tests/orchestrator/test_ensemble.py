"""Ensembles (docs/predictability.md): the members' nudges, a toy system of known growth through
the whole run (its outputs in closed form: an oscillator, exponent 0; a saddle, exponent λ and
the horizon from its sinh; no rate, no spread), the envelope against its members, member 0 the
plain run to the bit, bad input, and Ctrl-C keeping the members that finished."""
from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from growth_toy import growth_toy
from interrupting import interrupted
from orchestrator.cli import main
from orchestrator.scenario.file import load
from orchestrator.scenario.members import draws, member_values

PAPER = Path(__file__).resolve().parents[2] / "scenarios" / "paper"


def test_member_zero_is_the_run_and_member_one_its_exact_twin():
    """Member 0 keeps every value, member 1 is nudged by exactly the sizes, the others by the
    sizes times standard normal draws of the seed (the same seed, the same draws); an
    integer key is rounded."""
    values = {"a": 2.0, "b": 10, "c": 1.0}
    members = member_values(values, 5, 3, {"a": 1e-3}, {"b": 4.0, "c": 0.5})
    z = np.random.default_rng(3).standard_normal((3, 3))
    assert members[0] == {"a": 2.0, "b": 10, "c": 1.0}
    assert members[1] == {"a": 2.0 * (1 + 1e-3), "b": 14, "c": 1.5}
    for m, row in zip(members[2:], z):
        assert m == {"a": 2.0 * (1 + 1e-3 * row[0]), "b": round(10 + 4.0 * row[1]),
                     "c": 1.0 + 0.5 * row[2]}
    assert np.array_equal(draws(5, 3, 3), draws(5, 3, 3))
    assert not np.array_equal(draws(5, 3, 3), draws(5, 3, 4))


@pytest.fixture(scope="module")
def toy_run(tmp_path_factory):
    """tests/toy/growth_ensemble.toml run serially (the toy is registered in this process):
    (summary, ensemble.npz, scenario values)."""
    with growth_toy() as toy:
        out = tmp_path_factory.mktemp("toy")
        assert main(["run", str(toy), "--out", str(out),
                     "--scheduler", "none"]) == 0
        summary = json.loads((out / "summary.json").read_text())
        with np.load(out / "ensemble.npz", allow_pickle=False) as z:
            arrays = dict(z)
        assert (out / "predictability.png").stat().st_size > 0
        assert (out / "timeseries.csv").is_file(), "member 0 writes the run's own files"
    return summary, arrays


def closed_form(t: np.ndarray, rate: float, lam: float) -> np.ndarray:
    """The toy's roll, pitch, yaw (growth_source: a = 1e-2, ω = 1e-3 rad/s) (n, 3)."""
    base = 1e-2 * np.cos(1e-3 * t)
    return np.column_stack([base + rate * np.sin(1e-3 * t) / 1e-3,
                            base + rate * np.sinh(lam * t) / lam, base])


def test_toy_members_are_the_closed_form(toy_run):
    """The members kept are the toy's motions at each member's nudged rate (to rounding)."""
    summary, arrays = toy_run
    lam = summary["inputs"]["toy.growth"]
    rates = [m["toy.rate"] for m in summary["ensemble"]["nudged"]]
    assert rates[0] == 0.0 and rates[1] == 1e-9
    for i, angles in zip(arrays["member"], arrays["euler_angles_rad"]):
        truth = closed_form(arrays["time_s"], rates[i], lam)
        assert np.allclose(angles, truth, rtol=1e-12, atol=1e-15)


def test_toy_exponents_and_horizon_against_the_closed_form(toy_run):
    """Oscillator (roll): the spread Δr |sin ωt|/ω peaks every half period, within each
    orbit-long block to the sampling of its peak (ωh = 0.05: 3e-4), so |λ| < 1e-3 per orbit
    and no horizon. Saddle (pitch): the spread Δr sinh(λt)/λ reaches f A at
    asinh(f A λ/Δr)/λ — to one 50-s step — and the fit over its window gives λ = 2 per orbit
    to 1 % (ln sinh departs from λt by ln(1 − e^{−2λt}) = −0.018 at the first block's end).
    No rate (yaw): no spread, no exponent, no horizon."""
    summary, arrays = toy_run
    e = summary["ensemble"]
    assert e["complete"] and e["finished"] == e["members"] == 4 and e["failed"] == []
    period, lam = e["orbit_s"], summary["inputs"]["toy.growth"]
    roll, pitch, yaw = (e["angles"][a] for a in ("roll", "pitch", "yaw"))
    assert abs(roll["exponent_per_orbit"]) < 1e-3 and roll["horizon_orbits"] is None
    rates = np.array([m["toy.rate"] for m in e["nudged"]])
    t = arrays["time_s"]
    amplitude = np.median([np.max(np.abs(closed_form(t, r, lam)[:, 1])) for r in rates])
    assert pitch["amplitude_rad"] == pytest.approx(amplitude, rel=1e-12)
    truth = math.asinh(e["fraction"] * amplitude * lam / np.ptp(rates)) / lam
    assert pitch["horizon_s"] == pytest.approx(truth, abs=50.0)
    assert pitch["exponent_per_orbit"] == pytest.approx(lam * period, rel=0.01)
    assert pitch["window_orbits"][1] < pitch["horizon_orbits"]
    assert yaw["exponent_per_orbit"] is None and yaw["horizon_orbits"] is None


def test_the_envelope_and_the_maxima_are_those_of_the_members(toy_run):
    summary, arrays = toy_run
    members = arrays["euler_angles_rad"]
    assert np.array_equal(arrays["minimum_rad"], members.min(axis=0))
    assert np.array_equal(arrays["maximum_rad"], members.max(axis=0))
    assert np.array_equal(arrays["median_rad"], np.median(members, axis=0))
    assert np.array_equal(arrays["spread_rad"], np.ptp(members, axis=0))
    for k, name in enumerate(("roll", "pitch", "yaw")):
        dist = summary["ensemble"]["angles"][name]["max_abs_rad"]
        assert dist["values"] == np.abs(members[:, :, k]).max(axis=1).tolist()
        assert dist["median"] == float(np.median(dist["values"]))


@pytest.mark.parametrize("extra, complaint", [
    (["ensemble.relative={\"simulation.step\"=1e-3}"], "expected a numeric key"),
    (["ensemble.relative={\"initial.rate_fraction\"=-1e-7}"], "must be > 0"),
    (["ensemble.absolute={\"panel.poisson_ratio\"=0.5}"], "ensemble member 1: "
                                                           "panel.poisson_ratio = 0.8"),
    (["ensemble.members=1001"], "must be in [1, 1000]"),
])
def test_bad_ensemble_input_is_exit_2_and_writes_nothing(tmp_path, capsys, extra, complaint):
    out = tmp_path / "out"
    argv = ["run", str(PAPER / "fig19b_dynamics_leo_thermal.toml"), "--out", str(out),
            "--set", "ensemble.members=3"]
    assert main(argv + [a for x in extra for a in ("--set", x)]) == 2
    assert complaint in capsys.readouterr().err
    assert not out.exists()


def test_a_twin_leaves_the_run_itself_unchanged_to_the_bit(tmp_path):
    """Member 0 of an ensemble is the plain run: the same timeseries.csv, byte for byte, and
    the same ``simulate`` summary but for its wall time (its twin on a LocalCluster worker)."""
    base = ["run", str(PAPER / "fig19b_dynamics_leo_thermal.toml"), "--set",
            "simulation.solver=\"monolithic\"", "--set", "simulation.orbits=0.3"]
    assert main(base + ["--out", str(tmp_path / "plain")]) == 0
    assert main(base + ["--out", str(tmp_path / "twin"), "--set", "ensemble.members=2"]) == 0
    plain, twin = ((tmp_path / name / "timeseries.csv").read_bytes()
                   for name in ("plain", "twin"))
    assert plain == twin
    summaries = [json.loads((tmp_path / n / "summary.json").read_text())
                 for n in ("plain", "twin")]
    for s in summaries:
        s["simulate"].pop("wall_time_s")
    assert summaries[0]["simulate"] == summaries[1]["simulate"]
    e = summaries[1]["ensemble"]
    assert e["complete"] and e["finished"] == 2
    assert e["nudged"][1] == {"initial.rate_fraction": 1e-3 * (1 + 1e-7)}


ENSEMBLE = """[scenario]
name = "members"
kind = "simulate"
[delta_T]
profile = "paper"
[simulation]
orbits = 1.5
solver = "monolithic"
[ensemble]
members = 7
"""


def test_ctrl_c_keeps_the_members_that_finished(tmp_path):
    """Ctrl-C at a terminal (the whole process group) once some members finished: exit 130,
    no traceback, the finished members analysed and kept in ensemble.npz, the others
    marked."""
    path = tmp_path / "members.toml"
    path.write_text(ENSEMBLE, encoding="utf-8")
    out = tmp_path / "out"
    status, err = interrupted(["run", str(path), "--out", str(out)],
                              lambda seen: re.search(r"[1-5]/6 members", seen), wait=180)
    assert status == 130, err
    assert "Traceback" not in err, err
    e = json.loads((out / "summary.json").read_text())["ensemble"]
    assert e["complete"] is False and 2 <= e["finished"] < 7, e
    assert len(e["failed"]) == 7 - e["finished"]
    assert {f["error"] for f in e["failed"]} == {"interrupted (Ctrl-C) before it finished"}
    with np.load(out / "ensemble.npz", allow_pickle=False) as z:
        assert z["euler_angles_rad"].shape[0] == e["finished"] and z["member"][0] == 0


def test_a_member_that_fails_is_the_runs_failure_not_a_stop(tmp_path, monkeypatch, capsys):
    """A twin whose run raised was counted as not finished: complete false without an error,
    which the command reported as 'interrupted', exit 130. It is the run's failure (exit 1)
    naming the member, the run itself kept."""
    from orchestrator.run import ensemble

    def failing(path, values, recorded=None):
        raise RuntimeError("the twin's slave broke")

    monkeypatch.setattr(ensemble, "member", failing)
    with growth_toy() as toy:
        out = tmp_path / "toy"
        assert main(["run", str(toy), "--out", str(out),
                     "--scheduler", "none", "--set", "ensemble.members=2"]) == 1
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] is False and "interrupted" not in capsys.readouterr().err
    assert summary["error"].startswith("ensemble member 1:") and "broke" in summary["error"]
    assert summary["simulate"]["complete"] is True and (out / "timeseries.csv").is_file()


def test_member_zeros_files_that_fail_keep_the_summary(tmp_path, monkeypatch):
    """Member 0's files are written while the other members step; a full disk there is the
    run's error (exit 1), with member 0's summary and the whole ensemble still recorded."""
    import errno

    from orchestrator.run import ensemble

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")
    monkeypatch.setattr(ensemble.simulation_files, "write", full)
    with growth_toy() as toy:
        out = tmp_path / "toy"
        assert main(["run", str(toy), "--out", str(out), "--scheduler", "none"]) == 1
    summary = json.loads((out / "summary.json").read_text())
    assert "No space left on device" in summary["error"]
    assert summary["simulate"]["complete"] is True
    e = summary["ensemble"]
    assert e["failed"] == [] and e["finished"] == e["members"] and e["angles"] is not None


_CTRL_C_IN_FILES = """
import os, signal, sys
sys.path[:0] = [{tests!r}]
from growth_toy import growth_toy
from orchestrator.cli import main
from orchestrator.run import ensemble

write, summary = ensemble.simulation_files.write, ensemble.summary

def ctrl_c_then(function):
    def call(*args, **kwargs):
        os.kill(os.getpid(), signal.SIGINT)
        return function(*args, **kwargs)
    return call
ensemble.simulation_files.write = ctrl_c_then(write)     # Ctrl-C in member 0's files
ensemble.summary = ctrl_c_then(summary)                  # and again: "stopping..." was said
with growth_toy() as toy:
    sys.exit(main(["run", str(toy), "--out", {out!r}, "--scheduler", "none"]))
"""


def test_ctrl_c_twice_in_member_zeros_files_keeps_what_it_computed(tmp_path):
    """Ctrl-C while member 0's files are written stops the others; a second one while the
    ensemble is summed up waits for it: exit 130, no traceback, member 0's files and the
    summary's simulate and ensemble kept."""
    import subprocess
    import sys

    out = tmp_path / "toy"
    script = _CTRL_C_IN_FILES.format(tests=str(Path(__file__).parent), out=str(out))
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 130, done.stderr
    assert "Traceback" not in done.stderr, done.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["simulate"]["complete"] is True and (out / "timeseries.csv").is_file()
    e = summary["ensemble"]
    assert e["complete"] is False and e["finished"] == 1
    assert {f["error"] for f in e["failed"]} == {"interrupted (Ctrl-C) before it finished"}


@pytest.mark.parametrize("solver", ["cosim", "monolithic"])
def test_a_member_recording_its_angles_only_steps_the_same_bits(solver):
    """The other members record their Euler angles only (a tenth of a co-simulated step
    less): reading fewer outputs changes no state, so their histories are those of a run
    recording everything, to the bit."""
    from orchestrator.results.records import AXES
    from orchestrator.run.ensemble import member

    path = PAPER / "fig19b_dynamics_leo_thermal.toml"
    values = dict(load(path).values, **{"simulation.orbits": 0.3, "simulation.solver": solver,
                                        "initial.rate_fraction": 1e-3 * (1 + 1e-7)})
    full, lean = member(str(path), values), member(str(path), values, AXES)
    assert full["complete"] and lean["complete"]
    assert np.array_equal(full["history"].times, lean["history"].times)
    assert np.array_equal(full["history"].angles, lean["history"].angles)
    assert "energy_balance" in full["simulate"] and "energy_balance" not in lean["simulate"]
