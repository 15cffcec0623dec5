"""FMU behaviour through fmpy's low-level API: equality with the component, FMU state, errors."""
import math

import numpy as np
import pytest
from fmpy.fmi2 import fmi2Error, fmi2True

from components.attitude.model import Attitude
from components.controller.model import AttitudeController
from components.environment.model import Environment
from components.structure.model import Structure

COMPONENTS = {"Structure": Structure, "Environment": Environment, "Attitude": Attitude,
              "AttitudeController": AttitudeController}


def input_sequence(name, k):
    """Inputs of communication step ``k`` (k = 0: at initialisation) of each FMU under test."""
    if name == "Attitude":
        return {"torque_y": 2e5 * math.sin(0.3 * k), "torque_x": 1e4 * k}
    if name == "Structure":
        pitch = 1e-3 * math.sin(0.2 * k)
        return {"pitch": pitch, "pitch_rate": 2e-4 * math.cos(0.2 * k),
                "temperature_difference": -5.0 + 0.2 * k}
    if name == "AttitudeController":
        return {"roll": 1e-3 * math.sin(0.3 * k), "pitch_rate": 1e-5 * math.cos(0.2 * k),
                "yaw_command": 1e-4 * k}
    return {}


CASES = {  # name: (parameters, step [s], steps)
    "Attitude": ({"pitch0": 1e-3, "roll_rate0": 1e-6}, 5.0, 12),
    "Environment": ({"true_anomaly0": 0.3}, 50.0, 12),
    "Structure": ({"damping_ratio": 0.01}, 5.0, 4),
    # two steps a sample; an integral, a notch, and the saturation reached in yaw
    "AttitudeController": ({"sample_period": 10.0, "integral_ratio": 0.3,
                            "notch1_frequency": 0.05, "max_torque": 2e7}, 5.0, 12),
}


def outputs_of(d, name):
    return d.get(*(p.name for p in COMPONENTS[name].ports("output")))


def fmu_trajectory(d, name, steps, h, first=0):
    rows = []
    for k in range(first + 1, first + steps + 1):
        d.set(**input_sequence(name, k))
        d.step(h)
        rows.append(outputs_of(d, name))
    return rows


@pytest.mark.parametrize("name", COMPONENTS)
def test_fmu_equals_component(driver, name):
    parameters, h, steps = CASES[name]
    model = COMPONENTS[name](**parameters)
    model.set_inputs(**input_sequence(name, 0))
    model.initialize(0.0)
    expected = []
    for k in range(1, steps + 1):
        model.set_inputs(**input_sequence(name, k))
        model.step((k - 1) * h, h)
        out = model.outputs()
        expected.append([out[p.name] for p in model.ports("output")])
    fmu = driver(name, **parameters, **input_sequence(name, 0))
    got = fmu_trajectory(fmu, name, steps, h)
    np.testing.assert_allclose(np.array(got, float), np.array(expected, float), rtol=1e-12,
                               atol=0.0, err_msg=f"{name}: FMU and component trajectories differ")


@pytest.mark.parametrize("name", COMPONENTS)
def test_state_round_trip_is_bitwise(driver, name):
    parameters, h, steps = CASES[name]
    d = driver(name, **parameters, **input_sequence(name, 0))
    fmu_trajectory(d, name, steps, h)
    if name == "Structure":
        assert d.get("slack_count")[0] > 0, "no slack tether mid-run at delta_T = -5 K"
    state, mark = d.fmu.getFMUstate(), d.step_count
    first = fmu_trajectory(d, name, 2, h, first=mark)
    d.fmu.setFMUstate(state)
    d.step_count = mark
    again = fmu_trajectory(d, name, 2, h, first=mark)
    restored = d.fmu.deSerializeFMUstate(d.fmu.serializeFMUstate(state))
    d.fmu.setFMUstate(restored)
    d.step_count = mark
    deserialised = fmu_trajectory(d, name, 2, h, first=mark)
    d.fmu.freeFMUstate(state)
    d.fmu.freeFMUstate(restored)
    assert again == first, f"{name}: get -> step -> set -> step is not bitwise identical"
    assert deserialised == first, f"{name}: the serialised state does not repeat the steps"


def test_nan_input_fails_do_step_naming_the_variable(driver):
    """A NaN input fails its doStep with fmi2Error and a message naming it; the instance is
    then in FMI's error state, left by restoring a state saved before (a rollback)."""
    d = driver("Attitude")
    saved = d.fmu.getFMUstate()
    d.set(torque_y=float("nan"))
    assert d.raw("fmi2DoStep", 0.0, 5.0, fmi2True) == fmi2Error
    assert any("torque_y" in line and "nan" in line for line in d.log), d.log
    d.fmu.setFMUstate(saved)
    d.fmu.freeFMUstate(saved)
    d.set(torque_y=0.0)
    d.step(5.0)
    assert d.get("pitch")[0] == 0.0


def test_negative_tether_diameter_is_an_error_of_exit_initialization(fmu_paths):
    from fmi_driver import Driver

    d = Driver(fmu_paths["Structure"], "bad_diameter")
    d.fmu.setupExperiment(startTime=0.0)
    d.fmu.enterInitializationMode()
    d.set(tether_diameter=-1e-3)
    try:
        assert d.raw("fmi2ExitInitializationMode") == fmi2Error
        assert any("fmi2ExitInitializationMode" in line and "tether_diameter = -0.001" in line
                   for line in d.log), d.log
        assert d.raw("fmi2DoStep", 0.0, 5.0, fmi2True) == fmi2Error
    finally:
        d.close()


def test_state_saved_between_a_set_and_its_step_repeats_the_step(driver):
    """An importer may save the FMU state after setting the inputs of a step and before
    doStep: the restored instance must step with those inputs, as the first time."""
    d = driver("Attitude")
    d.set(torque_y=3e5)
    state = d.fmu.getFMUstate()
    d.step(5.0)
    first = d.get("pitch", "pitch_rate")
    d.fmu.setFMUstate(state)
    d.step_count = 0
    d.step(5.0)
    d.fmu.freeFMUstate(state)
    assert d.get("pitch", "pitch_rate") == first, "the restored step lost the inputs set"
    assert first[1] != 0.0, "the torque set before the save did not act"
