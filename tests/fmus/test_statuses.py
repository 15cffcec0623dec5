"""Raw FMI statuses through fmpy's low-level calls: every failing call returns fmi2Error with a
logged message naming the variable and the value; calls out of the FMI 2.0 state machine are
errors; an exception inside the component is an error, never fmi2Fatal, and the instance
survives it (pythonfmu's C layer alone returned fmi2OK, or fmi2Fatal and a later crash)."""
import math

import pytest
from fmi_driver import Driver
from fmpy.fmi2 import (
    fmi2Boolean,
    fmi2Error,
    fmi2Integer,
    fmi2OK,
    fmi2Real,
    fmi2True,
    fmi2Warning,
)

from components.environment.model import Environment


def reals(*values):
    return (fmi2Real * len(values))(*values)


def logged(d, *parts):
    """True if one logged line holds every one of ``parts``."""
    return any(all(p in line for p in parts) for line in d.log)


@pytest.fixture
def fresh(fmu_paths):
    """Factory of instantiated (not initialised) ``Driver`` instances, freed at the end."""
    made = []

    def make(name):
        made.append(Driver(fmu_paths[name], f"{name}_raw{len(made)}"))
        return made[-1]
    yield make
    for d in made:
        d.fmu.freeInstance()


def initialised(d, **values):
    assert d.raw("fmi2SetupExperiment", 0, 0.0, 0.0, 0, 0.0) == fmi2OK
    assert d.raw("fmi2EnterInitializationMode") == fmi2OK
    d.set(**values)
    assert d.raw("fmi2ExitInitializationMode") == fmi2OK, d.log
    return d


def test_get_real_of_an_integer_or_unknown_reference(fresh):
    d = initialised(fresh("Structure"))
    vr, n = d.refs("slack_count")
    assert d.raw("fmi2GetReal", vr, n, reals(0.0)) == fmi2Error
    assert logged(d, f"valueReference {vr[0]} (slack_count, output Integer)", "not a Real")
    unknown = (type(vr)._type_ * 1)(10**6)
    assert d.raw("fmi2GetInteger", unknown, 1, (fmi2Integer * 1)()) == fmi2Error
    assert logged(d, "valueReference 1000000 (not a variable of this FMU)")
    assert d.raw("fmi2GetBoolean", vr, n, (fmi2Boolean * 1)()) == fmi2Error
    assert d.raw("fmi2GetReal", *d.refs("max_tension"), reals(0.0)) == fmi2OK, "survives"


def test_set_of_an_output_or_of_a_wrong_type(fresh):
    d = initialised(fresh("Environment"))
    assert d.raw("fmi2SetReal", *d.refs("true_anomaly"), reals(1.5)) == fmi2Error
    assert logged(d, "true_anomaly, output Real", "cannot be set", "1.5")
    assert d.raw("fmi2SetInteger", *d.refs("altitude"), (fmi2Integer * 1)(7)) == fmi2Error
    assert logged(d, "altitude, parameter Real", "cannot be set as a Integer", "7")


def test_set_of_a_fixed_parameter_after_initialisation(fresh):
    d = initialised(fresh("Attitude"))
    assert d.raw("fmi2SetReal", *d.refs("pitch0"), reals(0.25)) == fmi2Error
    assert logged(d, "pitch0, parameter Real", "fixed parameter", "0.25", "stepComplete")
    assert d.raw("fmi2SetReal", *d.refs("torque_y"), reals(1.0)) == fmi2OK, "inputs may be set"


def test_do_step_before_initialisation_ends(fresh):
    d = fresh("Attitude")
    assert d.raw("fmi2DoStep", 0.0, 5.0, fmi2True) == fmi2Error
    assert logged(d, "fmi2DoStep is not allowed in the state 'instantiated'")
    assert d.raw("fmi2SetupExperiment", 0, 0.0, 0.0, 0, 0.0) == fmi2OK
    assert d.raw("fmi2EnterInitializationMode") == fmi2OK
    assert d.raw("fmi2DoStep", 0.0, 5.0, fmi2True) == fmi2Error
    assert logged(d, "fmi2DoStep is not allowed in the state 'initializationMode'")


@pytest.mark.parametrize("call", ["fmi2SetupExperiment", "fmi2EnterInitializationMode",
                                  "fmi2ExitInitializationMode"])
def test_initialisation_calls_after_a_step(fresh, call):
    d = initialised(fresh("Attitude"))
    assert d.raw("fmi2DoStep", 0.0, 5.0, fmi2True) == fmi2OK
    args = (0, 0.0, 0.0, 0, 0.0) if call == "fmi2SetupExperiment" else ()
    assert d.raw(call, *args) == fmi2Error
    assert logged(d, f"{call} is not allowed in the state 'stepComplete'")


