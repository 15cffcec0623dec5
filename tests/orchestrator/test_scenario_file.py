"""Scenario validation: every bad input names its key (or file) and value; good input maps
onto the physics inputs as documented."""

import pytest

from components.orbit import EARTH_RADIUS, GEO_RADIUS
from components.structure.params import StructureParams
from orchestrator.safety.errors import BadInput
from orchestrator.scenario.file import load, parse_override
from orchestrator.scenario.physics import STRUCTURE_KEYS
from orchestrator.scenario.schema import schema


def write(tmp_path, text, name="case.toml"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


BASE = '[scenario]\nkind = "equilibrium"\n'


def test_defaults_are_table1_and_leo(tmp_path):
    physics = load(write(tmp_path, BASE)).physics()
    assert physics.params == StructureParams(), "absent keys must take the Table 1 values"
    assert physics.orbit.radius == pytest.approx(EARTH_RADIUS + 500e3, rel=1e-12), \
        "the default orbit is the paper's LEO, 500 km"
    assert physics.delta_T == 0.0


def test_every_params_field_is_reachable():
    reached = {schema()[key].param for key in STRUCTURE_KEYS}
    fields = set(StructureParams.__dataclass_fields__)
    assert reached == fields, f"StructureParams fields without a scenario key: {fields - reached}"


def test_keys_map_onto_physics(tmp_path):
    path = write(tmp_path, BASE + '[panel]\njoints = "pinned"\nelements_per_subpanel = 2\n'
                 '[tethers]\ndiameter = 2e-4\n[orbit]\nradius = 42164.17e3\n'
                 '[thermal]\ndelta_T = -0.1\n[bus]\nmass = 1e5\n')
    physics = load(path).physics()
    assert (physics.params.joints, physics.params.elements_per_subpanel) == ("pinned", 2)
    assert physics.params.tether_diameter == 2e-4
    assert physics.params.bus_mass == 1e5
    assert physics.orbit.radius == GEO_RADIUS
    assert physics.delta_T == -0.1


@pytest.mark.parametrize("text, key, value", [
    (BASE + "[tethers]\ndiamter = 1e-3\n", "tethers.diamter", "0.001"),
    (BASE + "[tether]\ndiameter = 1e-3\n", "tether.diameter", "0.001"),
    (BASE + '[tethers]\ndiameter = "thick"\n', "tethers.diameter", "'thick'"),
    (BASE + "[panel]\nnx = 15.5\n", "panel.nx", "15.5"),
    (BASE + "[panel]\njoints = true\n", "panel.joints", "True"),
    (BASE + "[tethers]\ndiameter = -1e-3\n", "tethers.diameter", "-0.001"),
    (BASE + "[tethers]\ndiameter = 0.0\n", "tethers.diameter", "0.0"),
    (BASE + "[panel]\nsubpanel_size = 0\n", "panel.subpanel_size", "0.0"),
    (BASE + "[panel]\nnx = 0\n", "panel.nx", "0"),
    (BASE + "[thermal]\ndelta_T = nan\n", "delta_T.value", "nan"),
    (BASE + '[panel]\njoints = "glued"\n', "panel.joints", "'glued'"),
    ('[scenario]\nkind = "static"\n', "scenario.kind", "'static'"),
    (BASE + "[orbit]\naltitude = 5e5\nradius = 7e6\n", "orbit.radius", "7000000.0"),
    (BASE + "[orbit]\nradius = 1e6\n", "orbit.radius", "1000000.0"),
    (BASE + '[sweep]\nparameter = "tethers.diameter"\nvalues = [1e-3]\n', "sweep.parameter",
     "'tethers.diameter'"),
])
def test_bad_file_value_names_key_and_value(tmp_path, text, key, value):
    with pytest.raises(BadInput) as err:
        load(write(tmp_path, text))
    assert key in str(err.value) and value in str(err.value), str(err.value)


@pytest.mark.parametrize("override, key, value", [
    ("tethers.diameter=nan", "tethers.diameter", "nan"),
    ("tethers.diameter=-2e-4", "tethers.diameter", "-0.0002"),
    ("tethers.diameter=abc", "tethers.diameter", "'abc'"),
    ("panel.elements_per_subpanel=0", "panel.elements_per_subpanel", "0"),
    ("panel.colour=1", "panel.colour", "1"),
    ("delta_T.value=-5K", "delta_T.value", "-5K"),
])
def test_bad_override_names_key_and_value(tmp_path, override, key, value):
    with pytest.raises(BadInput) as err:
        load(write(tmp_path, BASE), [override])
    assert key in str(err.value) and value in str(err.value), str(err.value)


def test_missing_file_is_named(tmp_path):
    with pytest.raises(BadInput, match="nowhere.toml"):
        load(tmp_path / "nowhere.toml")


def test_invalid_toml_is_named(tmp_path):
    with pytest.raises(BadInput, match="case.toml"):
        load(write(tmp_path, "[scenario\nkind = 1\n"))


def test_override_is_parsed_as_toml_and_used(tmp_path):
    scenario = load(write(tmp_path, BASE + "[tethers]\ndiameter = 2.8e-3\n"),
                    ["tethers.diameter=2e-4", "panel.joints=pinned", 'scenario.name="thin"'])
    physics = scenario.physics()
    assert physics.params.tether_diameter == 2e-4, "--set must replace the file's value"
    assert physics.params.joints == "pinned", "a bare word is taken as a string"
    assert scenario.name == "thin"


def test_orbit_radius_override_replaces_altitude(tmp_path):
    scenario = load(write(tmp_path, BASE + "[orbit]\naltitude = 5e5\n"),
                    ["orbit.radius=42164.17e3"])
    assert scenario.physics().orbit.radius == GEO_RADIUS


def test_override_must_be_one_value():
    with pytest.raises(BadInput, match="delta_T.value"):
        parse_override("delta_T.value=1\nother = 2")
    with pytest.raises(BadInput, match="expected key=value"):
        parse_override("delta_T.value")


def test_sweep_values_are_checked_like_the_swept_key(tmp_path):
    text = ('[scenario]\nkind = "sweep"\n[sweep]\nparameter = "tethers.diameter"\n'
            "values = [1e-3, -1e-3]\n")
    with pytest.raises(BadInput) as err:
        load(write(tmp_path, text))
    assert "sweep.values[1]" in str(err.value) and "tethers.diameter" in str(err.value)
    assert "-0.001" in str(err.value)


def test_sweep_points_set_the_swept_key(tmp_path):
    text = ('[scenario]\nkind = "sweep"\n[sweep]\nparameter = "orbit.radius"\n'
            "values = [7e6, 42164.17e3]\n")
    scenario = load(write(tmp_path, text))
    radii = [point.physics().orbit.radius for _, point in scenario.sweep_points()]
    assert radii == [7e6, GEO_RADIUS], "a swept radius must replace the default altitude"
    assert scenario.values["sweep.analysis"] == "modes"


def test_sweep_only_over_numbers(tmp_path):
    text = ('[scenario]\nkind = "sweep"\n[sweep]\nparameter = "panel.joints"\n'
            'values = ["pinned"]\n')
    with pytest.raises(BadInput, match="panel.joints"):
        load(write(tmp_path, text))


SCENARIOS = __import__("pathlib").Path(__file__).resolve().parents[2] / "scenarios"
FIG19B = SCENARIOS / "paper" / "fig19b_dynamics_leo_thermal.toml"
FIG05 = SCENARIOS / "paper" / "fig05_modes_leo.toml"
SUN_PINNED = SCENARIOS / "sun" / "leo_pinned.toml"


@pytest.mark.parametrize("path, overrides, words", [
    # the paper's system has no Sun inputs to the Structure: its force was exactly 0
    (FIG19B, ["radiation.pressure='on'"],
     ("radiation.pressure = 'on': has no effect: none of Structure's inputs sun_x", )),
    (FIG19B, ["heat_balance.core_layers=4"],
     ("heat_balance.core_layers = 4: has no effect", "no Thermal component", "'sun' has one")),
    (FIG19B, ["heat.core_layers=4"], ("heat_balance.core_layers = 4: has no effect",)),
    (FIG05, ["heat_balance.core_conductance=10.0"],
     ("only a simulation's Thermal component reads [heat_balance]",)),
    (FIG05, ["radiation.pressure='on'"],
     ("only a simulation's Structure component reads [radiation]",)),
    (SUN_PINNED, ["radiation.pressure='off'", "radiation.top_absorbed_fraction=0.5"],
     ("radiation.top_absorbed_fraction = 0.5: has no effect while radiation.pressure = 'off'",)),
    (SUN_PINNED, ["system.disconnect=[['Environment.sun_x', 'Structure.sun_x']]"],
     ("radiation.pressure = 'on': would act on the start values of Structure's inputs sun_x",)),
])
def test_a_key_without_effect_is_refused_with_the_reason(path, overrides, words):
    with pytest.raises(BadInput) as error:
        load(path, overrides)
    for word in words:
        assert word in str(error.value), str(error.value)


def test_a_swept_key_without_effect_is_refused(tmp_path):
    """A modes sweep of the Thermal's conductance: every point the same modes."""
    path = write(tmp_path, '[scenario]\nkind = "sweep"\n[sweep]\nanalysis = "modes"\n'
                 'parameter = "heat_balance.core_conductance"\nvalues = [5.0, 50.0]\n')
    with pytest.raises(BadInput, match="heat_balance.core_conductance = 5.0: has no effect"):
        load(path)


@pytest.mark.parametrize("path, overrides, words", [
    # 450k DOFs passed the memory estimate; the statics then failed after a minute
    (FIG05, ["panel.nx=10000"], ("panel.nx = 10000", "450,045 DOFs, more than the 200,000")),
    # system.parameters bypassed the Structure's estimate
    (FIG19B, ["system.parameters={Structure={nx=100000}}"],
     ("component 'Structure'", "4,500,045 DOFs")),
    # the Thermal's periodic start: 567,698 sub-steps of 102 nodes an orbit, minutes each
    (SUN_PINNED, ["heat_balance.max_substep=0.01", "heat_balance.core_layers=100"],
     ("component 'Thermal'", "567,698 sub-steps of 102 nodes an orbit",
      "more than the 10,000,000 node-steps an orbit may take")),
])
def test_a_size_beyond_the_machine_is_refused_before_anything_is_built(path, overrides, words):
    with pytest.raises(BadInput) as error:
        load(path, overrides)
    for word in words:
        assert word in str(error.value), str(error.value)


def test_a_thermal_start_within_the_machine_is_accepted():
    load(SUN_PINNED, ["heat_balance.max_substep=0.01", "heat_balance.initial_temperatures="
                      "'steady'"])
    load(SUN_PINNED, ["heat_balance.core_layers=100"])
