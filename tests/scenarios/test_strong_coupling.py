"""The strongly coupled scheme (docs/strong_coupling.md): one pass a step through the FMUs,
the panel–attitude loop closed inside the Structure's step with the Attitude's preview and
its answer to the torque. Checked against the monolithic solve of the same equations, for its
order against a fine reference, and for its fallback when an FMU gives no preview."""
import json
from pathlib import Path

import numpy as np
import pytest

from components.orbit import CircularOrbit
from orchestrator.cli import main
from orchestrator.scenario.file import load
from tests.runs import simulated
REPO = Path(__file__).resolve().parents[2]
FIG19B = REPO / "scenarios" / "paper" / "fig19b_dynamics_leo_thermal.toml"
ANGLES = ("roll", "pitch", "yaw")


def angles(run) -> np.ndarray:
    return np.column_stack([run.records[f"Attitude.{a}"] for a in ANGLES])


def test_strong_coupling_is_the_monolithic_solve_over_one_orbit():
    """fig19b, one orbit (1135 steps, most tethers slack, the taut set changing most steps):
    the scheme solves the monolithic Newmark equations but for the linearisation of the
    attitude's answer over a step — second order in the torque's change, ~1e-15 rad/s² at the
    most violent slack changes —, so the angles agree to round-off amplified by the slack
    switching. 1e-9 rad is the issue's bound; measured 5.6e-13. One pass every step; up to 179
    of the 240 tethers slack."""
    runs = {solver: simulated(load(FIG19B, ["simulation.orbits=1", f"simulation.solver={solver}"]),
                             progress=False) for solver in ("cosim", "monolithic")}
    strong, mono = runs["cosim"], runs["monolithic"]
    assert strong.result.complete and mono.result.complete
    assert strong.result.note is None, "the default system has the pair the scheme couples"
    difference = np.max(np.abs(angles(strong) - angles(mono)))
    assert difference < 1e-9, f"strong coupling vs monolithic: {difference:.3e} rad"
    assert np.all(strong.result.iterations == 1)
    assert np.max(mono.records["Structure.slack_count"]) > 120, "slack must be exercised"


def test_strong_coupling_converges_at_second_order():
    """No δT, every tether taut (smooth): the error against a monolithic solve at h/8 falls
    as h² (Newmark's order) from h = 20 s to 5 s over 1400 s (a quarter orbit); the scheme
    equals the monolithic solve at each step to 1e-10 of the motion, so its order is the
    equations'. Measured 1.7e-7, 4.6e-8, 1.2e-8 rad: order 1.93 (the reference's own h²/64
    error lowers it from 2); bound 2 ± 0.1."""
    orbits = 1400.0 / CircularOrbit.from_altitude(500e3).period    # a whole number of steps
    sets = [f"simulation.orbits={orbits!r}", "delta_T.profile='constant'"]

    def run(solver, h):
        return angles(simulated(load(FIG19B, sets + [f"simulation.solver={solver}",
                                                    f"simulation.step={h}"]),
                               progress=False))

    steps = (20.0, 10.0, 5.0)
    reference = run("monolithic", steps[-1] / 8)
    errors = []
    for h in steps:
        strong, mono = run("cosim", h), run("monolithic", h)
        scale = np.max(np.abs(mono))
        assert np.max(np.abs(strong - mono)) < 1e-10 * scale, f"h = {h} s"
        stride = round(h / (steps[-1] / 8))
        errors.append(np.max(np.abs(strong - reference[::stride])))
    order = np.polyfit(np.log(steps), np.log(errors), 1)[0]
    assert abs(order - 2.0) < 0.1, f"observed order {order:.3f}, errors {errors}"


def test_without_a_preview_the_strong_scheme_iterates_and_says_so(tmp_path, capsys):
    """The quaternion Attitude (RK4) gives no preview: the run falls back to the iterative
    quasi-Newton scheme, says so on stderr and in summary.json, and its angles are those of
    the iterative algorithm, bit for bit."""
    sets = ["--set", "simulation.orbits=0.02", "--set",
            "system.components={Attitude='AttitudeQuaternion'}"]
    assert main(["run", str(FIG19B), "--out", str(tmp_path / "strong"), *sets]) == 0
    assert "strong coupling not possible" in capsys.readouterr().err
    summary = json.loads((tmp_path / "strong" / "summary.json").read_text())["simulate"]
    assert summary["algorithm"] == "strong"
    assert "iterative Gauss-Seidel (quasi-Newton) instead" in summary["algorithm_note"]
    assert main(["run", str(FIG19B), "--out", str(tmp_path / "iterative"), *sets,
                 "--set", "simulation.algorithm=iterative"]) == 0
    ours, theirs = (np.loadtxt(tmp_path / d / "timeseries.csv", delimiter=",", skiprows=1)
                    for d in ("strong", "iterative"))
    assert np.array_equal(ours, theirs)


@pytest.mark.parametrize("algorithm", ["strong", "iterative"])
def test_the_main_jobs_algorithm_keeps_the_interface_closed(algorithm):
    """The interface residual (the defect relative to each connection's amplitude) of the
    strong scheme stays at its linearisation's 1e-6 over 0.2 orbit of fig19b, the iterative
    one's at its 1e-9 tolerance."""
    run = simulated(load(FIG19B, ["simulation.orbits=0.2", f"simulation.algorithm={algorithm}"]),
                   progress=False)
    assert run.result.max_interface_residual < (1e-5 if algorithm == "strong" else 1e-8)


def test_an_attitude_with_shorter_sub_steps_is_iterated_and_said():
    """With 1 s attitude sub-steps the preview is not the Newmark step of h the Structure
    solves it with: every step runs as the iterative scheme, the note counts them, and the
    angles are the iterative algorithm's, bit for bit."""
    sets = ["simulation.orbits=0.02", "simulation.attitude_substep=1.0"]
    strong, iterative = (simulated(load(FIG19B, sets + [f"simulation.algorithm={a}"]),
                                  progress=False) for a in ("strong", "iterative"))
    assert "iterated (quasi-Newton) 23 steps whose preview's sub-step was 1.0 s" in \
        strong.result.note
    assert np.array_equal(angles(strong), angles(iterative))
