"""The cost of an ensemble (docs/predictability.md): fig19b's 10 orbits as one run, with its
twin, and as an 8-member ensemble on the embedded 2-worker LocalCluster, each a whole
``ssps run`` process (cluster start and the workers' first loads included), in turns so that
the machine's drift falls on all alike. Prints each wall time with the load average and the
ratios to the targets: 8 members ≤ 1.3 × (8 runs / 2 workers) of one run; a twin, one run on
each of two cores. Other processes share the cores: compare the ratios of one run.
Run by hand: python benchmarks/bench_ensemble.py [cosim|monolithic] [rounds]"""
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "paper" / \
    "fig19b_dynamics_leo_thermal.toml"
TARGET = 1.3                       # × (members / workers) runs
WORKERS = 2


def wall(members: int, solver: str, out: Path) -> float:
    started = time.perf_counter()
    subprocess.run([sys.executable, "-m", "orchestrator.cli", "run", str(SCENARIO), "--out",
                    str(out / f"m{members}"), "--set", f"simulation.solver=\"{solver}\"",
                    "--set", f"ensemble.members={members}"], check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    seconds = time.perf_counter() - started
    print(f"{members} member(s): {seconds:7.1f} s wall (load average "
          f"{os.getloadavg()[0]:.1f})", flush=True)
    return seconds


if __name__ == "__main__":
    solver = sys.argv[1] if len(sys.argv) > 1 else "cosim"
    rounds = int(sys.argv[2]) if len(sys.argv) > 2 else 2
    print(f"fig19b, 10 orbits, {solver}; {rounds} rounds after a warm-up")
    with tempfile.TemporaryDirectory() as tmp:
        wall(1, solver, Path(tmp))                       # FMUs built, kernels cached
        for _ in range(rounds):
            one, twin, eight = (wall(m, solver, Path(tmp)) for m in (1, 2, 8))
            print(f"  twin / one run: {twin / one:5.2f};  8 members / (4 runs): "
                  f"{eight / (8 / WORKERS * one):5.2f} (target {TARGET})", flush=True)
