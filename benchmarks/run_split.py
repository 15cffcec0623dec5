"""`ssps run` as a whole process, its wall time split by phase: the interpreter's start, the
imports before the run, the set-up (scenario read, FMUs loaded and instantiated), the stepping
(`RunPlan.simulate`: the master or the monolithic solve, with the numba kernels loaded at their
first call), the files (timeseries.csv, fields.npz), the figures (the wait for the figure
worker, or the drawing here), and the rest (summary.json, the slaves released, the exit).
The phases are read from the system-wide monotonic clock, here and in the parent (a launcher,
e.g. bench_dynamics.py, passes its launch time), and add up to the whole.

Run by hand: python benchmarks/run_split.py [--launched T] [--in-process-figures] SCENARIO
[ssps run arguments]; prints one JSON line {phase: seconds, ...} on stdout after ssps's own
output.
"""
import time

FIRST = time.perf_counter()         # before any other import: the imports are timed

import json  # noqa: E402
import resource  # noqa: E402
import sys  # noqa: E402

PHASES = ("start", "imports", "set_up", "stepping", "files", "figures", "rest")


def _timed(owner, name: str, into: dict, key: str) -> None:
    """``owner.name`` replaced by itself timed: its wall time [s] added to ``into[key]``."""
    original = getattr(owner, name)

    def timed(*args, **kwargs):
        started = time.perf_counter()
        try:
            return original(*args, **kwargs)
        finally:
            into[key] = into.get(key, 0.0) + time.perf_counter() - started
    setattr(owner, name, timed)


def main(argv: list[str]) -> dict:
    launched = FIRST
    if argv[:1] == ["--launched"]:
        launched, argv = float(argv[1]), argv[2:]
    in_process = argv[:1] == ["--in-process-figures"]
    argv = argv[1:] if in_process else argv
    from orchestrator import cli
    from orchestrator.engine import cluster  # noqa: F401  (imported by ssps run before it runs)
    from orchestrator.results import figure_worker, simulation_figures, simulation_files
    from orchestrator.run import folder, plan

    spans: dict[str, float] = {}
    _timed(cli, "_plan", spans, "set_up")
    _timed(plan.RunPlan, "simulate", spans, "stepping")
    _timed(simulation_files, "write", spans, "written")
    _timed(figure_worker.FigureWorker, "drawn", spans, "figures")
    _timed(simulation_figures, "draw", spans, "figures")
    if in_process:
        run_into = folder.run_into
        folder.run_into = lambda p, out, draw_apart=False: run_into(p, out)
    imported = time.perf_counter()
    status = cli.entry_point(["run", *argv])
    ended = time.perf_counter()
    split = {"start": FIRST - launched, "imports": imported - FIRST,
             "set_up": spans.get("set_up", 0.0), "stepping": spans.get("stepping", 0.0),
             "files": spans.get("written", 0.0) - spans.get("figures", 0.0),
             "figures": spans.get("figures", 0.0)}
    split["rest"] = ended - imported - sum(split[k] for k in PHASES[2:6])
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return {**split, "status": status, "cpu": usage.ru_utime + usage.ru_stime,
            "ended": ended}


if __name__ == "__main__":
    print(json.dumps(main(sys.argv[1:])))
