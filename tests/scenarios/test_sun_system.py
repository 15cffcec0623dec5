"""The Sun in the coupled system (issue 13): the radiation pressure's attitude motion against
an independent rigid-body integration, the sun scenarios through the FMUs against the
monolithic solve of the same equations, their energy balance, and their bad input."""
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from components.attitude.dynamics import euler_angle_accelerations
from components.environment.model import Environment
from components.frames import dcm_BO
from components.orbit import GEO_RADIUS, CircularOrbit
from components.structure.params import StructureParams
from components.structure.radiation_pressure import ALUMINIUM_FACE, CELL_FACE, plate_force
from orchestrator.scenario import registry
from orchestrator.results.records import simulation_summary
from orchestrator.cli import main
from orchestrator.scenario.structure import describe
from orchestrator.scenario.file import load
from tests.runs import simulated

REPO = Path(__file__).resolve().parents[2]
FIG19B = REPO / "scenarios" / "paper" / "fig19b_dynamics_leo_thermal.toml"
SUN = REPO / "scenarios" / "sun"
TOY = REPO / "tests" / "toy"
ANGLES = ("roll", "pitch", "yaw")
PARAMS = StructureParams()
GEO = CircularOrbit(radius=GEO_RADIUS)
LEVER = PARAMS.bus_mass * PARAMS.tether_vertical_length / PARAMS.total_mass   # l_v m_b / M
SUN_LINKS = [[f"Environment.{s}", f"Structure.{s}"] for s in ("sun_x", "sun_y", "sun_z",
                                                                 "shadow_factor")]


def angles(run) -> np.ndarray:
    return np.column_stack([run.records[f"Attitude.{a}"] for a in ANGLES])


def flat_panel_torque(sun_B: np.ndarray) -> np.ndarray:
    """τ [N m] of the radiation pressure on the flat rigid panel (both faces, the default
    optics), acting at its centre l_v m_b / M below the mass centre (+z_B)."""
    force = sum(plate_force(sun_B, normal, optics, PARAMS.size_x * PARAMS.size_y)
                for normal, optics in ((np.array([0.0, 0.0, -1.0]), CELL_FACE),
                                       (np.array([0.0, 0.0, 1.0]), ALUMINIUM_FACE)))
    return np.cross([0.0, 0.0, LEVER], force)


def rigid_reference(times: np.ndarray) -> np.ndarray:
    """θ(t) [rad] of the rigid system of the paper's inertia at GEO, at rest in O at t = 0,
    under the gravity gradient and the flat panel's radiation torque, the Sun from the
    Environment's geometry (β = 0, noon at ν = π/2), by DOP853 to 1e-12."""
    env = Environment(altitude=GEO.altitude)
    inertia = np.diag(PARAMS.rigid_inertia)

    def rhs(t, y):
        env.initialize(t)                           # the Sun's place at t (no state)
        out = env.outputs()
        sun_B = dcm_BO(y[:3]) @ np.array([out["sun_x"], out["sun_y"], out["sun_z"]])
        torque = out["shadow_factor"] * flat_panel_torque(sun_B)
        return np.concatenate([y[3:], euler_angle_accelerations(y[:3], y[3:], inertia,
                                                                GEO.rate, torque)])

    solution = solve_ivp(rhs, (times[0], times[-1]), np.zeros(6), method="DOP853",
                         t_eval=times, rtol=1e-12, atol=1e-15)
    return solution.y[:3].T


def test_radiation_pressure_pitches_the_system_as_the_rigid_body_integrated_alone():
    """GEO, no δT, at rest at t0, the radiation pressure on: over half an orbit from ν = 0 to
    π the Sun goes from ahead to behind over the top face (dawn to dusk, no eclipse), and its
    in-plane force at the 176.7 m lever pitches the system to −7e-3 rad against the gravity
    gradient. The flexible system through the FMUs (strong coupling, steps of 20 s) against a
    rigid body of the same inertia under the flat panel's torque, integrated by scipy. The
    Structure holds over each step the pressure of the step's end Sun on the attitude of its
    start: measured 5.2e-5, 3.3e-5, 2.6e-5 of the largest pitch at steps of 40, 20, 10 s, first
    order toward ~2e-5, the flexible panel against the rigid body (holding the start's Sun
    instead gave 6.0e-3, 3.0e-3, 1.5e-3: the Sun turns by n h a step, the attitude by
    θ̇ h ~ 1e-6 rad). Bound 1e-4. β = 0 keeps roll and yaw at rest (the flat panel's torque is
    along y_B): both under 1e-6 of the pitch."""
    scenario = load(FIG19B, [f"orbit.radius={GEO_RADIUS!r}", "delta_T.profile='constant'",
                             "initial.rate_fraction=0.0", "radiation.pressure='on'",
                             "simulation.orbits=0.5", "simulation.step=20.0",
                             f"system.connections={SUN_LINKS!r}"])
    run = simulated(scenario, progress=False)
    assert run.result.complete and run.result.note is None
    ours = angles(run)
    reference = rigid_reference(np.asarray(run.times))
    largest = np.max(np.abs(reference[:, 1]))
    assert 6e-3 < largest < 8e-3, f"the pitch the closed form expects: {largest} rad"
    error = np.max(np.abs(ours[:, 1] - reference[:, 1])) / largest
    assert error < 1e-4, f"pitch {error:.2e} of its largest {largest:.3e} rad off the rigid body"
    assert np.max(np.abs(ours[:, [0, 2]])) < 1e-6 * largest


