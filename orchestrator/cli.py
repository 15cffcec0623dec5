"""The ``ssps`` command — ``ssps run``, ``ssps converge``, ``ssps reproduce``, ``ssps
export-ssp``, ``ssps fmus build`` — and the only place where an outcome becomes an exit status.

Exit status: 0 success; 2 bad input (``BadInput``: message on stderr, nothing written): a bad
key or value, a number out of its range or beyond the machine's caps, a bad profile file, SSP
archive or FMU, an unwritable results folder or one in use by another run, an unreachable
scheduler; 1 a failure during the run (message on stderr; ``summary.json`` records it,
``complete: false``); 130 a run stopped by Ctrl-C or SIGTERM (what was computed is kept,
``complete: false``).
"""
from __future__ import annotations

import argparse
import sys
import traceback
from pathlib import Path

from orchestrator.safety.errors import BadInput
from orchestrator.safety.folders import check_writable
from orchestrator.safety.interrupts import stops_interrupt

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130
DEFAULT_RESULTS = Path("results")


def main(argv: list[str] | None = None) -> int:
    """Parse ``argv`` (default: the command line), run the command, return the exit status.
    SIGTERM stops a command as Ctrl-C does (``interrupts.stops_interrupt``)."""
    args = _parser().parse_args(argv)
    try:
        with stops_interrupt():
            return args.command(args)
    except BadInput as exc:
        print(f"ssps: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("ssps: interrupted (Ctrl-C or SIGTERM)", file=sys.stderr)
        return EXIT_INTERRUPTED


def _run(args: argparse.Namespace) -> int:
    """``ssps run FILE``: a scenario file or an SSP archive, as one run plan, into its folder.
    Bad input is found before anything is written: the folder is checked before any work,
    the system is loaded (each FMU once) before the folder is claimed."""
    plan, out = _plan(args.scenario, args.set, args.out)
    with plan:
        return _execute(plan, out, args.scheduler, plan.parallel)


def _converge(args: argparse.Namespace) -> int:
    """``ssps converge FILE``: a simulate scenario rerun at h, h/2, h/4 … over its
    predictable window (``run.step_convergence``), its runs on the engine."""
    from orchestrator.run.plan import from_scenario
    from orchestrator.run.step_convergence import checked_runner
    from orchestrator.scenario.file import load

    scenario = load(args.scenario, args.set)
    runner = checked_runner(scenario, args.levels, args.orbits)     # bad input: exit 2
    out = args.out or DEFAULT_RESULTS / f"{scenario.name}_convergence"
    check_writable(out)
    with from_scenario(scenario) as plan:        # its system loads: bad input before work
        return _execute(plan, out, args.scheduler, True, runner)


def _execute(plan, out: Path, scheduler: str | None, parallel: bool, runner=None) -> int:
    """Run ``plan`` (with ``runner``, or its kind's) into ``out`` on the engine of
    ``scheduler`` (serial unless ``parallel``); the exit status."""
    # Imported after the arguments: bad input is reported without loading the solvers.
    from orchestrator.engine.cluster import engine_for
    from orchestrator.run.folder import run_into

    engine = engine_for(parallel, scheduler)               # unreachable: exit 2
    try:
        with engine:
            summary = run_into(plan, out, runner)           # a busy folder: exit 2
    except BadInput:
        raise
    except Exception:
        traceback.print_exc()
        return EXIT_FAILED
    return _status(plan.name, summary, out)


def _plan(path: Path, overrides: list[str], out: Path | None):
    """(the run plan of the scenario file or SSP archive ``path``, its results folder)."""
    if path.suffix.lower() == ".ssp":
        from orchestrator.ssp.load import load_archive

        out = out or DEFAULT_RESULTS / path.stem
        check_writable(out)
        return load_archive(path, overrides), out
    from orchestrator.run.plan import from_scenario
    from orchestrator.scenario.file import load

    scenario = load(path, overrides)
    out = out or DEFAULT_RESULTS / scenario.name
    check_writable(out)
    return from_scenario(scenario), out


def _status(name: str, summary: dict, out: Path) -> int:
    """The exit status of a run that wrote ``summary``, said on stderr."""
    if "error" in summary:
        print(f"ssps: {name}: {summary['error']}", file=sys.stderr)
        return EXIT_FAILED
    if not summary["complete"]:
        print(f"ssps: {name}: interrupted; what was computed is in {out}", file=sys.stderr)
        return EXIT_INTERRUPTED
    print(f"ssps: {name}: results in {out}")
    return EXIT_OK


def _reproduce(args: argparse.Namespace) -> int:
    from orchestrator.report.reproduce import reproduce

    return EXIT_OK if reproduce(args.out or DEFAULT_RESULTS / "reproduce", args.set) \
        else EXIT_FAILED


def _export_ssp(args: argparse.Namespace) -> int:
    """``ssps export-ssp``: says first where our FMUs are built or reused
    (``simulation.fmu_dir``, relative to the current folder), since a first export builds
    them there."""
    from orchestrator.scenario.file import load
    from orchestrator.ssp.export import export

    scenario = load(args.scenario, args.set)
    fmu_dir = scenario.values.get("simulation.fmu_dir")
    if scenario.kind == "simulate" and fmu_dir:
        print(f"ssps: our FMUs are built (when missing or older than the sources) or reused "
              f"in {Path(fmu_dir).resolve()} (simulation.fmu_dir)")
    print(f"ssps: wrote {export(scenario, args.out)}; every parameter set in it is named "
          f"{scenario.name!r} (an importer that applies sets by name only, as Ecos, needs "
          f"that name)")
    return EXIT_OK


def _fmus_build(args: argparse.Namespace) -> int:
    from orchestrator.run.fmus import build_fmus

    for name, path in build_fmus(args.out or Path("fmus") / "dist").items():
        print(f"{name}: {path}")
    return EXIT_OK


def _folder(text: str) -> Path:
    """A folder argument; '' is refused (it meant the current folder, whose summary.json a
    run then deleted)."""
    if not text.strip():
        raise argparse.ArgumentTypeError(f"{text!r} is not a folder name")
    return Path(text)


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="ssps", description="Co-simulation of a large planar space structure suspended "
        "by multi-tethers (Ishimura & Higuchi 2007): statics, modes, sweeps and the dynamics "
        "through FMI 2.0 FMUs.")
    commands = parser.add_subparsers(required=True, metavar="COMMAND")
    run = commands.add_parser("run", help="run one scenario file or SSP archive")
    run.add_argument("scenario", type=Path, help="scenario TOML file or SSP archive (.ssp)")
    run.add_argument("--out", type=_folder,
                     help="results folder (default results/<scenario name>)")
    run.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                     help="override a dotted key with a TOML value, e.g. tethers.diameter=2e-4")
    run.add_argument("--scheduler", metavar="ADDRESS",
                     help="a sweep's points or an ensemble's members on the Dask scheduler at "
                     "ADDRESS (tcp://host:port); "
                     "default: an embedded 2-worker LocalCluster; 'none': serially")
    run.set_defaults(command=_run)
    converge = commands.add_parser("converge", help="rerun a simulate scenario at h, h/2, h/4 "
                                   "over its predictable window: observed orders and "
                                   "Richardson's error estimates")
    converge.add_argument("scenario", type=Path, help="scenario TOML file (kind simulate)")
    converge.add_argument("--out", type=_folder,
                          help="results folder (default results/<scenario name>_convergence)")
    converge.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                          help="override a dotted key, e.g. simulation.solver=monolithic")
    converge.add_argument("--levels", type=int, default=3, metavar="N",
                          help="steps h, h/2, … h/2^(N-1), N from 3 to 5 (default 3)")
    converge.add_argument("--orbits", type=float, metavar="X",
                          help="the window in orbits (default: up to the earliest horizon of "
                          "a twin at h)")
    converge.add_argument("--scheduler", metavar="ADDRESS",
                          help="the runs on the Dask scheduler at ADDRESS; default: an "
                          "embedded 2-worker LocalCluster; 'none': serially")
    converge.set_defaults(command=_converge)
    reproduce = commands.add_parser("reproduce", help="run every paper and Sun scenario and "
                                    "write report.md against the published numbers")
    reproduce.add_argument("--out", type=_folder, help="folder (default results/reproduce)")
    reproduce.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                           help="override a key in every scenario that has it, e.g. "
                           "simulation.orbits=0.1 for a quick pass")
    reproduce.set_defaults(command=_reproduce)
    fmus = commands.add_parser("fmus", help="FMI 2.0 co-simulation FMUs of the components")
    fmus_commands = fmus.add_subparsers(required=True, metavar="ACTION")
    build = fmus_commands.add_parser("build", help="build the FMU of every registered "
                                     "component (skipped when newer than its sources)")
    build.add_argument("--out", type=_folder, help="folder (default fmus/dist)")
    build.set_defaults(command=_fmus_build)
    export = commands.add_parser("export-ssp", help="write a simulate scenario as an SSP 1.0 "
                                 "archive (SystemStructure.ssd + the FMUs in resources/)")
    export.add_argument("scenario", type=Path, help="scenario TOML file (kind simulate)")
    export.add_argument("-o", "--out", type=Path, required=True, help="the .ssp file to write")
    export.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="override a dotted key, e.g. simulation.orbits=1")
    export.set_defaults(command=_export_ssp)
    return parser


if __name__ == "__main__":
    sys.exit(main())
