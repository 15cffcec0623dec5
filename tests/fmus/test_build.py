"""The built FMUs: valid model descriptions with units and a complete ModelStructure."""
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from fmus.build import NAMES, build_fmus, is_up_to_date, sources_of


@pytest.mark.parametrize("name", NAMES)
def test_fmpy_validates(fmu_paths, name):
    problems = validate_fmu(str(fmu_paths[name]))
    assert problems == [], f"{name}.fmu: fmpy.validate_fmu reports {problems}"


@pytest.mark.parametrize("name", NAMES)
def test_units_and_state_flags(fmu_paths, name):
    md = read_model_description(str(fmu_paths[name]))
    units = {u.name for u in md.unitDefinitions}
    reals = [v for v in md.modelVariables if v.type == "Real"]
    assert all(v.unit in units for v in reals), f"{name}: a Real variable lacks a defined unit"
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    outputs = {v.name for v in md.modelVariables if v.causality == "output"}
    assert {u.variable.name for u in md.outputs} == outputs
    assert {u.variable.name for u in md.initialUnknowns} == outputs


def test_up_to_date_fmus_are_not_rebuilt(fmu_paths):
    mtimes = {n: p.stat().st_mtime for n, p in fmu_paths.items()}
    assert all(is_up_to_date(p, sources_of(n)) for n, p in fmu_paths.items())
    again = build_fmus(next(iter(fmu_paths.values())).parent)
    assert {n: p.stat().st_mtime for n, p in again.items()} == mtimes, "an FMU was rebuilt"