def sun_runs(*sets: str) -> dict:
    """The pin-jointed LEO panel with the Thermal component and the pressure, 0.1 orbit
    (114 steps), through the FMUs (strong coupling) and monolithically."""
    return {solver: simulated(load(SUN / "leo_pinned.toml", ["simulation.orbits=0.1",
                                                            f"simulation.solver={solver}",
                                                            *sets]), progress=False)
            for solver in ("cosim", "monolithic")}


@pytest.fixture(scope="module")
def runs():
    return sun_runs()


def test_the_radiation_pressure_through_the_fmus_is_the_monolithic_solve():
    """With the Thermal component's δT but not its view of the attitude (its angle inputs
    unconnected), both solve the same equations, the pressure held over each step alike:
    measured 1.7e-17 rad on angles of 5e-4; bound 1e-12 (the strong scheme's linearisation,
    test_strong_coupling)."""
    blind = [[f"Attitude.{a}", f"Thermal.{a}"] for a in ANGLES]
    cosim, mono = sun_runs(f"system.disconnect={blind!r}").values()
    assert cosim.result.complete and mono.result.complete and cosim.result.note is None
    assert np.max(np.abs(angles(cosim) - angles(mono))) < 1e-12
    assert np.max(np.abs(cosim.records["Structure.radiation_torque_y"])) > 500.0


def test_the_sun_scenario_through_the_fmus_follows_the_monolithic_solve(runs):
    """The scenario as it is: the Thermal reads the attitude, and the two solves give it
    different views of it — the co-simulation steps it before the core with the angles
    extrapolated to the step's end, the monolithic solve with the core's values at the
    step's start, θ̇ h ≈ 5e-6 rad behind —, so δT differs by up to 4.2e-4 K (of a swing of
    10 K) and the angles by 5.7e-9 rad (measured); bound 5e-8 rad."""
    cosim, mono = runs["cosim"], runs["monolithic"]
    assert cosim.result.complete and mono.result.complete and cosim.result.note is None
    delta_T = cosim.records["Thermal.temperature_difference"]
    assert np.ptp(delta_T) > 5.0, "δT moves by kelvins over the run"
    assert np.max(np.abs(delta_T - mono.records["Thermal.temperature_difference"])) < 1e-3
    assert np.max(np.abs(angles(cosim) - angles(mono))) < 5e-8


def test_the_sun_scenario_keeps_its_energy_balance(runs):
    """E − E0 = W − D with the radiation pressure's work in the Structure's load work (exact
    for the held load on the panel, the trapezoid on the angles): over the orbit's first
    tenth 4.4 mJ against energies of 9.3 MJ (the thermal load's potential on panels that
    curve freely at their pins), 4e-10; bound 1e-8 (a whole orbit, with tethers going
    slack inside steps: 1.9e-8)."""
    for solver, run in runs.items():
        balance = simulation_summary(run)["energy_balance"]
        assert balance["residual_rel"] < 1e-8, f"{solver}: {balance}"


@pytest.fixture
def paper_thermal():
    """The toy thermal model of the paper's profile (tests/toy/paper_thermal), registered for
    one test."""
    sys.path.insert(0, str(TOY))
    from paper_thermal_entry import ENTRY

    registry.register(ENTRY)
    yield ENTRY
    registry.unregister(ENTRY.name)
    sys.path.remove(str(TOY))


def test_the_sun_machinery_with_the_papers_profile_is_fig19b(paper_thermal, tmp_path):
    """The original panel's sun scenario with the radiation pressure off and, in the Thermal's
    place, every connection kept, a component that outputs the paper's Fig. 16 profile of the
    true anomaly the Sun's direction gives: the new component in place of the prescribed
    profile changes nothing when it computes the same δT. One orbit through the FMUs against
    fig19b's: δT equal to 1e-14 K (the anomaly through atan2 of the Sun's direction, not
    ν0 + n t), the angles to 1e-9 rad (round-off carried through the slack switching; measured
    below 1e-12). The scenario's [heat_balance] goes: no Thermal reads it here."""
    original = tmp_path / "leo_original.toml"
    text = (SUN / "leo_original.toml").read_text()
    original.write_text(text.replace("[heat_balance]\ncore_conductance = 50.0", ""))
    sun = simulated(load(original, [
        "simulation.orbits=1", "radiation.pressure='off'",
        "system.components={Thermal='PaperThermal'}"]), progress=False)
    paper = simulated(load(FIG19B, ["simulation.orbits=1"]), progress=False)
    assert sun.result.complete and paper.result.complete
    delta_T = sun.records["Thermal.temperature_difference"]
    assert np.max(np.abs(delta_T - paper.records["Environment.temperature_difference"])) < 1e-14
    assert np.ptp(delta_T) > 8.0, "the profile's swing, −5 … +4 K"
    assert np.max(np.abs(angles(sun) - angles(paper))) < 1e-9
    assert np.array_equal(sun.records["Structure.slack_count"],
                          paper.records["Structure.slack_count"])


