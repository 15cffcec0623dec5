"""The closed-loop sweep (sweep.analysis = "closed_loop", orchestrator/run/closed_loop.py): ERA
against a closed form, a small sweep whose co-simulated attitude damping is the linear model's,
and its table, figure and report section. The paper's panel (our Structure FMU names the
tether nodes of its 15 x 14 sub-panels: a co-simulation of another panel size is refused)."""
from __future__ import annotations

import csv

import numpy as np
import pytest

from orchestrator.engine.cluster import Engine
from orchestrator.report.control import section
from orchestrator.run.closed_loop import era
from orchestrator.scenario.file import load
from tests.runs import run_scenario

N = 1.1067834463349404e-3          # LEO orbital rate [rad/s]
SWEEP = f"""[scenario]
name = "small_closed_loop"
kind = "sweep"
description = "the paper's system, PD at 5 orbital rates"
[initial]
rate_fraction = 1e-3
[simulation]
orbits = 0.25
step = 1.0
solver = "monolithic"
[system]
preset = "control"
[control]
sample_period = 10.0
[sweep]
parameter = "control.bandwidth"
values = [{5 * N!r}]
analysis = "closed_loop"
"""


def test_era_finds_the_poles_of_a_sum_of_damped_oscillations():
    """Two outputs, two modes (ζ 0.7 and 0.01), sampled every 10 s: ERA of order 4 returns
    them to round-off of the noise-free samples, 1e-9 relative."""
    poles = np.array([-0.7 * 5e-3 + 1j * 5e-3 * np.sqrt(1 - 0.49), -0.01 * 0.04 + 0.04j])
    t = 10.0 * np.arange(200)
    modes = np.exp(np.outer(t, poles))
    samples = np.column_stack([np.real(modes @ [1.0, 0.3j]), np.real(modes @ [0.5, 1.0])])
    found = era(samples, 10.0, 4)
    found = np.sort_complex(found[found.imag > 0])
    assert np.allclose(found, np.sort_complex(poles), rtol=1e-9)


def test_a_record_too_short_identifies_nothing():
    assert era(np.ones((8, 1)), 10.0, 4).size == 0


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    folder = tmp_path_factory.mktemp("closed_loop")
    path = folder / "small.toml"
    path.write_text(SWEEP, encoding="utf-8")
    scenario = load(path)
    with Engine():
        summary = run_scenario(scenario, folder / "out")
    return scenario, summary, folder / "out"


def test_the_co_simulated_attitude_damping_is_the_linear_models(swept):
    """The three attitude modes at each bandwidth: ERA on the simulation (the monolithic
    solve, which the strong co-simulation equals to 1e-13, at h = T/10) against the linear
    model: the damping to 2e-3 (the hold spread over the step before each sample, h/T, and
    the nonlinearity at 1e-4 rad), as ERA on the linear model's own response is to it."""
    _, summary, _ = swept
    assert summary["complete"]
    for point in summary["sweep"]["points"]:
        attitude = [m for m in point["modes"] if m["label"] in ("roll", "pitch", "yaw")]
        assert len(attitude) == 3
        for m in attitude:
            assert m["nonlinear"] and m["era_linear"], m
            assert abs(m["nonlinear"]["damping_ratio"] - m["damping_ratio"]) < 2e-3
            assert abs(m["era_linear"]["damping_ratio"] - m["damping_ratio"]) < 2e-3
        assert point["max_torque_N_m"] > 0.0


def test_the_table_the_figure_and_the_report_section(swept, tmp_path):
    scenario, summary, out = swept
    with open(out / "closed_loop.csv", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) >= 3 and rows[0]["cosim_damping_ratio"]
    assert (out / "closed_loop.png").stat().st_size > 10_000
    report = tmp_path / "report"
    (report / scenario.name).mkdir(parents=True)
    (report / scenario.name / "closed_loop.png").write_bytes((out / "closed_loop.png")
                                                               .read_bytes())
    lines = section({scenario.name: (scenario, summary)}, report)
    text = "\n".join(lines)
    assert "## Beyond the paper: attitude control" in text
    assert "| bandwidth [n] | mode |" in text and "Least-damped" in text
    assert f"({scenario.name}/closed_loop.png)" in text
