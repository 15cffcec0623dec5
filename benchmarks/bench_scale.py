"""Large meshes (issue 5): wall time and peak memory of assembly, equilibrium and the 20 lowest
undamped modes against the number of DOFs, from the default model to > 100,000 DOFs, with the
log-log least-squares exponent of each phase and the ratios between consecutive cases.

Then the dynamics (issue 21): fig19b at ``panel.elements_per_subpanel`` e = 1…4, by the
monolithic solve and through the FMUs (strong coupling): the time of one step — the CPU time
of a long run less that of a short one in the same process, over their difference in steps,
so that loading, set-up and the first kernel calls cancel — and the peak RSS of the long run
(whole, and over the process's after its imports), with the exponent of each against the
DOFs.

Run by hand: ``python benchmarks/bench_scale.py [--quick] [--only statics|dynamics]
[--orbits SHORT,LONG] [--blas-threads N]``. Each case runs in a fresh subprocess (``--case
e,nx,ny``, ``--dynamics e,solver``) so that its peak RSS (``ru_maxrss``, read after each phase;
it only grows) is its own. OpenBLAS runs single-threaded by default: on this 2-core machine,
shared with other jobs, a threaded ``ddot`` of 10⁴ numbers took 4 ms instead of 3 µs and
ARPACK's vector work dominated everything.
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time

import numpy as np

from components.orbit import DEFAULT_ALTITUDE, CircularOrbit

LEO_RATE = CircularOrbit.from_altitude(DEFAULT_ALTITUDE).rate
# (elements_per_subpanel, nx, ny): 723, 2.8k, 10k, 41k, 41k, 107k DOFs
CASES = ((1, 15, 14), (2, 15, 14), (4, 15, 14), (8, 15, 14), (4, 30, 28), (13, 15, 14))
QUICK = CASES[:4]
PHASES = ("assembly", "equilibrium", "modes20")
DYNAMICS_E = (1, 2, 3, 4)
SOLVERS = ("monolithic", "cosim")
ORBITS = (0.25, 0.75)      # the short and the long run [orbits] of a per-step time


def _rss_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0   # Linux: KiB


def run_case(e: int, nx: int, ny: int) -> dict:
    """One case in this process: times [s] and peak RSS [MiB] after each phase."""
    from components.structure.equilibrium import solve_equilibrium
    from components.structure.floating_frame import FloatingFrameModel
    from components.structure.modes import natural_modes
    from components.structure.params import StructureParams

    out = {"e": e, "nx": nx, "ny": ny, "rss_start": _rss_mib()}
    t0 = time.perf_counter()
    model = FloatingFrameModel(StructureParams(elements_per_subpanel=e, nx=nx, ny=ny), LEO_RATE)
    model.mass, model.stiffness(np.ones(model.tethers.stiffness.shape, bool))  # assemble all
    out["assembly"], out["rss_assembly"] = time.perf_counter() - t0, _rss_mib()
    t0 = time.perf_counter()
    eq = solve_equilibrium(model)
    out["equilibrium"], out["rss_equilibrium"] = time.perf_counter() - t0, _rss_mib()
    t0 = time.perf_counter()
    modes = natural_modes(model, eq, "undamped", 20)
    out["modes20"], out["rss_modes20"] = time.perf_counter() - t0, _rss_mib()
    lu = model.stiffness(eq.taut)._symmetric_lu
    out.update(n=model.n_dofs, nnz=int(model.stiffness(eq.taut).sparse.nnz),
               fill=int(lu.L.nnz + lu.U.nnz) if lu is not None else None,
               f1_Hz=modes[0].frequency_Hz, max_tension_N=eq.summary()["max_tension_N"])
    return out


def run_dynamics(e: int, solver: str, orbits: tuple[float, float]) -> dict:
    """One dynamics case in this process: fig19b at e by ``solver``, a warm-up, then the short
    and the long run; the CPU time [ms] of one step, the DOFs, the peak RSS [MiB]."""
    from components.structure.floating_frame import FloatingFrameModel
    from components.structure.params import StructureParams
    from orchestrator.report.reproduce import PAPER_SCENARIOS
    from orchestrator.run.plan import from_scenario
    from orchestrator.scenario.file import load

    def run(length: float) -> tuple[float, int]:
        scenario = load(PAPER_SCENARIOS / "fig19b_dynamics_leo_thermal.toml",
                        [f"panel.elements_per_subpanel={e}", f"simulation.orbits={length}",
                         f"simulation.solver='{solver}'"])
        with from_scenario(scenario) as plan:
            started = time.process_time()
            steps = plan.simulate(progress=False).result.steps
            return time.process_time() - started, steps
    imported = _rss_mib()
    run(0.01)                                   # kernels loaded, FMUs built
    (short, n_short), (long, n_long) = run(orbits[0]), run(orbits[1])
    n = FloatingFrameModel(StructureParams(elements_per_subpanel=e), LEO_RATE).n_dofs
    return {"e": e, "solver": solver, "n": n, "steps": n_long, "rss": _rss_mib(),
            "rss_run": _rss_mib() - imported,
            "step_ms": (long - short) / (n_long - n_short) * 1e3}


def dynamics_table(env: dict, orbits: tuple[float, float]) -> None:
    """The dynamics cases, each in a fresh process, and the exponents of the step time and
    of the peak RSS against the DOFs."""
    print(f"\nfig19b dynamics: CPU per step from {orbits[0]} and {orbits[1]} orbits, peak RSS "
          f"of the longer (load average {os.getloadavg()[0]:.1f})")
    print(f"{'solver':>11s} {'e':>2s} {'DOFs':>6s} {'ms/step':>8s} {'peak MiB':>9s} "
          f"{'of it, runs':>11s}", flush=True)
    rows = []
    for solver in SOLVERS:
        for e in DYNAMICS_E:
            r = _in_subprocess(["--dynamics", f"{e},{solver}", "--orbits",
                                ",".join(map(str, orbits))], env)
            if r is None:
                continue
            rows.append(r)
            print(f"{solver:>11s} {e:2d} {r['n']:6d} {r['step_ms']:8.3f} {r['rss']:9.0f} "
                  f"{r['rss_run']:11.0f}", flush=True)
    for solver in SOLVERS:
        mine = [r for r in rows if r["solver"] == solver]
        if len(mine) > 1:
            n = np.array([r["n"] for r in mine], float)
            print(f"  {solver}: step time p = "
                  f"{fit_exponent(n, np.array([r['step_ms'] for r in mine])):4.2f}, the runs' RSS "
                  f"p = {fit_exponent(n, np.array([r['rss_run'] for r in mine])):4.2f} "
                  f"(cost ≈ C nᵖ; RSS over the imports')")


def _in_subprocess(args: list[str], env: dict) -> dict | None:
    """The JSON a case printed, run in a fresh process (its peak RSS its own); None, said,
    when it failed."""
    proc = subprocess.run([sys.executable, __file__, *args], env=env, capture_output=True,
                          text=True)
    if proc.returncode != 0:
        print(f"{' '.join(args)}: failed\n{proc.stderr[-2000:]}")
        return None
    return json.loads(proc.stdout.strip().splitlines()[-1])


def fit_exponent(n: np.ndarray, t: np.ndarray) -> float:
    """p of t ≈ C nᵖ, least squares in log-log."""
    return float(np.polyfit(np.log(n), np.log(t), 1)[0])


def statics_table(env: dict, cases) -> None:
    """The statics cases, each in a fresh process, their exponents and ratios."""
    rows = []
    print(f"{'case':>12s} {'DOFs':>8s} {'nnz(K)':>9s} {'fill':>10s} {'fill/n':>7s} "
          f"{'assembly s':>10s} {'equil s':>8s} {'modes20 s':>9s} {'peak MiB':>9s} "
          f"{'f1 Hz':>10s} {'Tmax N':>8s}", flush=True)
    for e, nx, ny in cases:
        r = _in_subprocess(["--case", f"{e},{nx},{ny}"], env)
        if r is None:
            continue
        rows.append(r)
        fill = r["fill"] or 0
        print(f"{f'e={e} {nx}x{ny}':>12s} {r['n']:8d} {r['nnz']:9d} {fill:10d} "
              f"{fill / r['n']:7.1f} {r['assembly']:10.3f} {r['equilibrium']:8.3f} "
              f"{r['modes20']:9.3f} {r['rss_modes20']:9.0f} {r['f1_Hz']:10.3e} "
              f"{r['max_tension_N']:8.2f}", flush=True)
    if len(rows) < 2:
        return
    n = np.array([r["n"] for r in rows], float)
    print("\nfitted exponent p of cost ≈ C nᵖ (log-log least squares over all cases):")
    for key in PHASES:
        print(f"  {key:<12s} time p = {fit_exponent(n, np.array([r[key] for r in rows])):5.2f}")
    for key in PHASES:
        rss = np.array([r[f"rss_{key}"] - r["rss_start"] for r in rows])
        if np.all(rss > 0):
            print(f"  {key:<12s} peak-RSS growth p = {fit_exponent(n, rss):5.2f}")
    fills = np.array([r["fill"] or np.nan for r in rows], float)
    if np.all(np.isfinite(fills)):
        print(f"  {'LU fill':<12s} p = {fit_exponent(n, fills):5.2f}")
    print("\nratios to the previous case:")
    for prev, r in zip(rows, rows[1:]):
        print(f"  {prev['n']:>7d} → {r['n']:>7d} DOFs (× {r['n'] / prev['n']:5.2f}): "
              + ", ".join(f"{k} × {r[k] / prev[k]:6.2f}" for k in PHASES))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", help="internal: run one case 'e,nx,ny' and print JSON")
    ap.add_argument("--dynamics", help="internal: run one dynamics case 'e,solver'")
    ap.add_argument("--quick", action="store_true", help="only up to 41k DOFs")
    ap.add_argument("--only", choices=("statics", "dynamics"))
    ap.add_argument("--orbits", default=",".join(map(str, ORBITS)),
                    help="the short and the long run of a per-step time [orbits]")
    ap.add_argument("--blas-threads", type=int, default=1)
    args = ap.parse_args()
    orbits = tuple(float(x) for x in args.orbits.split(","))
    if args.case:
        print(json.dumps(run_case(*map(int, args.case.split(",")))))
        return
    if args.dynamics:
        e, solver = args.dynamics.split(",")
        print(json.dumps(run_dynamics(int(e), solver, orbits)))
        return
    env = dict(os.environ, OPENBLAS_NUM_THREADS=str(args.blas_threads),
               OMP_NUM_THREADS=str(args.blas_threads))
    if args.only != "dynamics":
        statics_table(env, QUICK if args.quick else CASES)
    if args.only != "statics":
        dynamics_table(env, orbits)


if __name__ == "__main__":
    main()