def test_the_original_panel_in_the_sun_has_no_stable_start(tmp_path, capsys):
    """The continuous panel at the δT the Sun gives at dawn (−7.2 K with the honeycomb core's
    8.24 W/(m² K); the scenario's 50 gives the paper's ±5 K) has no stable equilibrium —
    the pin joints of Section 5 do: the run says why and stops at t0, exit 1, its summary
    kept."""
    out = tmp_path / "original"
    code = main(["run", str(SUN / "leo_original.toml"), "--set", "simulation.orbits=0.01",
                 "--set", "heat_balance.core_conductance=8.24", "--out", str(out)])
    assert code == 1
    assert "is a saddle, not a minimum of the potential energy" in capsys.readouterr().err
    assert (out / "summary.json").is_file()


@pytest.mark.parametrize("setting, words", [
    ("radiation.pressure='yes'", ("radiation.pressure = 'yes'", "off, on")),
    ("radiation.top_specular_fraction=0.2",
     ("radiation.top_absorbed_fraction + radiation.top_specular_fraction", "must be <= 1")),
    ("radiation.bottom_absorbed_fraction=-0.1", ("radiation.bottom_absorbed_fraction", "[0, 1]")),
    ("sun.beta_angle=2.0", ("sun.beta_angle = 2.0", "must be in")),
    ("sun.beta_angle=-1.6", ("sun.beta_angle = -1.6", "must be in")),
    ("heat_balance.top_absorptance=-0.1", ("heat_balance.top_absorptance = -0.1", "[0, 1]")),
    ("heat_balance.bottom_emissivity=-0.5",
     ("heat_balance.bottom_emissivity = -0.5", "[0.001, 1]")),
    ("heat_balance.core_conductance=0.0",
     ("heat_balance.core_conductance = 0.0", "must be in (0, 1e+06]")),
    ("heat_balance.core_conductance=-3.0",
     ("heat_balance.core_conductance = -3.0", "must be in (0, 1e+06]")),
    # 1e30 ended in 'float division by zero', a tiny emissivity likewise (issue 22)
    ("heat_balance.core_conductance=1e30",
     ("heat_balance.core_conductance = 1e+30", "must be in (0, 1e+06]")),
    ("heat_balance.top_emissivity=1e-300", ("heat_balance.top_emissivity = 1e-300", "[0.001, 1]")),
    ("heat_balance.core_layers=100000000",
     ("heat_balance.core_layers = 100000000", "must be in [0, 100]")),
    ("system.preset='moon'", ("system.preset = 'moon'", "paper, sun")),
    # a rule only the component's constructor knows, checked when the scenario is validated
    ("system.parameters={Attitude={Ixx=0.0}}", ("Ixx = 0.0 kg m2", "must be > 0")),
])
def test_bad_sun_keys_are_bad_input(tmp_path, capsys, setting, words):
    out = tmp_path / "never"
    assert main(["run", str(SUN / "leo_pinned.toml"), "--set", setting, "--out", str(out)]) == 2
    message = capsys.readouterr().err
    for word in words:
        assert word in message, f"{word!r} not in {message!r}"
    assert not out.exists()


def test_the_sun_preset_is_the_papers_system_with_the_thermal_component():
    """``preset = "sun"``: the Thermal between the Environment and the core (so it steps
    before the core, as the monolithic solve steps it), the paper's connections but the
    Environment's δT, and the Thermal's and the Sun's."""
    description = describe(load(SUN / "leo_pinned.toml"))
    assert list(description.elements) == ["Environment", "Thermal", "Attitude", "Structure"]
    pairs = {(c.source, c.target) for c in description.connections}
    paper = {(c.source, c.target) for c in registry.DEFAULT_CONNECTIONS}
    assert paper - pairs == {("Environment.temperature_difference",
                              "Structure.temperature_difference")}
    assert ("Thermal.temperature_difference", "Structure.temperature_difference") in pairs
    assert {("Environment.sun_y", "Structure.sun_y"), ("Attitude.yaw", "Thermal.yaw"),
            ("Environment.orbit_radius", "Thermal.orbit_radius")} <= pairs
    assert len(pairs) == len(description.connections) == len(paper) - 1 + 1 + 6 + 3 + 4
