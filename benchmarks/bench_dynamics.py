"""Ten LEO orbits with the Fig. 16 δT (slack changing most steps): the monolithic solve and
the co-simulation of the three FMUs (strong coupling, iterative, Gauss-Seidel, Jacobi),
measured in the same run. Targets (issue 14): monolithic < 5 s; strong coupling ≤ 2.5 × of it;
Gauss-Seidel and Jacobi ≤ 2.0 ×. Two floors are printed with them: the three components
hand-coupled in plain Python (no master, no FMI, no recording), and the time of one FMI call
through pythonfmu.

Then whole processes, warm (``ssps run`` through benchmarks/run_split.py, its wall time split
by phase: start, imports, set-up, stepping, files, figures, rest): a 1-orbit run, the
monolithic 10 orbits, the main job, and the main job with its figures drawn in its own process
instead of the figure workers. Targets (issue 21, a quiet machine): a 1-orbit run ≤ 2 × its
own stepping; the monolithic 10 orbits ≤ 5 s; the main job ≤ 8 s — with the load average
printed beside them.

This shared 2-core machine's speed drifts by ±30 % from hour to hour, so the run starts with a
reference: the time of one band solve of the panel's step matrix (720 DOFs, half-bandwidth 50;
~30 µs when the machine is quiet), which the time step does once a step. The band mat-vecs and
the tether responses are memory-bound, which the reference does not see: runs minutes apart
differ by up to 25 %. Times are CPU times of this process (the FMUs run in it), less sensitive
than wall times to the other core's load.
Run by hand: python benchmarks/bench_dynamics.py [orbits] [--whole (only the whole processes)]"""
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from components.attitude.model import Attitude
from components.banded import cho_solve_banded
from components.environment.model import Environment
from components.structure.model import Structure
from orchestrator.report.reproduce import PAPER_SCENARIOS
from orchestrator.scenario.file import load
from orchestrator.scenario.structure import describe
from orchestrator.results.records import simulation_summary
from orchestrator.run.plan import from_scenario
from orchestrator.scenario.registry import DEFAULT_CONNECTIONS as CONNECTIONS

SCENARIO = PAPER_SCENARIOS / "fig19b_dynamics_leo_thermal.toml"
RUN_SPLIT = Path(__file__).with_name("run_split.py")
PHASES = ("start", "imports", "set_up", "stepping", "files", "figures", "rest")


def measure(orbits: float, solver: str, algorithm: str = "strong") -> dict:
    scenario = load(SCENARIO, [f"simulation.orbits={orbits}", f"simulation.solver={solver}",
                               f"simulation.algorithm={algorithm}"])
    with from_scenario(scenario) as plan:
        started = time.process_time()
        result = plan.simulate(progress=False)
        wall = time.process_time() - started
    s = simulation_summary(result)
    changes = int((abs(result.records["Structure.slack_count"][1:]
                       - result.records["Structure.slack_count"][:-1]) > 0).sum())
    label = algorithm if solver == "cosim" else ""
    print(f"{solver:>10s} {label:>12s}: {wall:8.2f} s CPU ({s['steps']} steps, "
          f"{s['steps'] / wall:7.1f} steps/s, {s['mean_iterations']:.2f} passes/step, "
          f"slack count changed in {changes} steps)")
    return {"wall": wall, **s}