def test_calls_after_terminate(fresh):
    d = initialised(fresh("Attitude"))
    assert d.raw("fmi2Terminate") == fmi2OK
    assert d.raw("fmi2DoStep", 0.0, 5.0, fmi2True) == fmi2Error
    assert d.raw("fmi2SetReal", *d.refs("torque_y"), reals(1.0)) == fmi2Error
    assert d.raw("fmi2Terminate") == fmi2Error
    assert logged(d, "fmi2Terminate is not allowed in the state 'terminated'")
    assert d.raw("fmi2GetReal", *d.refs("pitch"), reals(1.0)) == fmi2OK, "gets stay allowed"


def test_an_exception_of_any_type_in_the_component_is_an_error(fresh, monkeypatch):
    """Not only ValueError/RuntimeError: a ZeroDivisionError inside step must be fmi2Error
    (not fmi2Fatal) with its message, and a rollback must make the instance step again."""
    d = initialised(fresh("Environment"))
    saved = d.fmu.getFMUstate()

    def broken(self, t, h):
        raise ZeroDivisionError("division in a broken step")
    monkeypatch.setattr(Environment, "step", broken)
    assert d.raw("fmi2DoStep", 0.0, 50.0, fmi2True) == fmi2Error
    assert logged(d, "doStep at t = 0.0 s failed: division in a broken step")
    monkeypatch.undo()
    assert d.raw("fmi2DoStep", 0.0, 50.0, fmi2True) == fmi2Error, "error state until rollback"
    d.fmu.setFMUstate(saved)
    d.fmu.freeFMUstate(saved)
    assert d.raw("fmi2DoStep", 0.0, 50.0, fmi2True) == fmi2OK
    assert d.get("true_anomaly")[0] > 0.0


@pytest.mark.parametrize("where", ["initialize", "step"])
def test_a_keyboard_interrupt_in_the_component_is_an_error_not_fatal(fresh, monkeypatch, where):
    """A Python host's Ctrl-C or SIGTERM handler raises KeyboardInterrupt inside our code
    (the FMU runs in its interpreter): it took pythonfmu's fmi2Fatal path, which releases the
    instance (a second signal during the Thermal's start was a SIGSEGV). It is fmi2Error,
    logged as interrupted, and the instance is still terminated and freed cleanly; an
    interrupted start is built again by the next call that needs it."""
    def interrupted(self, *args):
        raise KeyboardInterrupt
    d = fresh("Environment")
    d.fmu.setupExperiment(startTime=0.0)
    d.fmu.enterInitializationMode()
    if where == "step":
        d.fmu.exitInitializationMode()
    monkeypatch.setattr(Environment, where, interrupted)
    status = (d.raw("fmi2ExitInitializationMode") if where == "initialize" else
              d.raw("fmi2DoStep", 0.0, 50.0, fmi2True))
    assert status == fmi2Error
    assert logged(d, "interrupted (the host's Ctrl-C or SIGTERM)")
    monkeypatch.undo()
    if where == "initialize":
        assert d.raw("fmi2ExitInitializationMode") == fmi2OK, "built again"
        assert d.raw("fmi2DoStep", 0.0, 50.0, fmi2True) == fmi2OK


def test_outputs_failing_after_a_step_are_an_error(fresh, monkeypatch):
    """The facade computes outputs on demand after doStep: a failure there is an error of the
    get, and the instance stays usable."""
    d = initialised(fresh("Environment"))
    assert d.raw("fmi2DoStep", 0.0, 50.0, fmi2True) == fmi2OK

    def failing(self, names=None):
        raise KeyError("outputs broke")
    monkeypatch.setattr(Environment, "outputs", failing)
    assert d.raw("fmi2GetReal", *d.refs("true_anomaly"), reals(0.0)) == fmi2Error
    assert logged(d, "outputs after doStep failed", "outputs broke")
    monkeypatch.undo()
    assert d.raw("fmi2DoStep", 50.0, 50.0, fmi2True) == fmi2OK
    assert d.get("true_anomaly")[0] > 0.0


