"""``ssps linearize``: the files a control engineer loads (.npz with allow_pickle=False, .mat,
python-control where installed), the closed loop of the control preset, and bad input (exit 2,
nothing written)."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import scipy.io

from orchestrator.cli import main
from orchestrator.run.linearize import load_state_space

REPO = Path(__file__).resolve().parents[2]
FIG19A = REPO / "scenarios" / "paper" / "fig19a_dynamics_leo.toml"
SMALL = ["--set", "panel.nx=4", "--set", "panel.ny=3"]       # 63 DOFs: 126 states


def run(tmp_path, *args) -> tuple[int, Path]:
    out = tmp_path / "linear"
    return main(["linearize", str(FIG19A), "--out", str(out), *SMALL, *args]), out


def test_the_files_hold_the_model_and_its_names(tmp_path):
    status, out = run(tmp_path, "--node", "2,1", "--output", "Structure.torque_y")
    assert status == 0
    with np.load(out / "linear_model.npz", allow_pickle=False) as f:
        a, b, c, d = f["A"], f["B"], f["C"], f["D"]
        states, inputs, outputs = list(f["states"]), list(f["inputs"]), list(f["outputs"])
        assert float(f["dt"]) == 0.0
    assert a.shape == (126, 126) and b.shape == (126, 4) and c.shape == (len(outputs), 126)
    assert inputs == ["Environment.temperature_difference", "Attitude.external_torque_x",
                      "Attitude.external_torque_y", "Attitude.external_torque_z"]
    assert outputs[:6] == [f"Attitude.{a}{s}" for s in ("", "_rate")
                           for a in ("roll", "pitch", "yaw")]
    assert outputs[6:] == ["Structure.w[2,1]", "Structure.tension[2,1]", "Structure.torque_y"]
    assert states[:6] == [f"Attitude.{a}{s}" for s in ("", "_rate")
                          for a in ("roll", "pitch", "yaw")]
    mat = scipy.io.loadmat(out / "linear_model.mat")
    assert np.array_equal(mat["A"], a) and np.array_equal(mat["D"], d)
    assert [str(x[0]) for x in mat["outputs"].ravel()] == outputs
    summary = json.loads((out / "linearization.json").read_text(encoding="utf-8"))
    labels = [p["label"] for p in summary["poles"][:3]]
    assert labels == ["yaw", "pitch", "roll"], "the three librations come first"
    assert summary["equilibrium_offset_rad"] < 1e-12
    assert (out / "poles.csv").read_text(encoding="utf-8").startswith("frequency_Hz,")


def test_python_control_loads_the_model(tmp_path):
    """Where python-control is installed: a StateSpace with the model's poles and names."""
    control = pytest.importorskip("control")
    status, out = run(tmp_path)
    assert status == 0
    system = load_state_space(out / "linear_model.npz")
    with np.load(out / "linear_model.npz", allow_pickle=False) as f:
        expected = np.sort_complex(np.linalg.eigvals(f["A"]))
    assert np.allclose(np.sort_complex(control.poles(system)), expected, rtol=1e-10)
    assert system.input_labels[0] == "Environment_temperature_difference"


def test_the_control_preset_gives_the_sampled_closed_loop(tmp_path):
    """With the controller: sampled at its period, its commands the model's inputs, its
    torques outputs; the three attitude poles near the bandwidth (5.5e-3 rad/s, ζ 0.7)."""
    status, out = run(tmp_path, "--set", "system.preset='control'",
                      "--set", "control.sample_period=10.0")
    assert status == 0
    with np.load(out / "linear_model.npz", allow_pickle=False) as f:
        assert float(f["dt"]) == 10.0
        assert list(f["inputs"])[1:] == [f"AttitudeController.{a}_command"
                                         for a in ("roll", "pitch", "yaw")]
        assert list(f["outputs"])[-3:] == [f"AttitudeController.torque_{ax}" for ax in "xyz"]
    poles = json.loads((out / "linearization.json").read_text(encoding="utf-8"))["poles"]
    attitude = [p for p in poles if p["label"] in ("roll", "pitch", "yaw")][:3]
    for p in attitude:
        assert 0.9 < p["natural_frequency_rad_s"] / 5.5e-3 < 1.1
        assert 0.6 < p["damping_ratio"] < 0.75


@pytest.mark.parametrize("args, message", [
    (["--node", "9,9"], "--node 9,9: not a tether node"),
    (["--output", "Attitude.energy"], "no output 'Attitude.energy'"),
    (["--set", "system.parameters={Attitude={roll0=0.01}}"], "not an equilibrium"),
    (["--set", "system.preset='sun'"], "Thermal has no linear model"),
])
def test_bad_input_is_named_and_writes_nothing(tmp_path, capsys, args, message):
    status, out = run(tmp_path, *args)
    assert status == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


def test_a_scenario_without_a_system_is_bad_input(tmp_path, capsys):
    modes = REPO / "scenarios" / "paper" / "fig05_modes_leo.toml"
    assert main(["linearize", str(modes), "--out", str(tmp_path / "x")]) == 2
    assert "takes a simulate scenario" in capsys.readouterr().err
