"""``ssps linearize`` against the nonlinear co-simulation (the FMUs, strongly coupled): a small
step of each input — a torque about each body axis from the toy torque source, δT from a
profile table — from the equilibrium at rest, no tether changing state.

The linear model's response by the trapezoidal rule is the Newmark average acceleration the
components step with, exactly, on a linear system (docs/linearization.md §4), so what
separates the two is the nonlinearity alone: the rigid body's (sin and cos of the angles,
ω × Jω), second order in the amplitude — the difference quadruples when the step doubles —
(third for pitch alone), and for δT none (a uniform δT puts no torque on the symmetric
panel, whose rows are linear while the taut set holds): round-off.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from components.orbit import CircularOrbit
from orchestrator.run.linearize import linearize, response
from orchestrator.scenario import registry
from orchestrator.scenario.file import load
from tests.runs import simulated

REPO = Path(__file__).resolve().parents[2]
TOY = REPO / "tests" / "toy"
FIG19A = REPO / "scenarios" / "paper" / "fig19a_dynamics_leo.toml"
PERIOD = CircularOrbit.from_altitude(500e3).period
H = 10.0
STEPS = 120                          # 1200 s: most of a pitch and a roll libration
ANGLES = ("roll", "pitch", "yaw")
NODES = [(7, 7), (0, 0), (15, 14)]
SMALL = [f"simulation.orbits={STEPS * H / PERIOD!r}", f"simulation.step={H}",
         "initial.rate_fraction=0.0", "simulation.fields_every=1"]


@pytest.fixture(scope="module", autouse=True)
def toy_torque():
    sys.path.insert(0, str(TOY))
    from torque_entry import ENTRY

    registry.register(ENTRY)
    yield
    registry.unregister(ENTRY.name)
    sys.path.remove(str(TOY))


@pytest.fixture(scope="module")
def plant():
    """The paper's system at LEO (1446 states): inputs the external torques and δT."""
    return linearize(load(FIG19A, SMALL), nodes=NODES).model


def nonlinear(sets: list[str]) -> dict[str, np.ndarray]:
    run = simulated(load(FIG19A, SMALL + sets))
    assert run.result.complete and run.result.note is None
    assert np.all(run.records["Structure.slack_count"] == 0), "a tether went slack"
    w = run.fields["w"].reshape(len(run.times), -1)
    nx, ny = run.fields["w"].shape[1:]
    out = {f"Attitude.{a}": run.records[f"Attitude.{a}"] for a in ANGLES}
    out |= {f"Structure.w[{i},{j}]": w[:, i * ny + j] - w[0, i * ny + j] for i, j in NODES}
    return out


def torque_step(axis: str, torque: float) -> list[str]:
    return [f"torque.{axis}={torque!r}", "system.components={Torque='ConstantTorque'}",
            f"system.connections=[['Torque.torque_{axis}', 'Attitude.external_torque_{axis}']]"]


def difference(model, name: str, amplitude: float, sets: list[str]) -> tuple[float, float]:
    """(max |nonlinear − linear|, max |linear|) over the outputs of the run."""
    u = np.zeros((STEPS + 1, len(model.inputs)))
    u[:, model.inputs.index(name)] = amplitude
    if name.endswith("temperature_difference"):
        u[0] = 0.0                   # the profile's δT: 0 at t0, the step from the first step
    linear = response(model, u, H)
    ours = nonlinear(sets)
    worst, scale = 0.0, 0.0
    for k, output in enumerate(model.outputs):
        if output in ours:
            worst = max(worst, np.max(np.abs(ours[output] - linear[:, k])))
            scale = max(scale, np.max(np.abs(linear[:, k])))
    return worst, scale


@pytest.mark.parametrize("axis, torque, order", [("x", 2e3, 2), ("y", 2e3, 3), ("z", 5e2, 2)])
def test_a_torque_step_is_the_linear_response_to_its_order(plant, axis, torque, order):
    """Torques that move the angles by ~1e-4 rad: the co-simulation is the linear response
    to 1e-4 of it (the angles' size), and the difference grows as the amplitude to the
    linearisation's order: the roll–yaw pair's ω × Jω and gravity-gradient products are
    quadratic (a factor 4 from τ to 2τ; measured 4.000000), pitch alone moves only pitch,
    whose gravity-gradient torque 3n²(Ix − Iz) sin 2θ / 2 is odd in θ: third order (a
    factor 8; measured 7.92, the next order's share). Bounds ±5 %."""
    name = f"Attitude.external_torque_{axis}"
    once, scale = difference(plant, name, torque, torque_step(axis, torque))
    twice, _ = difference(plant, name, 2 * torque, torque_step(axis, 2 * torque))
    assert 1e-5 < scale < 1e-3, "the step moves the angles by ~1e-4 rad"
    assert once < 1e-4 * scale, f"{once:.3e} against a response of {scale:.3e}"
    assert abs(twice / once / 2 ** order - 1.0) < 0.05, f"order: {twice / once:.3f}"


def test_a_temperature_step_is_the_linear_response(plant, tmp_path):
    """δT from 0 to −0.05 K over the first step (a profile table), the panel's rows linear
    while every tether stays taut: the co-simulation is the linear response but for
    round-off, 1e-9 of it (measured 6e-12)."""
    table = tmp_path / "step.csv"
    nu = 2 * np.pi * H / PERIOD
    table.write_text(f"0.0,0.0\n{nu!r},-0.05\n6.0,-0.05\n{2 * np.pi!r},0.0\n",
                     encoding="utf-8")
    worst, scale = difference(plant, "Environment.temperature_difference", -0.05,
                              [f"delta_T.profile={str(table)!r}"])
    assert scale > 1e-3, "the step deflects the panel"
    assert worst < 1e-9 * scale, f"{worst:.3e} against a response of {scale:.3e} m"
