"""The controlled system (system.preset = "control") through the FMUs and monolithically.

The AttitudeController steps before the core and reads it. The strong scheme gives it the
attitude extrapolated to the step's end (the co-simulation's convention: an input given for a
step is its source's value at the end), the monolithic solve the core's values at the step's
start (orchestrator docs: a component that reads the core follows it by a step). The samples
differ by O(h θ̇), and so do the closed loops: first order in the step, which is what the test
measures — 1.4 % at h = 2 s, 0.7 % at h = 1 s over a tenth of an orbit of the Fig. 16 pair's
controlled run (measured 2026-12-22).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from orchestrator.scenario.file import load
from tests.runs import simulated

CONTROLLED = Path(__file__).resolve().parents[2] / "scenarios" / "control" / \
    "leo_thermal_controlled.toml"


def angles(solver: str, h: float) -> tuple[np.ndarray, np.ndarray]:
    sim = simulated(load(CONTROLLED, ["simulation.orbits=0.1", f"simulation.solver={solver!r}",
                                      f"simulation.step={h}"]))
    assert sim.result.complete
    torque = sim.records["AttitudeController.torque_y"]
    return np.column_stack([sim.records[f"Attitude.{a}"] for a in ("roll", "pitch", "yaw")]), \
        torque


def test_the_fmus_and_the_monolithic_solve_agree_to_first_order_in_the_step():
    """The relative difference of the angles is below 2 % at h = 2 s and halves at h = 1 s
    (a factor 2 ± 0.2); the controller's torque acts (≈ 1e5 N m at the release)."""
    differences = []
    for h in (2.0, 1.0):
        (fmus, torque), (mono, _) = angles("cosim", h), angles("monolithic", h)
        scale = np.max(np.abs(mono), axis=0)
        differences.append(np.max(np.abs(fmus - mono), axis=0) / scale)
        assert np.max(np.abs(torque)) > 1e4
    assert np.all(differences[0] < 0.02), differences[0]
    assert np.all(np.abs(differences[0] / differences[1] - 2.0) < 0.2), differences
