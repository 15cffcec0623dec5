"""Swap a subsystem: the quaternion Attitude FMU in place of the default, in Fig. 19(b)'s run.

``simulation.attitude_fmu`` replaces the Attitude FMU by another file with the same ports; the
system instantiates it under the slave name ``Attitude`` (its model identifier is
``AttitudeQuaternion``). Both runs use freshly built FMUs of the current sources.
"""
import math

import numpy as np
import pytest

from components.orbit import CircularOrbit
from components.structure.params import StructureParams
from orchestrator.run.fmus import build_fmus
from orchestrator.scenario.file import load
from tests.runs import simulated

SCENARIO = "scenarios/paper/fig19b_dynamics_leo_thermal.toml"
ORBITS = 0.1
STEP = 5.0                       # [s] the scenario's communication step and max_substep
AXES = ("roll", "pitch", "yaw")


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    return build_fmus(tmp_path_factory.mktemp("fmus"))


def run(fmus, attitude_fmu=None, orbits=ORBITS, *extra):
    sets = [f"simulation.orbits={orbits}", f"simulation.fmu_dir={str(fmus['Attitude'].parent)!r}",
            *extra]
    if attitude_fmu is not None:
        sets.append(f"simulation.attitude_fmu={str(attitude_fmu)!r}")
    result = simulated(load(SCENARIO, sets), progress=False)
    assert result.result.complete, result.result.error
    return result


def angles(result):
    return np.column_stack([result.records[f"Attitude.{a}"] for a in AXES])


def newmark_phase_error_bound(amplitude: float, duration: float) -> float:
    """The default's own time-discretisation error [rad] on librations of ``amplitude`` [rad]
    after ``duration`` [s]: relative frequency error (omega h)^2 / 12 at the fastest rigid
    libration omega (the coupled roll root of README.md's characteristic equation), times the
    phase omega t it accumulates, times the amplitude."""
    ix, iy, iz = StructureParams().rigid_inertia
    n = CircularOrbit.from_altitude(500e3).rate
    k1, k3 = (iy - iz) / ix, (iy - ix) / iz
    fastest = n * math.sqrt(max(np.roots([1.0, -(1 + 3 * k1 + k1 * k3), 4 * k1 * k3])))
    return (fastest * STEP) ** 2 / 12 * fastest * duration * amplitude


def test_swapped_attitude_fmu_follows_the_default_trajectory(fmus):
    """The variant integrates (q_BO, omega_BI) by RK4 (error ~1e-13 rad over an orbit); the
    default's implicit Newmark has the phase error of newmark_phase_error_bound (measured 4.4e-8
    rad over one orbit alone, 1/10 of it here). So the two differ by the default's own error:
    assert it is below twice that estimate (5e-9 rad for 0.1 orbit; measured 4.9e-9)."""
    default = run(fmus)
    swapped = run(fmus, fmus["AttitudeQuaternion"])
    assert np.array_equal(default.times, swapped.times), "the same communication grid"
    assert swapped.result.max_interface_residual < 1e-8, "the coupling converged with the variant"
    motion = np.abs(angles(default)).max()
    bound = 2 * newmark_phase_error_bound(motion, default.times[-1])
    difference = np.abs(angles(swapped) - angles(default)).max(axis=0)
    print(f"swap difference per axis {difference} rad; bound {bound:.2e} rad "
          f"on {motion:.2e} rad of motion")
    assert motion > 1e-4, f"the run must move ({motion:.2e} rad)"
    assert np.all(difference < bound), \
        f"swapped Attitude differs by {difference} rad (bound {bound:.2e} rad)"
    assert np.all(difference > 0), "the swap must actually run the other integrator"


@pytest.mark.slow
def test_swapped_attitude_matches_the_default_to_1e8_over_one_orbit(fmus):
    """The issue's bound, 1e-8 rad over one orbit, needs the default's own error below it.
    Newmark is second order: the difference measured 2.5e-5 rad with the torque held over
    sub-steps (first order; now ramped like the variant's), then 2.4e-8 rad at 1 s and
    6.0e-9 rad at 0.5 s sub-steps (4 × per halving: it is the default's own error). So 0.5 s
    attitude sub-steps, the communication step staying 5 s."""
    substep = "simulation.attitude_substep=0.5"
    default = run(fmus, None, 1.0, substep)
    swapped = run(fmus, fmus["AttitudeQuaternion"], 1.0, substep)
    difference = np.abs(angles(swapped) - angles(default)).max(axis=0)
    print(f"one orbit, 0.5 s attitude sub-steps: swap difference per axis {difference} rad")
    assert np.all(difference < 1e-8), f"swapped Attitude differs by {difference} rad"
    assert np.abs(angles(default)).max() > 1e-3, "the run must move"
