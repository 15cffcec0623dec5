"""FMI overhead of the three FMUs and the Structure FMU's cost of a 5 s communication step.

Run by hand: ``python benchmarks/bench_fmus.py [--steps N]``. Builds the FMUs into a temporary
folder, then for each FMU times N steps (set every input + doStep + get every output) through
fmpy's ``FMU2Slave`` and the same steps on the component called in-process
(``set_inputs`` + ``step`` + ``outputs``), with the same inputs. The difference is the FMI
overhead (pythonfmu's C wrapper, fmpy's ctypes calls, the facade's variable tables).
The Structure is timed at a constant δT = −0.5 K from its equilibrium (taut set unchanged,
factorisation reused) and with δT swinging so that tethers go slack and taut again (new taut
sets → new factorisations), getting all 486 outputs (w and tension fields included) or only the
5 the coupling needs. Each case runs in a fresh instance after a 3-step warm-up instance.
"""
from __future__ import annotations

import argparse
import math
import statistics
import tempfile
import time

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from components.attitude.model import Attitude
from components.environment.model import Environment
from components.structure.model import Structure
from orchestrator.run.fmus import build_fmus

H = 5.0     # communication step [s]
COMPONENTS = {"Environment": Environment, "Attitude": Attitude, "Structure": Structure}


def delta_T_constant(k: int) -> float:
    return -0.5      # also the initial δT: the Structure starts at its equilibrium


def delta_T_swinging(k: int) -> float:
    """δT [K] swinging between +1.5 and −4.5 K with a 1000 s period: slack sets change."""
    return -1.5 + 3.0 * math.sin(2.0 * math.pi * k * H / 1000.0)


def inputs_at(name: str, k: int, delta_T) -> dict[str, float]:
    """The inputs of step ``k`` (the same for the FMU and the component)."""
    if name == "Attitude":
        return {"torque_x": 0.0, "torque_y": 1e-3 * math.sin(1e-3 * k), "torque_z": 0.0}
    if name == "Structure":
        return {"temperature_difference": delta_T(k)}
    return {}


class Fmu:
    """One started instance through ``FMU2Slave``, with the value references of its variables."""

    def __init__(self, path, name: str, parameters: dict[str, float], initial_inputs,
                 outputs: list[str] | None = None):
        md = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        chosen = [v for v in md.modelVariables if v.causality == "output"
                  and (outputs is None or v.name in outputs)]
        self.real_outputs = [v.valueReference for v in chosen if v.type == "Real"]
        self.int_outputs = [v.valueReference for v in chosen if v.type == "Integer"]
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path)),
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        if parameters:
            self.fmu.setReal([self.vr[p] for p in parameters], list(parameters.values()))
        if initial_inputs:
            self.fmu.setReal([self.vr[n] for n in initial_inputs], list(initial_inputs.values()))
        t0 = time.perf_counter()
        self.fmu.exitInitializationMode()
        self.init_time = time.perf_counter() - t0

    def step(self, k: int, inputs: dict[str, float]) -> tuple[list, list]:
        if inputs:
            self.fmu.setReal([self.vr[n] for n in inputs], list(inputs.values()))
        self.fmu.doStep(currentCommunicationPoint=k * H, communicationStepSize=H)
        reals = self.fmu.getReal(self.real_outputs)
        ints = self.fmu.getInteger(self.int_outputs) if self.int_outputs else []
        return reals, ints

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


def time_fmu(path, name, steps, delta_T, outputs=None) -> tuple[list[float], float, list]:
    fmu = Fmu(path, name, {}, inputs_at(name, 0, delta_T), outputs)
    times, slack = [], []
    for k in range(steps):
        inputs = inputs_at(name, k, delta_T)
        t0 = time.perf_counter()
        reals, ints = fmu.step(k, inputs)
        times.append(time.perf_counter() - t0)
        if name == "Structure":
            slack.append(ints[0])
    init = fmu.init_time
    fmu.close()
    return times, init, slack


def time_component(name, steps, delta_T) -> tuple[list[float], float, object]:
    model = COMPONENTS[name]()
    if inputs_at(name, 0, delta_T):
        model.set_inputs(**inputs_at(name, 0, delta_T))
    t0 = time.perf_counter()
    model.initialize(0.0)
    model.outputs()
    init = time.perf_counter() - t0
    times = []
    for k in range(steps):
        inputs = inputs_at(name, k, delta_T)
        t0 = time.perf_counter()
        if inputs:
            model.set_inputs(**inputs)
        model.step(k * H, H)
        model.outputs()
        times.append(time.perf_counter() - t0)
    return times, init, model


def us(seconds: float) -> str:
    return f"{seconds * 1e6:10.1f}"


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=400, help="steps per case (>= 200)")
    steps = parser.parse_args(argv).steps
    with tempfile.TemporaryDirectory(prefix="bench_fmus_") as folder:
        t0 = time.perf_counter()
        paths = build_fmus(folder)
        print(f"built the three FMUs in {time.perf_counter() - t0:.1f} s; {steps} steps of "
              f"{H} s per case (times per step, mean / median, µs)\n")
        coupling = ["torque_x", "torque_y", "torque_z", "max_tension", "slack_count"]
        cases = [("Environment", delta_T_constant, None), ("Attitude", delta_T_constant, None),
                 ("Structure", delta_T_constant, None), ("Structure", delta_T_constant, coupling),
                 ("Structure", delta_T_swinging, None), ("Structure", delta_T_swinging, coupling)]
        header = (f"{'case':<36s}{'FMU mean':>10s}{'median':>10s}{'direct mean':>12s}"
                  f"{'median':>10s}{'overhead':>10s}{'ratio':>8s}")
        print(header)
        print("-" * len(header))
        notes = []
        for name, delta_T, outputs in cases:
            label = name if name != "Structure" else \
                (f"Structure, δT {'constant' if delta_T is delta_T_constant else 'swinging'}"
                 + (", 5 outputs" if outputs else ""))
            # warm-up of both paths (imports, first factorisations), then the timed runs
            time_fmu(paths[name], name, 3, delta_T, outputs)
            fmu_t, fmu_init, slack = time_fmu(paths[name], name, steps, delta_T, outputs)
            dir_t, dir_init, model = time_component(name, steps, delta_T)
            fm, fmed = statistics.fmean(fmu_t), statistics.median(fmu_t)
            dm, dmed = statistics.fmean(dir_t), statistics.median(dir_t)
            print(f"{label:<36s}{us(fm)}{us(fmed)}{us(dm):>12s}{us(dmed)}{us(fmed - dmed)}"
                  f"{fmed / dmed:8.2f}")
            if name == "Structure" and outputs is None:
                changes = sum(a != b for a, b in zip(slack, slack[1:]))
                notes.append(f"{label}: slack count {min(slack)}–{max(slack)}, changed in "
                             f"{changes} of {steps} steps, "
                             f"{model.state.factor[5]} tethers differing from the base in the last "
                             f"capacitance (direct run); initialisation FMU {fmu_init:.2f} s,"
                             f" direct {dir_init:.2f} s; one 5 s step costs {fm * 1e3:.2f} ms "
                             f"mean, {fmed * 1e3:.2f} ms median, {max(fmu_t) * 1e3:.1f} ms max "
                             f"through the FMU")
        print("\noverhead = FMU median − direct median; ratio = FMU median / direct median")
        for note in notes:
            print(note)


if __name__ == "__main__":
    main()
