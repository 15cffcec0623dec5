"""``ssps converge``: the error it estimates for the run at h against the true error (a run at
h/16), the window from a twin's horizon (the toy of known growth), its files, bad input."""
from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from growth_toy import growth_toy
from orchestrator.cli import main
from orchestrator.results.records import euler_angles
from orchestrator.run.plan import from_scenario
from orchestrator.scenario.file import load

FIG19B = Path(__file__).resolve().parents[2] / "scenarios" / "paper" / \
    "fig19b_dynamics_leo_thermal.toml"
MONOLITHIC = "simulation.solver=\"monolithic\""


def angles_at(step: float, orbits: float) -> np.ndarray:
    scenario = load(FIG19B, [MONOLITHIC, f"simulation.step={step!r}",
                             f"simulation.orbits={orbits!r}"])
    with from_scenario(scenario) as plan:
        return euler_angles(plan.simulate(progress=False).records)


def test_the_error_at_h_is_the_true_error(tmp_path):
    """0.3 orbits of fig19b at 5, 2.5, 1.25 s: the estimated largest error of each angle's
    history at 5 s is its true error against a run at 5/16 s (whose own error is 1/256 of
    it) to 10 % (measured 0.2–4.4 %). The energy residual falls at second order from 5 to
    2.5 s (2.7), then at first order (1.0): the tether damping's quadrature where a tether
    switches (docs/predictability.md §4) is first order and is left below 2.5 s here."""
    out = tmp_path / "conv"
    assert main(["converge", str(FIG19B), "--out", str(out), "--set", MONOLITHIC,
                 "--orbits", "0.3", "--scheduler", "none"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    c = summary["convergence"]
    assert summary["complete"] and c["complete"] and c["steps_s"] == [5.0, 2.5, 1.25]
    assert c["window_from"] == "given" and c["window_orbits"] == pytest.approx(0.3, abs=1e-3)
    coarse, fine = angles_at(5.0, c["window_orbits"]), angles_at(0.3125, c["window_orbits"])
    true = np.max(np.abs(coarse - fine[::16]), axis=0)
    estimate = [c["angles"][a]["history"]["errors"][0] for a in ("roll", "pitch", "yaw")]
    assert estimate == pytest.approx(true.tolist(), rel=0.10)
    coarse_order, fine_order = c["energy_residual"]["orders"]
    assert 1.5 < coarse_order < 3.0 and 0.5 < fine_order < 1.5
    with open(out / "convergence.csv", encoding="utf-8") as f:
        table = list(csv.reader(f))
    assert [float(row[0]) for row in table[1:]] == [5.0, 2.5, 1.25]
    assert (out / "convergence.png").stat().st_size > 0


def test_the_window_is_the_twins_horizon(tmp_path):
    """The toy's saddle (pitch) crosses its threshold at 3.36 of 5 orbits: the steps rerun
    that far, to the last whole coarse step; the twin's horizons are in the summary."""
    with growth_toy() as toy:
        out = tmp_path / "toy"
        assert main(["converge", str(toy), "--out", str(out),
                     "--scheduler", "none"]) == 0
    c = json.loads((out / "summary.json").read_text())["convergence"]
    horizon = c["twin"]["pitch"]["horizon_orbits"]
    assert c["window_from"] == "twin horizon" and 3.0 < horizon < 3.7
    period = c["twin"]["pitch"]["horizon_s"] / horizon
    assert horizon - 50.0 / period < c["window_orbits"] <= horizon
    # closed-form outputs sampled on the same grid at every step: nothing to converge
    assert max(c["angles"]["pitch"]["history"]["differences_rad"]) < 1e-15


@pytest.mark.parametrize("extra, complaint", [
    (["--levels", "2"], "--levels 2: must be in [3, 5]"),
    (["--orbits", "-1"], "--orbits -1.0: must be finite and > 0"),
    (["--orbits", "1e6"], "steps"),
])
def test_bad_input_is_exit_2_and_writes_nothing(tmp_path, capsys, extra, complaint):
    out = tmp_path / "out"
    assert main(["converge", str(FIG19B), "--out", str(out), *extra]) == 2
    assert complaint in capsys.readouterr().err
    assert not out.exists()


def test_only_a_simulation_converges(tmp_path, capsys):
    modes = FIG19B.parent / "fig05_modes_leo.toml"
    assert main(["converge", str(modes), "--out", str(tmp_path / "out")]) == 2
    assert "ssps converge reruns a simulation" in capsys.readouterr().err


@pytest.mark.parametrize("stopped_call", [1, 3], ids=["in_the_twin", "in_the_steps"])
def test_a_stop_during_its_runs_is_exit_130_not_a_failure(tmp_path, monkeypatch, stopped_call):
    """Ctrl-C while the twin ran was taken for a twin that did not finish (every step's run
    went on: exit 0, the window the whole run); while the steps ran, for a failed run (exit
    1). A stop is exit 130, the summary incomplete and saying it was stopped, nothing run
    after it."""
    from orchestrator.run import ensemble

    calls, member = [], ensemble.member

    def stopped_at_one(path, values):
        calls.append(values["simulation.step"])
        if len(calls) == stopped_call:
            raise KeyboardInterrupt
        return member(path, values)

    monkeypatch.setattr(ensemble, "member", stopped_at_one)
    with growth_toy() as toy:
        out = tmp_path / "toy"
        assert main(["converge", str(toy), "--out", str(out),
                     "--scheduler", "none"]) == 130
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] is False and summary["error"].startswith("interrupted")
    assert len(calls) == stopped_call, "no run after the stop"
