"""Ten LEO orbits with the Fig. 16 δT (slack changing most steps): the monolithic solve and
the co-simulation of the three FMUs (iterative, Gauss-Seidel, Jacobi), measured in the same run.
Targets (issue 4): monolithic < 5 s, co-simulation within 1.5 × of it.

This shared 2-core machine's speed drifts by ±30 % from hour to hour, so the run starts with a
reference: the time of one band solve of the panel's step matrix (720 DOFs, half-bandwidth 50;
~30 µs when the machine is quiet), which the time step does once a step. The band mat-vecs and
the tether responses are memory-bound, which the reference does not see: runs minutes apart
differ by up to 25 %.
Run by hand: python benchmarks/bench_dynamics.py [orbits]"""
import sys
import time

import numpy as np

from components.banded import cho_solve_banded
from components.structure.model import Structure
from orchestrator.report import PAPER_SCENARIOS
from orchestrator.scenario import load
from orchestrator.simulate import simulate, summary

SCENARIO = PAPER_SCENARIOS / "fig19b_dynamics_leo_thermal.toml"


def measure(orbits: float, solver: str, algorithm: str = "iterative") -> dict:
    scenario = load(SCENARIO, [f"simulation.orbits={orbits}", f"simulation.solver={solver}",
                               f"simulation.algorithm={algorithm}"])
    started = time.perf_counter()
    result = simulate(scenario, progress=False)
    wall = time.perf_counter() - started
    s = summary(scenario, result)
    changes = int((abs(result.records["Structure.slack_count"][1:]
                       - result.records["Structure.slack_count"][:-1]) > 0).sum())
    print(f"{solver:>10s} {algorithm:>12s}: {wall:8.2f} s wall ({s['steps']} steps, "
          f"{s['steps'] / wall:7.1f} steps/s, {s['mean_iterations']:.2f} passes/step, "
          f"slack count changed in {changes} steps)")
    return {"wall": wall, **s}


def reference_solve_us(repeats: int = 2000) -> float:
    """Best-of-5 time [µs] of one band solve with the all-taut step matrix of a 5 s step."""
    structure = Structure()
    structure.initialize(0.0)
    factor = structure.dynamics._compliance(5.0)[1].u      # all taut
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
    orbits = float(sys.argv[1]) if len(sys.argv) > 1 else 10.0
    for solver in ("monolithic", "cosim"):      # compile the kernels and build the FMUs first
        simulate(load(SCENARIO, ["simulation.orbits=0.01", f"simulation.solver={solver}"]),
                 progress=False)
    print(f"machine reference: one band solve {reference_solve_us():.1f} µs (quiet: ~30 µs)")
    print(f"{orbits} LEO orbits, Fig. 16 δT, step 5 s")
    mono = measure(orbits, "monolithic")
    cosim = measure(orbits, "cosim")
    seidel = measure(orbits, "cosim", "gauss-seidel")
    jacobi = measure(orbits, "cosim", "jacobi")
    print(f"monolithic / 5 s target                 : {mono['wall'] / 5.0:6.2f}")
    for name, run in (("iterative", cosim), ("gauss-seidel", seidel), ("jacobi", jacobi)):
        print(f"co-simulation {name:>12s} / monolithic : {run['wall'] / mono['wall']:6.2f} "
              f"(target 1.5)")