def hand_coupled_floor(orbits: float) -> float:
    """Wall time [s] of a lower bound of any co-simulation of the Fig. 16 run that steps the
    components from Python once per communication step: Gauss-Seidel (linear extrapolation
    of the torque) written out by hand over the three components called directly, reading
    only the connected outputs. No master, no FMI, no recording: not a solver, a bound."""
    scenario = load(SCENARIO, [f"simulation.orbits={orbits}"])
    params, h = describe(scenario).parameters, scenario.values["simulation.step"]
    env, att, st = (Environment(**params["Environment"]), Attitude(**params["Attitude"]),
                    Structure(**params["Structure"]))
    started = time.process_time()
    env.initialize(0.0)
    env_out = env.outputs()
    att.set_inputs(orbit_rate=env_out["orbit_rate"])
    att.initialize(0.0)
    feeds = [(c.source_variable, c.target_variable) for c in CONNECTIONS
             if c.source_slave == "Attitude" and c.target_slave == "Structure"]
    names = [source for source, _ in feeds]
    att_out = att.outputs(names)
    st.set_inputs(orbit_rate=env_out["orbit_rate"],
                  temperature_difference=env_out["temperature_difference"],
                  **{target: att_out[source] for source, target in feeds})
    st.initialize(0.0)
    torque_names = ("torque_x", "torque_y", "torque_z")
    torque = previous = [st.outputs(torque_names)[n] for n in torque_names]
    for k in range(scenario.simulation_steps()):
        env.step(k * h, h)
        delta_T = env.outputs(("temperature_difference",))["temperature_difference"]
        guess = [2.0 * now - before for now, before in zip(torque, previous)]
        att.set_inputs(**dict(zip(torque_names, guess)))
        att.step(k * h, h)
        att_out = att.outputs(names)
        st.set_inputs(temperature_difference=delta_T,
                      **{target: att_out[source] for source, target in feeds})
        st.step(k * h, h)
        out = st.outputs(torque_names)
        previous, torque = torque, [out[n] for n in torque_names]
    return time.process_time() - started


def fmi_round_trip_us(repeats: int = 5000) -> float:
    """Best-of-5 time [µs] of one fmi2GetReal of one output of the Environment FMU (our
    facade behind pythonfmu's C wrapper, called through ctypes as the master does): the
    transport floor of one FMI call."""
    plan = from_scenario(load(SCENARIO, []))
    slave = plan.system.slaves["Environment"]
    try:
        slave.initialize(0.0)
        slave.get_outputs(("orbit_rate",))
        best = np.inf
        for _ in range(5):
            started = time.perf_counter()
            for _ in range(repeats):
                slave.get_outputs(("orbit_rate",))
            best = min(best, (time.perf_counter() - started) / repeats)
    finally:
        plan.close()
    return best * 1e6


def whole_process(overrides: list[str], in_process_figures: bool = False) -> dict:
    """``ssps run`` of fig19b with ``overrides``, warm, as a whole process: its wall time [s]
    split by phase (benchmarks/run_split.py: start, imports, set_up, stepping, files,
    figures, rest), ``whole`` [s] and ``cpu`` [s] (the process and its figure workers)."""
    with tempfile.TemporaryDirectory() as out:
        command = [sys.executable, str(RUN_SPLIT), "--launched", "", *(
            ["--in-process-figures"] if in_process_figures else []), str(SCENARIO), "--out",
            out, *(arg for o in overrides for arg in ("--set", o))]
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        command[3] = repr(started := time.perf_counter())
        proc = subprocess.run(command, check=True, capture_output=True, text=True)
        done = time.perf_counter()
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
    split = json.loads(proc.stdout.strip().splitlines()[-1])
    split["rest"] += done - split.pop("ended")                 # the interpreter's exit
    split["whole"] = done - started
    split["cpu"]["whole"] = split.pop("self_cpu")
    split["cpu_all"] = (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)
    return split


