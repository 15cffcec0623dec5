"""The built FMUs: valid model descriptions with units and a complete ModelStructure."""
import pytest
from fmpy import read_model_description
from fmpy.fmi2 import fmi2Error
from fmpy.validation import validate_fmu

from fmus.build import is_up_to_date, sources_of
from orchestrator.run.fmus import build_fmus
from orchestrator.scenario.registry import entries

NAMES = tuple(entries())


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


@pytest.mark.parametrize("name", NAMES)
def test_min_and_max_are_the_ports_ranges(fmu_paths, name):
    """Every finite end of a port's range is the variable's min or max (FMI's closed bounds),
    and every start lies within them (fmpy's validation checks that too)."""
    md = read_model_description(str(fmu_paths[name]))
    ports = {p.name: p for p in entries()[name].component.PORTS}
    for v in md.modelVariables:
        rule = ports[v.name].range
        if v.type not in ("Real", "Integer") or rule is None:
            assert v.min is None and v.max is None, f"{name}.{v.name}"
            continue
        for end, bound in ((rule.low, v.min), (rule.high, v.max)):
            if abs(end) == float("inf") or (v.type == "Integer" and abs(end) > 2 ** 31 - 1):
                assert bound is None, f"{name}.{v.name}"
            else:
                assert float(bound) == end, f"{name}.{v.name}: {bound} for {end}"
        if v.start is not None:
            start = float(v.start)
            assert (v.min is None or float(v.min) <= start) and \
                   (v.max is None or start <= float(v.max)), f"{name}.{v.name}"


def test_up_to_date_fmus_are_not_rebuilt(fmu_paths):
    mtimes = {n: p.stat().st_mtime for n, p in fmu_paths.items()}
    assert all(is_up_to_date(p, sources_of(entries()[n].fmu_script)) for n, p in fmu_paths.items())
    again = build_fmus(next(iter(fmu_paths.values())).parent)
    assert {n: p.stat().st_mtime for n, p in again.items()} == mtimes, "an FMU was rebuilt"


def _initializing(path, log_name):
    """A ``Driver`` instance of ``path`` left in initialization mode."""
    from fmi_driver import Driver

    d = Driver(path, log_name)
    d.fmu.setupExperiment(startTime=0.0)
    d.fmu.enterInitializationMode()
    return d


def test_outputs_in_initialization_mode_follow_parameters_and_inputs(fmu_paths, monkeypatch):
    """FMI 2: a get in initialization mode reflects what was set; rebuild only on a change."""
    import fmus.facade

    constructions = []
    construct = fmus.facade.ComponentSlave._construct
    monkeypatch.setattr(fmus.facade.ComponentSlave, "_construct",
                        lambda self: constructions.append(self.instance_name) or construct(self))
    env = _initializing(fmu_paths["Environment"], "env")
    att = _initializing(fmu_paths["Attitude"], "att")
    try:
        low, = env.get("orbit_rate")
        assert low > 1e-3, "orbit_rate in initialization mode is still its start value 0"
        assert env.get("orbit_rate") == [low]
        env.set(altitude=2_000e3)
        high, = env.get("orbit_rate")
        assert 0.0 < high < low
        att.set(torque_y=1e-3)
        assert att.get("pitch_acceleration")[0] > 0.0, "the input set in init mode is ignored"
        env.fmu.exitInitializationMode()
        att.fmu.exitInitializationMode()
        assert env.get("orbit_rate") == [high]
        if constructions:   # the FMUs share this process's fmus.facade (built in this session)
            assert constructions == ["env", "env", "att"], "constructed without a change"
        assert env.log == [] and att.log == []
    finally:
        env.close()
        att.close()


def test_failed_construction_in_initialization_mode_is_silent_until_exit(fmu_paths):
    d = _initializing(fmu_paths["Structure"], "structure")
    try:
        d.set(tether_diameter=-1e-3)
        assert d.get("max_tension", "slack_count") == [0.0, 0], "outputs keep their start values"
        assert d.log == [], "a get in initialization mode logged the construction error"
        assert d.raw("fmi2ExitInitializationMode") == fmi2Error
        assert len(d.log) == 1 and "tether_diameter = -0.001" in d.log[0], d.log
    finally:
        d.close()


def _dependencies(md, section):
    return {u.variable.name: sorted(v.name for v in u.dependencies)
            for u in getattr(md, section)}


def test_model_structure_declares_the_dependencies(fmu_paths):
    """Outputs: no input acts before the next doStep, so no dependencies (no algebraic loop
    while stepping). InitialUnknowns: the Attitude's angles and rates depend on no input, its
    accelerations on the torques (coupling and external) and the orbit rate; the Structure's
    torques on its inputs,
    the attitude accelerations among them (the loop our master iterates at t0)."""
    att = read_model_description(str(fmu_paths["Attitude"]))
    structure = read_model_description(str(fmu_paths["Structure"]))
    for md in (att, structure):
        assert all(d == [] for d in _dependencies(md, "outputs").values())
    initial = _dependencies(att, "initialUnknowns")
    assert initial["pitch"] == initial["roll_rate"] == []
    assert sorted(initial["pitch_acceleration"]) == sorted(
        ["orbit_rate", "torque_x", "torque_y", "torque_z", "external_torque_x",
         "external_torque_y", "external_torque_z"])
    assert initial["energy"] == ["orbit_rate"]
    torque = _dependencies(structure, "initialUnknowns")["torque_y"]
    assert {"pitch_acceleration", "roll_acceleration", "orbit_rate"} <= set(torque)


def test_declared_initial_independence_holds(fmu_paths):
    """In initialization mode, perturbing an input changes no Attitude output that is declared
    independent of it, and changes at least one that is declared dependent."""
    md = read_model_description(str(fmu_paths["Attitude"]))
    initial = _dependencies(md, "initialUnknowns")
    d = _initializing(fmu_paths["Attitude"], "dependencies")
    try:
        d.set(pitch0=1e-3, roll_rate0=1e-5, torque_y=10.0)
        names = sorted(initial)
        base = dict(zip(names, d.get(*names)))
        for name in ("torque_x", "torque_y", "orbit_rate"):
            (value,) = d.get(name)
            d.set(**{name: value * 1.5 + 1e-4})
            after = dict(zip(names, d.get(*names)))
            d.set(**{name: value})
            changed = {n for n in names if after[n] != base[n]}
            declared = {n for n in names if name in initial[n]}
            assert changed <= declared, f"{name} changes {sorted(changed - declared)}"
            assert changed, f"{name} changes no output"
    finally:
        d.fmu.exitInitializationMode()
        d.close()
