"""The paper scenarios: each file validates and sets what its figure needs; the reproduction
(slow) runs them all and writes the report."""
import json
import math

import pytest

from components.orbit import EARTH_RADIUS, GEO_RADIUS
from orchestrator.report.published import PUBLISHED
from orchestrator.report.reproduce import PAPER_SCENARIOS, reproduce
from tests.runs import run_scenario
from orchestrator.scenario.file import load

LEO_RADIUS = EARTH_RADIUS + 500e3
PAPER = sorted(PAPER_SCENARIOS.glob("*.toml"))
#            name: (kind, tether diameter [m], orbit radius [m], delta_T [K], joints)
EXPECTED = {
    "fig05_modes_leo": ("modes", 2.8e-3, LEO_RADIUS, 0.0, "continuous"),
    "fig06_modes_geo": ("modes", 2.8e-3, GEO_RADIUS, 0.0, "continuous"),
    "fig07_diameter_sweep_leo": ("sweep", None, LEO_RADIUS, 0.0, "continuous"),
    "fig07_diameter_sweep_geo": ("sweep", None, GEO_RADIUS, 0.0, "continuous"),
    "fig08_modes_leo_thin": ("modes", 2e-4, LEO_RADIUS, 0.0, "continuous"),
    "fig09_modes_geo_thin": ("modes", 2e-4, GEO_RADIUS, 0.0, "continuous"),
    "fig12_modes_leo_thermal": ("modes", 2.8e-3, LEO_RADIUS, -5.0, "continuous"),
    "fig15_modes_geo_thermal": ("modes", 2.8e-3, GEO_RADIUS, -0.1, "continuous"),
    "fig21_modes_leo_pinned_thermal": ("modes", 2.8e-3, LEO_RADIUS, -5.0, "pinned"),
    "fig19a_dynamics_leo": ("simulate", 2.8e-3, LEO_RADIUS, 0.0, "continuous"),
    "fig19b_dynamics_leo_thermal": ("simulate", 2.8e-3, LEO_RADIUS, 0.0, "continuous"),
    "fig22_dynamics_leo_pinned_thermal": ("simulate", 2.8e-3, LEO_RADIUS, 0.0, "pinned"),
    "fig17_amplitude_sweep_leo": ("sweep", 2.8e-3, LEO_RADIUS, 0.0, "continuous"),
}
DYNAMICS = {  # name: (thermal profile, solver)
    "fig19a_dynamics_leo": ("constant", "cosim"),
    "fig19b_dynamics_leo_thermal": ("paper", "cosim"),
    "fig22_dynamics_leo_pinned_thermal": ("paper", "cosim"),
    "fig17_amplitude_sweep_leo": ("paper", "monolithic"),
}


@pytest.mark.parametrize("name", sorted(DYNAMICS))
def test_dynamics_scenarios_run_ten_orbits_from_small_rates(name):
    """Table 2's 10 % rates contradict Fig. 19's scale; the files use 0.1 % and say why."""
    scenario = load(PAPER_SCENARIOS / f"{name}.toml")
    profile, solver = DYNAMICS[name]
    v = scenario.values
    assert v["delta_T.profile"] == profile and v["simulation.solver"] == solver
    assert v["simulation.orbits"] == 10 and v["simulation.step"] == 5.0
    assert v["initial.rate_fraction"] == 1e-3
    assert "Table 2" in (PAPER_SCENARIOS / f"{name}.toml").read_text()


def test_the_paper_scenarios_are_all_there():
    assert sorted(p.stem for p in PAPER) == sorted(EXPECTED), "scenarios/paper/ file set"
    assert sorted(PUBLISHED) == sorted(EXPECTED), "every paper scenario has published values"


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_paper_scenario_sets_its_figure(name):
    scenario = load(PAPER_SCENARIOS / f"{name}.toml")
    kind, diameter, radius, delta_T, joints = EXPECTED[name]
    physics = scenario.physics()
    assert scenario.name == name and scenario.kind == kind
    assert "Fig." in scenario.description, "the description names the figure"
    assert physics.orbit.radius == pytest.approx(radius, rel=1e-12)
    assert physics.delta_T == delta_T and physics.params.joints == joints
    if diameter is not None:
        assert physics.params.tether_diameter == diameter


@pytest.mark.parametrize("name", ["fig07_diameter_sweep_leo", "fig07_diameter_sweep_geo"])
def test_diameter_sweep_is_log_spaced_over_fig7_range(name):
    scenario = load(PAPER_SCENARIOS / f"{name}.toml")
    values = scenario.values["sweep.values"]
    assert scenario.values["sweep.parameter"] == "tethers.diameter"
    assert values[0] == 1e-4 and values[-1] == 1e-2 and len(values) == 13
    steps = [math.log10(b / a) for a, b in zip(values, values[1:])]
    # Values are written to four digits, so each decade step is 1/6 to about 1e-4.
    assert all(abs(s - 1 / 6) < 2e-4 for s in steps), steps


def test_default_scenario_equilibrium_carries_the_tidal_load(tmp_path):
    """Mapping check: the tethers carry 3n² μ_r l_v in total (6.82 kN at LEO) to 0.1 %
    (docs/physics.md), which needs the scenario's orbit rate and masses to reach the physics."""
    scenario = load(PAPER_SCENARIOS.parent / "equilibrium_leo.toml")
    physics = scenario.physics()
    summary = run_scenario(scenario, tmp_path)
    p = physics.params
    expected = 3 * physics.orbit.rate ** 2 * p.reduced_mass * p.tether_vertical_length
    total = summary["equilibrium"]["total_tether_force_N"]
    assert total == pytest.approx(expected, rel=1e-3), f"{total} N against {expected} N"
    assert json.loads((tmp_path / "summary.json").read_text())["equilibrium"] == \
        summary["equilibrium"]


@pytest.mark.slow
def test_reproduce_writes_the_report(tmp_path):
    # the ten-orbit dynamics take minutes: a fortieth of an orbit exercises their pipeline
    assert reproduce(tmp_path, ["simulation.orbits=0.025"]), "every paper scenario must run"
    report = (tmp_path / "report.md").read_text(encoding="utf-8")
    for name in EXPECTED:
        assert f"## {name}" in report, name
        assert (tmp_path / name / "summary.json").is_file(), name
    for line in report.splitlines():
        if line.startswith("!["):
            figure = line.split("(")[1].rstrip(")")
            assert (tmp_path / figure).is_file(), f"report links a missing figure {figure}"
    sweep = json.loads((tmp_path / "fig07_diameter_sweep_leo" / "summary.json").read_text())
    unstable = [p["value"] for p in sweep["sweep"]["points"] if "error" in p]
    assert unstable == [1e-4], "only 1e-4 m lies below the LEO limit of about 1.39e-4 m"
