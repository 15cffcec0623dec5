"""The 10-orbit dynamics against the paper (qualitative, docs/physics.md) and the co-simulation
against the monolithic solve over one orbit and, statistically, over ten. Slow: minutes."""
import numpy as np
import pytest

from orchestrator.report.reproduce import PAPER_SCENARIOS
from orchestrator.scenario.file import load
from orchestrator.results.records import simulation_summary
from tests.runs import simulated

pytestmark = pytest.mark.slow


def run(name, *overrides):
    scenario = load(PAPER_SCENARIOS / f"{name}.toml", list(overrides))
    result = simulated(scenario, progress=False)
    assert result.result.complete, result.result.error
    return result, simulation_summary(result)


@pytest.fixture(scope="module")
def runs():
    """The paper's runs on the monolithic solver, and the pinned panel without δT."""
    mono = "simulation.solver=monolithic"
    return {
        "19a": run("fig19a_dynamics_leo", mono),
        "19b": run("fig19b_dynamics_leo_thermal", mono),
        "22": run("fig22_dynamics_leo_pinned_thermal", mono),
        "22_no_dT": run("fig22_dynamics_leo_pinned_thermal", mono, 'delta_T.profile="constant"'),
    }


def angles(result):
    return np.column_stack([result.records[f"Attitude.{a}"] for a in ("roll", "pitch", "yaw")])


def test_without_thermal_input_the_angles_stay_within_fig19a(runs):
    s = runs["19a"][1]
    assert max(s["max_abs_rad"].values()) < 0.01, s["max_abs_rad"]
    assert s["max_slack_count"] == 0


def test_thermal_input_slackens_most_tethers_and_excites_the_attitude(runs):
    """Fig. 19(b): most tethers slack; pitch excited to the 1e-2 rad order; roll and yaw grow
    beyond their motion without δT (the same initial rates)."""
    s, free = runs["19b"][1], runs["19a"][1]
    assert s["max_slack_count"] > 120, "most of the 240 tethers go slack"
    assert 3e-3 < s["max_abs_rad"]["pitch"] < 3e-2
    assert s["max_abs_rad"]["roll"] > 1.5 * free["max_abs_rad"]["roll"]
    assert s["max_abs_rad"]["yaw"] > free["max_abs_rad"]["yaw"]


def test_pinned_panel_keeps_every_tether_taut_and_small_induced_angles(runs):
    """Fig. 22: the thermally induced motion — the difference from the same run without δT —
    stays below 2e-3 rad, and no tether slackens."""
    (thermal, s), (free, _) = runs["22"], runs["22_no_dT"]
    assert s["max_slack_count"] == 0
    induced = np.max(np.abs(angles(thermal) - angles(free)))
    assert induced < 2e-3, f"thermally induced angle {induced:.3e} rad"


def test_induced_angle_grows_with_the_thermal_amplitude():
    """Fig. 17 at three amplitudes: the largest pitch over 10 orbits grows with the amplitude."""
    peaks = [run("fig19b_dynamics_leo_thermal", "simulation.solver=monolithic",
                 f"delta_T.amplitude={a}")[1]["max_abs_rad"]["pitch"] for a in (0.2, 0.6, 1.0)]
    assert peaks[0] < peaks[1] < peaks[2], peaks


def test_cosimulation_equals_monolithic_over_one_orbit_with_thermal_input():
    """The issue's check: one LEO orbit with δT, iterative scheme at the default 5 s step,
    below 1e-6 rad (measured ~1e-15 rad over 0.1 orbit; slack switching amplifies round-off
    about tenfold per orbit, so one orbit stays far below the bound)."""
    one = "simulation.orbits=1"
    cosim, _ = run("fig19b_dynamics_leo_thermal", one)
    mono, _ = run("fig19b_dynamics_leo_thermal", one, "simulation.solver=monolithic")
    difference = np.max(np.abs(angles(cosim) - angles(mono)))
    assert difference < 1e-6, f"{difference:.3e} rad"


def test_energy_is_conserved_over_one_orbit_without_damping_and_thermal_input():
    """No damping, no δT, one orbit: the energy balance's residual is the drift, below 1e-6
    of the energy (the issue's bound)."""
    _, s = run("fig19a_dynamics_leo", "simulation.orbits=1", "simulation.solver=monolithic",
               "panel.damping_ratio=0.0")
    balance = s["energy_balance"]
    assert balance["work_J"] == balance["dissipated_J"] == 0.0
    assert balance["residual_rel"] < 1e-6, balance


def test_ten_orbit_cosimulation_matches_monolithic_statistics(runs):
    """Over ten orbits the slack switching makes trajectories diverge (chaos); robust
    statistics must agree: max slack count within 5 tethers, max deflection and the pitch
    envelope (thermally forced, measured equal to 1e-6) within 20 %. Roll and yaw are the
    paper's "divergent tendencies": their 10-orbit maxima are not robust — two correct runs
    whose initial states differed by 1e-7 gave yaw maxima of 4.0e-3 and 7.7e-3 rad — so they
    are held to an absolute 5e-3 rad, half the figure's scale."""
    _, co = run("fig19b_dynamics_leo_thermal")
    mono = runs["19b"][1]
    assert abs(co["max_slack_count"] - mono["max_slack_count"]) <= 5
    assert co["max_w_m"] == pytest.approx(mono["max_w_m"], rel=0.2)
    assert co["max_abs_rad"]["pitch"] == pytest.approx(mono["max_abs_rad"]["pitch"], rel=0.2)
    for axis in ("roll", "yaw"):
        gap = abs(co["max_abs_rad"][axis] - mono["max_abs_rad"][axis])
        assert gap < 5e-3, f"{axis}: envelopes {co['max_abs_rad'][axis]:.3e} and " \
            f"{mono['max_abs_rad'][axis]:.3e} rad"


@pytest.mark.parametrize("algorithm, extrapolation", [("jacobi", "zoh"),
                                                      ("gauss-seidel", "linear")])
def test_non_iterative_schemes_stay_stable_over_one_orbit(algorithm, extrapolation):
    """One pass per step (the defaults of ``extrapolation = auto``) over a whole orbit with
    slack switching: bounded, and close to the monolithic motion (error reported)."""
    one = "simulation.orbits=1"
    co, _ = run("fig19b_dynamics_leo_thermal", one, f"simulation.algorithm={algorithm}",
                f"simulation.extrapolation={extrapolation}")
    mono, _ = run("fig19b_dynamics_leo_thermal", one, "simulation.solver=monolithic")
    error = np.max(np.abs(angles(co) - angles(mono)))
    scale = np.max(np.abs(angles(mono)))
    print(f"{algorithm}/{extrapolation}: max angle error {error:.3e} rad of {scale:.3e} rad")
    assert error < 0.1 * scale, f"{error:.3e} rad vs motion {scale:.3e} rad"
