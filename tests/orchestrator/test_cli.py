"""The ``ssps`` command on a 4 × 3 sub-panel model (fast): exit codes, messages, what is
written and what is not."""
import json
import subprocess
import sys
from pathlib import Path

import pytest

from orchestrator.cli import main

PUBLIC_EQUILIBRIUM = {"max_tension_N", "total_tether_force_N", "max_elongation_m",
                      "slack_count", "w_min_m", "w_max_m"}


@pytest.mark.parametrize("extra, key, value", [
    (["--set", "tethers.diameter=nan"], "tethers.diameter", "nan"),
    (["--set", "tethers.diameter=0"], "tethers.diameter", "0"),
    (["--set", "tethers.diameter=-1e-3"], "tethers.diameter", "-0.001"),
    (["--set", "panel.subpanel_size=0"], "panel.subpanel_size", "0"),
    (["--set", "panel.nx=2.5"], "panel.nx", "2.5"),
    (["--set", "panel.nx=\"four\""], "panel.nx", "'four'"),
    (["--set", "tethers.colour=1"], "tethers.colour", "1"),
])
def test_bad_input_exits_2_naming_key_and_value_and_writes_nothing(small, capsys, extra, key,
                                                                   value):
    status = main(["run", str(small), *extra])
    message = capsys.readouterr().err
    assert status == 2, "bad input must exit with status 2"
    assert key in message and value in message, message
    assert not (small.parent / "results").exists(), "bad input must not create results/"


def test_bad_file_value_exits_2(small, capsys):
    small.write_text(small.read_text().replace("diameter = 2.8e-3", "diameter = -2.8e-3"),
                     encoding="utf-8")
    out = small.parent / "out"
    assert main(["run", str(small), "--out", str(out)]) == 2
    assert "tethers.diameter = -0.0028" in capsys.readouterr().err
    assert not out.exists(), "bad input must not create the --out folder"


def test_missing_file_exits_2_naming_it(small, capsys):
    assert main(["run", "absent.toml"]) == 2
    assert "absent.toml" in capsys.readouterr().err
    assert not (small.parent / "results").exists()


def test_equilibrium_writes_public_summary_and_tables(small):
    assert main(["run", str(small)]) == 0
    folder = small.parent / "results" / "small"
    summary = json.loads((folder / "summary.json").read_text())
    assert PUBLIC_EQUILIBRIUM <= set(summary["equilibrium"]), "public keys of summary.json"
    assert summary["scenario"] == {"name": "small", "kind": "equilibrium",
                                   "description": "4 x 3 sub-panels at LEO", "file": str(small)}
    assert "modes" not in summary and "error" not in summary
    header = (folder / "equilibrium_nodes.csv").read_text().splitlines()
    assert header[0] == "i,j,x_m,y_m,w_m,tension_N,taut"
    assert len(header) == 1 + 5 * 4, "one row per tether node of the 4 x 3 panel"
    for figure in ("deformation.png", "tension.png"):
        assert (folder / figure).stat().st_size > 0, figure


def test_set_override_changes_the_value_used(small):
    out_thick, out_thin = small.parent / "thick", small.parent / "thin"
    assert main(["run", str(small), "--out", str(out_thick)]) == 0
    assert main(["run", str(small), "--out", str(out_thin),
                 "--set", "tethers.diameter=1.4e-3"]) == 0
    thick = json.loads((out_thick / "summary.json").read_text())
    thin = json.loads((out_thin / "summary.json").read_text())
    assert thin["inputs"]["tethers.diameter"] == 1.4e-3
    ratio = thin["equilibrium"]["max_elongation_m"] / thick["equilibrium"]["max_elongation_m"]
    # Half the diameter is a quarter of the tether stiffness; the panel's bending and the tidal
    # term shift the ratio from 4 (3.3 for this model), but it stays well above 2.
    assert ratio > 2.0, f"elongation ratio {ratio} for half the diameter: --set not used?"


def test_no_stable_equilibrium_exits_1_with_error_in_summary(small, capsys):
    assert main(["run", str(small), "--set", "tethers.diameter=1e-5"]) == 1
    assert "no stable equilibrium" in capsys.readouterr().err
    summary = json.loads((small.parent / "results" / "small" / "summary.json").read_text())
    assert summary["error"].startswith("no stable equilibrium"), summary["error"]
    assert "equilibrium" not in summary


