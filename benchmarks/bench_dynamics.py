"""Ten LEO orbits with the Fig. 16 δT (slack changing most steps): the monolithic solve and
the co-simulation of the three FMUs (iterative Gauss-Seidel), measured in the same run.
Targets (issue 4): monolithic < 5 s, co-simulation within 1.5 × of it.
Run by hand: python benchmarks/bench_dynamics.py [orbits]"""
import sys
import time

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


if __name__ == "__main__":
    orbits = float(sys.argv[1]) if len(sys.argv) > 1 else 10.0
    print(f"{orbits} LEO orbits, Fig. 16 δT, step 5 s")
    mono = measure(orbits, "monolithic")
    cosim = measure(orbits, "cosim")
    seidel = measure(orbits, "cosim", "gauss-seidel")
    jacobi = measure(orbits, "cosim", "jacobi")
    print(f"monolithic / 5 s target                 : {mono['wall'] / 5.0:6.2f}")
    for name, run in (("iterative", cosim), ("gauss-seidel", seidel), ("jacobi", jacobi)):
        print(f"co-simulation {name:>12s} / monolithic : {run['wall'] / mono['wall']:6.2f} "
              f"(target 1.5)")