def test_exit_initialization_with_zeroed_inputs_is_a_warning(fresh):
    """A master that sets every input to 0 (orbit_rate = 0) before initialisation: the
    Structure cannot start from that, says so with fmi2Warning, and starts at the first step."""
    d = fresh("Structure")
    assert d.raw("fmi2SetupExperiment", 0, 0.0, 0.0, 0, 0.0) == fmi2OK
    assert d.raw("fmi2EnterInitializationMode") == fmi2OK
    d.set(orbit_rate=0.0)
    assert d.raw("fmi2ExitInitializationMode") == fmi2Warning
    assert logged(d, "orbit_rate = 0.0", "starts at the first fmi2DoStep")
    assert d.raw("fmi2DoStep", 0.0, 5.0, fmi2True) == fmi2Error, "still 0 at the first step"
    assert logged(d, "could not be initialised at t = 0.0 s", "orbit_rate = 0.0")


def test_outputs_of_a_model_that_could_not_start_are_an_error_and_nan(fresh):
    """After fmi2ExitInitializationMode refused the parameters, a host that ignores statuses
    (Ecos) read every output's start value with fmi2OK: a plausible-looking 0.0. Now a get of
    an output is fmi2Error saying why, and the value NaN."""
    d = fresh("Environment")
    assert d.raw("fmi2SetupExperiment", 0, 0.0, 0.0, 0, 0.0) == fmi2OK
    assert d.raw("fmi2EnterInitializationMode") == fmi2OK
    d.set(altitude=-1e3)
    assert d.raw("fmi2ExitInitializationMode") == fmi2Error
    value = reals(1.0)
    assert d.raw("fmi2GetReal", *d.refs("orbit_radius"), value) == fmi2Error
    assert math.isnan(value[0])
    assert logged(d, "fmi2GetReal failed: orbit_radius has no value: the model could not start",
                  "altitude")
    assert d.raw("fmi2GetReal", *d.refs("altitude"), value) == fmi2OK, "parameters read"
    assert value[0] == -1e3


# Inputs that start each FMU at fmi2ExitInitializationMode (the others start from defaults).
STARTS = {"Thermal": {"sun_x": -0.6, "sun_z": -0.8, "pitch": 0.1, "orbit_radius": 6878.137e3,
                      "orbit_rate": 1.1068e-3}}
NAN, INF = float("nan"), float("inf")
BAD_STEPS = [  # (currentCommunicationPoint [s], communicationStepSize [s], what the log says)
    (0.0, 1e308, "communicationStepSize = 1e+308 s from t = 0.0 s: the step must end by 1e+30"),
    (0.0, NAN, "communicationStepSize = nan s: must be finite and > 0"),
    (0.0, INF, "communicationStepSize = inf s: must be finite and > 0"),
    (0.0, 0.0, "communicationStepSize = 0.0 s: must be finite and > 0"),
    (0.0, -5.0, "communicationStepSize = -5.0 s: must be finite and > 0"),
    (NAN, 5.0, "currentCommunicationPoint = nan s: must be finite, not before the start"),
    (-INF, 5.0, "currentCommunicationPoint = -inf s"),
    (-10.0, 5.0, "currentCommunicationPoint = -10.0 s: must be finite, not before the start "
                 "time 0.0 s"),
    (1e20, 1e-6, "communicationStepSize = 1e-06 s is below the resolution of t = 1e+20 s"),
]


@pytest.mark.parametrize("name", ["Structure", "Environment", "Attitude", "AttitudeQuaternion",
                                  "Thermal"])
def test_every_step_size_and_communication_point_is_checked(fresh, name):
    """One check in the facade for every FMU: h = 1e308 hung the Structure and the quaternion
    Attitude (2e307 sub-steps), the Environment returned fmi2OK for it and, with the Attitude,
    for a NaN communication point. Each bad call is fmi2Error naming the value, and a rollback
    makes the instance step again."""
    d = initialised(fresh(name), **STARTS.get(name, {}))
    saved = d.fmu.getFMUstate()
    for t, h, message in BAD_STEPS:
        assert d.raw("fmi2DoStep", t, h, fmi2True) == fmi2Error, (t, h)
        assert logged(d, f"doStep at t = {t!r} s failed: {message}"), (t, h, d.log[-1:])
        d.fmu.setFMUstate(saved)
    status = d.raw("fmi2DoStep", 0.0, 1e6, fmi2True)
    if name == "Environment":     # it takes a step whole: any length is one step
        assert status == fmi2OK
    else:
        assert status == fmi2Error
        assert logged(d, "communicationStepSize = 1000000.0 s is more than 1000 sub-steps of "
                         "max_substep = ")
        d.fmu.setFMUstate(saved)
        assert d.raw("fmi2DoStep", 0.0, 5.0, fmi2True) == fmi2OK
    d.fmu.freeFMUstate(saved)