def test_rerun_removes_outputs_of_the_earlier_run(small):
    assert main(["run", str(small)]) == 0
    assert main(["run", str(small), "--set", "tethers.diameter=1e-5"]) == 1
    folder = small.parent / "results" / "small"
    assert sorted(p.name for p in folder.iterdir()) == ["summary.json"], \
        "a failed rerun must not leave the figures of the earlier success"


def test_modes_writes_both_definitions_sorted(small):
    assert main(["run", str(small), "--set", "scenario.kind=modes",
                 "--set", "modes.count=5"]) == 0
    summary = json.loads((small.parent / "results" / "small" / "summary.json").read_text())
    for definition in ("undamped", "gyroscopic"):
        modes = summary["modes"][definition]
        frequencies = [m["frequency_Hz"] for m in modes]
        assert len(modes) == 5 and frequencies == sorted(frequencies), definition
        assert set(modes[0]) == {"frequency_Hz", "label", "shares"}
        assert set(modes[0]["shares"]) == {"roll", "pitch", "yaw", "panel"}
    assert "equilibrium" in summary, "a modes run also writes its equilibrium"


def test_sweep_records_unstable_points_without_failing(small):
    small.write_text(small.read_text().replace('kind = "equilibrium"', 'kind = "sweep"') +
                     '[sweep]\nparameter = "tethers.diameter"\nanalysis = "equilibrium"\n'
                     "values = [1e-5, 2.8e-3]\n", encoding="utf-8")
    assert main(["run", str(small)]) == 0, "one stable point is enough for the sweep"
    folder = small.parent / "results" / "small"
    sweep = json.loads((folder / "summary.json").read_text())["sweep"]
    assert sweep["parameter"] == "tethers.diameter" and sweep["values"] == [1e-5, 2.8e-3]
    first, second = sweep["points"]
    assert first["value"] == 1e-5 and first["error"].startswith("no stable equilibrium")
    assert PUBLIC_EQUILIBRIUM <= set(second["equilibrium"])
    assert (folder / "sweep.csv").read_text().count("\n") == 3, "header and one row per value"


def test_console_entry_exits_with_status(small):
    """The exit status reaches the shell through ``python -m orchestrator.cli``."""
    result = subprocess.run([sys.executable, "-m", "orchestrator.cli", "run", str(small),
                             "--set", "orbit.altitude=-1"], capture_output=True, text=True)
    assert result.returncode == 2
    assert "orbit.altitude = -1.0" in result.stderr, result.stderr


def test_fmus_build_writes_the_fmus(tmp_path, capsys):
    assert main(["fmus", "build", "--out", str(tmp_path)]) == 0
    built = sorted(p.name for p in tmp_path.glob("*.fmu"))
    assert built == ["Attitude.fmu", "AttitudeController.fmu", "AttitudeQuaternion.fmu",
                     "Environment.fmu", "Structure.fmu", "Thermal.fmu"], built
    assert "Structure:" in capsys.readouterr().out


def test_a_signal_after_the_command_returned_is_ignored(tmp_path):
    """The ``ssps`` executable only exits once its command has returned: a second Ctrl-C
    that came as a stopped run returned killed the process by SIGINT (status -2, its exit
    unfinished) instead of exit 130. Here SIGINT and SIGTERM right after a command: the
    process carries on to its own status."""
    script = ("import os, signal, time\n"
              "from orchestrator import cli\n"
              f"status = cli.main(['run', {str(tmp_path / 'none.toml')!r}], exiting=True)\n"
              "os.kill(os.getpid(), signal.SIGINT)\n"
              "os.kill(os.getpid(), signal.SIGTERM)\n"
              "time.sleep(0.2)\n"
              "print('status', status)\n")
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                            cwd=Path(__file__).resolve().parents[2], timeout=120)
    assert result.returncode == 0, result.stderr[-2000:]
    assert result.stdout.strip() == "status 2"
    assert "Traceback" not in result.stderr
