"""`ssps run` as a whole process, its wall time split by phase: the interpreter's start, the
imports before the run, the set-up (scenario read, FMUs loaded and instantiated), the stepping
(`RunPlan.simulate`: the master or the monolithic solve, with the numba kernels loaded at their
first call), the files (timeseries.csv, fields.npz), the figures (the wait for the figure
workers, an ensemble's figure too, or the drawing of a run's figures here: an ensemble's figure
drawn here counts in the rest), and the rest (an ensemble's wait for its other members,
summary.json, the slaves released, the exit).
The phases are read from the system-wide monotonic clock, here and in the parent (a launcher,
e.g. bench_dynamics.py, passes its launch time), and add up to the whole.

Run by hand: python benchmarks/run_split.py [--launched T] [--in-process-figures] SCENARIO
[ssps run arguments]; prints one JSON line {phase: wall seconds, ..., "cpu": {phase: this
process's CPU seconds}} on stdout after ssps's own output (the exit is the launcher's to add).
"""
import time

FIRST = time.perf_counter()         # before any other import: the imports are timed

import json  # noqa: E402
import resource  # noqa: E402
import sys  # noqa: E402

PHASES = ("start", "imports", "set_up", "stepping", "files", "figures", "rest")


def _timed(owner, name: str, into: dict, key: str) -> None:
    """``owner.name`` replaced by itself timed: its wall time [s] added to ``into[key]``, its
    CPU time [s] (this process's) to ``into[key + "_cpu"]``, and both also under
    ``key + "_in_written"`` when it runs inside the files' writing (``simulation_files.write``
    waits there for the figures of member 0; an ensemble's figure is waited for after it)."""
    original = getattr(owner, name)

    def timed(*args, **kwargs):
        started, cpu = time.perf_counter(), time.process_time()
        inside = into.get("writing", False) and key != "written"
        into["writing"] = into.get("writing", False) or key == "written"
        try:
            return original(*args, **kwargs)
        finally:
            if key == "written":
                into["writing"] = False
            wall, used = time.perf_counter() - started, time.process_time() - cpu
            for k in (key, key + "_in_written") if inside else (key,):
                into[k] = into.get(k, 0.0) + wall
                into[k + "_cpu"] = into.get(k + "_cpu", 0.0) + used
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
        folder.run_into = lambda p, out, runner=None, draw_apart=False: run_into(p, out, runner)
    imported, imported_cpu = time.perf_counter(), time.process_time()
    status = cli.entry_point(["run", *argv])
    ended, ended_cpu = time.perf_counter(), time.process_time()
    split = {"start": FIRST - launched, "imports": imported - FIRST}
    split["cpu"] = {"start": 0.0, "imports": imported_cpu}
    for phase, key in zip(PHASES[2:6], ("set_up", "stepping", "written", "figures")):
        split[phase] = spans.get(key, 0.0)
        split["cpu"][phase] = spans.get(key + "_cpu", 0.0)
    for times, end, within in ((split, ended - imported, "figures_in_written"),
                               (split["cpu"], ended_cpu - imported_cpu,
                                "figures_in_written_cpu")):
        times["files"] -= spans.get(within, 0.0)
        times["rest"] = end - sum(times[k] for k in PHASES[2:6])
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return {**split, "status": status, "self_cpu": usage.ru_utime + usage.ru_stime,
            "ended": ended}


if __name__ == "__main__":
    print(json.dumps(main(sys.argv[1:])))
