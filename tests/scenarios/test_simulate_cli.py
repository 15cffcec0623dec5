"""`ssps run` on simulate scenarios: bad input before any step, failures and Ctrl-C keep what
was computed."""
import json
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from orchestrator.cli import main

SCENARIO = """
[scenario]
kind = "simulate"
name = "short"
description = "Fig. 19 check"
[delta_T]
profile = "{profile}"
[simulation]
orbits = {orbits}
solver = "{solver}"
"""
FMU_DIR = Path(__file__).resolve().parents[2] / "fmus" / "dist"


@pytest.fixture
def scenario(tmp_path):
    def write(profile="paper", orbits=0.02, solver="cosim"):
        path = tmp_path / "short.toml"
        path.write_text(SCENARIO.format(profile=profile, orbits=orbits, solver=solver))
        return path
    return write


@pytest.mark.parametrize("override, named", [
    ("simulation.step=0", "simulation.step = 0.0"),
    ("simulation.step=-5", "simulation.step = -5.0"),
    ("simulation.step=1e6", "longer than the run"),
    ('simulation.attitude_fmu="missing.fmu"', "missing.fmu"),
    ('delta_T.profile="nowhere.csv"', "nowhere.csv"),
])
def test_bad_input_exits_2_before_any_step(scenario, tmp_path, capsys, override, named):
    out = tmp_path / "results"
    assert main(["run", str(scenario()), "--out", str(out), "--set", override]) == 2
    assert named in capsys.readouterr().err
    assert not out.exists(), "nothing may be written on bad input"


def test_a_foreign_fmu_with_other_ports_is_rejected_before_any_step(scenario, tmp_path, capsys):
    """Our Environment FMU in the Attitude's place: its variables do not fit the connections."""
    main(["fmus", "build"])
    out = tmp_path / "results"
    swap = f'simulation.attitude_fmu="{FMU_DIR / "Environment.fmu"}"'
    assert main(["run", str(scenario()), "--out", str(out), "--set", swap]) == 2
    assert "Attitude." in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.filterwarnings("ignore::RuntimeWarning")   # the overflow is the point
def test_a_slave_failing_mid_run_keeps_the_results_and_says_where(scenario, tmp_path):
    """A δT table jumping to −3e6 K after 0.03 rad tears the model apart within a few steps:
    the run stops, exit 1, and summary.json says which slave failed at what time."""
    table = tmp_path / "jump.csv"
    table.write_text("true_anomaly_rad,delta_T_K\n0.0,0.0\n0.02,0.0\n0.03,-3e6\n6.0,-3e6\n")
    out = tmp_path / "results"
    code = main(["run", str(scenario()), "--out", str(out),
                 "--set", f'delta_T.profile="{table}"'])
    summary = json.loads((out / "summary.json").read_text())
    assert code == 1
    run = summary["simulate"]
    assert run["complete"] is False and 0 < run["steps"] < 23
    assert run["error"]["slave"] in ("Environment", "Attitude", "Structure")
    assert run["error"]["time_s"] == pytest.approx(5.0 * run["steps"])
    assert "doStep at t" in run["error"]["message"], "the FMU's own log says why"
    rows = (out / "timeseries.csv").read_text().splitlines()
    assert len(rows) == run["steps"] + 2, "header, t0 and every completed step"


def test_ctrl_c_stops_cleanly_and_keeps_what_was_computed(scenario, tmp_path):
    out = tmp_path / "results"
    # long enough that the signal always lands mid-run: without δT the compiled monolithic
    # step runs ten orbits in about two seconds
    path = scenario(profile="constant", orbits=200, solver="monolithic")
    process = subprocess.Popen([sys.executable, "-m", "orchestrator.cli", "run", str(path),
                                "--out", str(out)], stderr=subprocess.PIPE, text=True)
    seen, deadline = "", time.monotonic() + 120
    # the progress bar past half an orbit: stepping has begun (the compiled kernels loaded)
    while time.monotonic() < deadline and not any(
            float(x) > 0.5 for x in re.findall(r"(\d+\.\d+) orbits", seen)):
        seen += process.stderr.read(1)
    process.send_signal(signal.SIGINT)
    status = process.wait(timeout=60)
    assert status == 130, f"interrupted: exit status 128 + SIGINT; stderr: " \
        f"{(seen + process.stderr.read())[-2000:]}"
    run = json.loads((out / "summary.json").read_text())["simulate"]
    assert run["complete"] is False and 0 < run["steps"] < 200 * 1135
    assert (out / "timeseries.csv").is_file() and (out / "fields.npz").is_file()