def print_whole_processes() -> None:
    """The split of warm runs as whole processes, with the load, and the issue-21 targets as
    ratios: a 1-orbit run ≤ 2 × its own stepping; the monolithic 10 orbits ≤ 5 s and fig19b
    through the FMUs ≤ 8 s on a quiet machine (the load average says how quiet); and what
    ``./dev.sh main`` adds to that run, its twin (issue 19: the main job's horizon)."""
    runs = (("1 orbit, FMUs (strong)", ["simulation.orbits=1"], False),
            ("10 orbits, monolithic", ["simulation.solver='monolithic'"], False),
            ("10 orbits, FMUs: main job", [], False),
            ("main job, figures here", [], True),
            ("with its twin (dev.sh main)", ["ensemble.members=2"], False))
    print(f"\nwhole processes, wall [s] / the process's CPU [s] (load average "
          f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs; 'all': with its figure workers):")
    print(f"{'':>27s}" + "".join(f"{p:>12s}" for p in (*PHASES, "whole")) + f"{'CPU all':>9s}")
    splits = {}
    for label, overrides, here in runs:
        splits[label] = split = whole_process(overrides, here)
        print(f"{label:>27s}" + "".join(f"{split[p]:6.2f}/{split['cpu'][p]:<5.2f}"
                                        for p in (*PHASES, "whole")) + f"{split['cpu_all']:9.2f}")
    one, mono, main = (splits[label] for label, *_ in runs[:3])
    print(f"1 orbit: whole / its stepping          : {one['whole'] / one['stepping']:6.2f} "
          f"(target 2.0)")
    print(f"monolithic 10 orbits: whole / 5 s      : {mono['whole'] / 5.0:6.2f} (quiet machine)")
    print(f"main job: whole / 8 s                  : {main['whole'] / 8.0:6.2f} (quiet machine)")
    print(f"with its twin / alone                  : "
          f"{splits[runs[4][0]]['whole'] / main['whole']:6.2f} (two runs on {os.cpu_count()} CPUs)")
    print(f"main job: outside the stepping / whole : "
          f"{1 - main['stepping'] / main['whole']:6.2f} (figures here: "
          f"{1 - splits[runs[3][0]]['stepping'] / splits[runs[3][0]]['whole']:.2f})")


def reference_solve_us(repeats: int = 2000) -> float:
    """Best-of-5 time [µs] of one band solve with the all-taut step matrix of a 5 s step."""
    structure = Structure()
    structure.initialize(0.0)
    factor = structure.dynamics.compliances(5.0)[1].u      # all taut
    b = np.ones((1, factor.shape[0]))
    cho_solve_banded(factor, b)
    best = np.inf
    for _ in range(5):
        started = time.perf_counter()
        for _ in range(repeats):
            cho_solve_banded(factor, b)
        best = min(best, (time.perf_counter() - started) / repeats)
    return best * 1e6


if __name__ == "__main__":
    whole_only = "--whole" in sys.argv[1:]
    args = [a for a in sys.argv[1:] if a != "--whole"]
    orbits = float(args[0]) if args else 10.0
    for solver in ("monolithic", "cosim"):      # compile the kernels and build the FMUs first
        with from_scenario(load(SCENARIO, ["simulation.orbits=0.01",
                                           f"simulation.solver={solver}"])) as plan:
            plan.simulate(progress=False)
    if whole_only:
        print_whole_processes()
        sys.exit()
    print(f"machine reference: one band solve {reference_solve_us():.1f} µs (quiet: ~30 µs)")
    print(f"{orbits} LEO orbits, Fig. 16 δT, step 5 s")
    mono = measure(orbits, "monolithic")
    strong = measure(orbits, "cosim", "strong")
    cosim = measure(orbits, "cosim", "iterative")
    seidel = measure(orbits, "cosim", "gauss-seidel")
    jacobi = measure(orbits, "cosim", "jacobi")
    floor = hand_coupled_floor(orbits)
    steps = mono["steps"]
    print(f"{'hand-coupled':>10s} {'bound':>12s}: {floor:8.2f} s CPU (components called "
          f"directly, no master, no FMI, no recording)")
    print(f"FMI round trip (one fmi2GetReal, pythonfmu): {fmi_round_trip_us():.1f} µs; a "
          f"Gauss-Seidel step makes 9 FMI calls")
    print(f"monolithic / 5 s target                 : {mono['wall'] / 5.0:6.2f}")
    for name, run, target in (("strong", strong, "2.5"), ("iterative", cosim, "—"),
                              ("gauss-seidel", seidel, "2.0"), ("jacobi", jacobi, "2.0")):
        print(f"co-simulation {name:>12s} / monolithic : {run['wall'] / mono['wall']:6.2f} "
              f"(target {target})")
    print(f"hand-coupled bound     / monolithic     : {floor / mono['wall']:6.2f} "
          f"(the co-simulation's Python floor, {(floor - mono['wall']) / steps * 1e6:.0f} "
          f"µs a step over the monolithic)")
    print_whole_processes()
