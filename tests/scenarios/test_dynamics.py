"""The SSPS dynamics: co-simulation of the three FMUs against the monolithic solve."""
import numpy as np
import pytest

from orchestrator.scenario.file import load
from tests.runs import simulated

BASE = """
[scenario]
kind = "simulate"
name = "dynamics_check"
[delta_T]
profile = "{profile}"
[simulation]
orbits = {orbits}
"""


def run(tmp_path, profile="paper", orbits=0.1, **sets):
    path = tmp_path / "dynamics.toml"
    path.write_text(BASE.format(profile=profile, orbits=orbits))
    scenario = load(path, [f"{k.replace('__', '.')}={v!r}" if isinstance(v, str)
                           else f"{k.replace('__', '.')}={v}" for k, v in sets.items()])
    result = simulated(scenario, progress=False)
    assert result.result.complete, result.result.error
    return result


def angles(result):
    return np.column_stack([result.records[f"Attitude.{a}"] for a in ("roll", "pitch", "yaw")])


@pytest.fixture(scope="module")
def monolithic(tmp_path_factory):
    return run(tmp_path_factory.mktemp("mono"), simulation__solver="monolithic")


def test_iterative_cosimulation_equals_the_monolithic_solve(tmp_path, monolithic):
    """0.1 orbit with the Fig. 16 δT (slack tethers switching): both solve the same Newmark
    equations, so once the interface residual is below 1e-9 (relative torque) the angles agree
    to round-off amplified by the slack switching — 1e-9 rad bounds it (measured ~1e-15)."""
    cosim = run(tmp_path, simulation__solver="cosim", simulation__algorithm="iterative")
    assert np.array_equal(cosim.times, monolithic.times)
    difference = np.max(np.abs(angles(cosim) - angles(monolithic)))
    assert difference < 1e-9, f"co-simulation differs from monolithic by {difference:.3e} rad"
    assert cosim.result.max_interface_residual < 1e-8
    assert np.max(monolithic.records["Structure.slack_count"]) > 0, "slack must be exercised"


@pytest.mark.parametrize("algorithm", ["jacobi", "gauss-seidel"])
def test_non_iterative_schemes_are_stable_at_the_default_step(tmp_path, monolithic, algorithm):
    """One pass per step with linearly extrapolated inputs: a consistent, second-order coupling
    error, not an instability. Over 0.1 orbit it stays below 1 % of the motion (the angles are
    ~1e-4 rad, the errors measured ~1e-7 rad)."""
    cosim = run(tmp_path, simulation__solver="cosim", simulation__algorithm=algorithm)
    error = np.max(np.abs(angles(cosim) - angles(monolithic)))
    scale = np.max(np.abs(angles(monolithic)))
    print(f"{algorithm}: max angle error {error:.3e} rad of {scale:.3e} rad")
    assert error < 1e-2 * scale, f"{algorithm}: error {error:.3e} rad vs motion {scale:.3e} rad"


def test_energy_is_conserved_without_damping_and_thermal_input(tmp_path):
    """No damping, no δT: Newmark average acceleration conserves the linear Eq. (2) energy
    exactly; the nonlinear rigid attitude adds an O((ωh)² θ²) wobble. Relative to the
    equilibrium's energy the bound is 1e-6 (the issue's), over a quarter orbit here."""
    result = run(tmp_path, profile="constant", orbits=0.25, simulation__solver="monolithic",
                 panel__damping_ratio=0.0)
    energy = result.records["energy"]
    drift = np.max(np.abs(energy - energy[0])) / np.max(np.abs(energy))
    assert drift < 1e-6, f"energy drift {drift:.2e}"
