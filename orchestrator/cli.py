"""The ``ssps`` command — ``ssps run``, ``ssps converge``, ``ssps reproduce``, ``ssps
export-ssp``, ``ssps fmus build``, ``ssps linearize`` — and the only place where an outcome
becomes an exit status.

Exit status: 0 success; 2 bad input (``BadInput``: message on stderr, nothing written): a bad
key or value, a number out of its range or beyond the machine's caps, a bad profile file, SSP
archive or FMU, an unwritable results folder or one in use by another run, an unreachable
scheduler; 1 a failure during the run, or of the machine (a full disk, ``ulimit -f``, also
while an FMU is extracted: ``MachineFailure``) (message on stderr; ``summary.json`` records it,
``complete: false``, when a run had begun); 130 a run stopped by Ctrl-C or SIGTERM (what was
computed is kept, ``complete: false``).
"""
from __future__ import annotations

import argparse
import gc
import sys
import traceback
from pathlib import Path

from orchestrator.safety.errors import BadInput, MachineFailure, of_the_machine
from orchestrator.safety.folders import check_writable
from orchestrator.safety.interrupts import stops_interrupt

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130
DEFAULT_RESULTS = Path("results")


def main(argv: list[str] | None = None, exiting: bool = False) -> int:
    """Parse ``argv`` (default: the command line), run the command, return the exit status.
    SIGTERM stops a command as Ctrl-C does (``interrupts.stops_interrupt``); ``exiting``:
    the process exits after, and ignores both once the command has returned."""
    args = _parser().parse_args(argv)
    try:
        with stops_interrupt(then_exits=exiting):
            return args.command(args)
    except BadInput as exc:
        print(f"ssps: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except MachineFailure as exc:
        print(f"ssps: {exc}", file=sys.stderr)
        return EXIT_FAILED
    except KeyboardInterrupt:
        print("ssps: interrupted (Ctrl-C or SIGTERM)", file=sys.stderr)
        return EXIT_INTERRUPTED


def entry_point(argv: list[str] | None = None) -> int:
    """The ``ssps`` executable: ``main``, then an exit without the interpreter's last
    collection of cycles (``gc.freeze``), which walked every object the run made — numba's
    compiler, the FMUs, the records — to free memory the exit frees anyway: 0.5 s of the
    end of every run on a loaded machine (0.74 → 0.25 s from the run's end to its exit).
    Ctrl-C and SIGTERM are ignored once the command has returned: the process only exits."""
    status = main(argv, exiting=True)
    gc.freeze()
    return status


def _run(args: argparse.Namespace) -> int:
    """``ssps run FILE``: a scenario file or an SSP archive, as one run plan, into its folder.
    Bad input is found before anything is written: the folder is checked before any work,
    the system is loaded (each FMU once) before the folder is claimed."""
    from orchestrator.run.folder import OUTPUTS

    plan, out = _plan(args.scenario, args.set, args.out, OUTPUTS)
    return _execute(plan, out, args.scheduler, plan.parallel, draw_apart=True,
                    tasks=plan.tasks)


def _converge(args: argparse.Namespace) -> int:
    """``ssps converge FILE``: a simulate scenario rerun at h, h/2, h/4 … over its
    predictable window (``run.step_convergence``), its runs on the engine."""
    from orchestrator.run.folder import OUTPUTS
    from orchestrator.run.plan import from_scenario
    from orchestrator.run.step_convergence import checked_runner
    from orchestrator.scenario.file import load

    scenario = load(args.scenario, args.set)
    runner = checked_runner(scenario, args.levels, args.orbits)     # bad input: exit 2
    out = args.out or DEFAULT_RESULTS / f"{scenario.name}_convergence"
    check_writable(out, outputs=OUTPUTS)
    return _execute(from_scenario(scenario), out, args.scheduler, True, runner)


def _execute(plan, out: Path, scheduler: str | None, parallel: bool, runner=None,
             draw_apart: bool = False, tasks: int | None = None) -> int:
    """Run ``plan`` (with ``runner``, or its kind's; ``run_into``'s ``draw_apart``) into
    ``out`` on the engine of ``scheduler`` (serial unless ``parallel``; ``tasks`` at once at
    most), the plan closed after; the exit status."""
    # Imported after the arguments: bad input is reported without loading the solvers.
    from orchestrator.engine.cluster import engine_for
    from orchestrator.run.folder import run_into

    summary = None
    try:
        with plan:
            try:
                engine = engine_for(parallel, scheduler, tasks)  # unreachable: exit 2
                with engine:
                    summary = run_into(plan, out, runner, draw_apart)  # a busy folder: exit 2
            except (BadInput, MachineFailure):
                raise
            except Exception as exc:
                if not of_the_machine(exc):            # a full disk says so in one line
                    traceback.print_exc()
                print(f"ssps: {plan.name}: {type(exc).__name__}: {exc}", file=sys.stderr)
                return EXIT_FAILED
    except KeyboardInterrupt:
        if summary is None:
            raise
        # summary.json was written: the run's outcome is what it says, not the stop
        print(f"ssps: {plan.name}: stopped while closing, after summary.json was written",
              file=sys.stderr)
    return _status(plan.name, summary, out)


def _plan(path: Path, overrides: list[str], out: Path | None, outputs: tuple[str, ...]):
    """(the run plan of the scenario file or SSP archive ``path``, its results folder),
    the folder checked before the plan is made (writable, none of the ``outputs`` a folder)."""
    if path.suffix.lower() == ".ssp":
        from orchestrator.ssp.load import load_archive

        out = out or DEFAULT_RESULTS / path.stem
        check_writable(out, outputs=outputs)
        return load_archive(path, overrides), out
    from orchestrator.run.plan import from_scenario
    from orchestrator.scenario.file import load

    scenario = load(path, overrides)
    out = out or DEFAULT_RESULTS / scenario.name
    check_writable(out, outputs=outputs)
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


def _linearize(args: argparse.Namespace) -> int:
    from orchestrator.run.linearize import command

    return command(args.scenario, args.out, args.set, args.node, args.output)


def _node(text: str) -> tuple[int, int]:
    """A tether node ``i,j``."""
    try:
        i, j = (int(part) for part in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a node i,j") from None
    return i, j


def _folder(text: str) -> Path:
    """A folder argument; '' is refused (it meant the current folder, whose summary.json a
    run then deleted)."""
    if not text.strip():
        raise argparse.ArgumentTypeError(f"{text!r} is not a folder name")
    return Path(text)


def _scheduler(text: str) -> str:
    """A ``--scheduler`` argument: ``none``, or a Dask scheduler address checked now
    (``engine.scheduler.checked_address``: '' ran a local cluster without a word)."""
    from orchestrator.engine.cluster import SERIAL
    from orchestrator.engine.scheduler import checked_address

    if text == SERIAL:
        return text
    try:
        return checked_address(text)
    except BadInput as exc:
        raise argparse.ArgumentTypeError(str(exc).removeprefix("--scheduler ")) from None


def _scenario_arguments(command: argparse.ArgumentParser, what: str, folder: str,
                        example: str) -> None:
    """A command's scenario file (``what``), ``--out`` (default ``results/<folder>``) and
    ``--set`` overrides (``example``)."""
    command.add_argument("scenario", type=Path, help=what)
    command.add_argument("--out", type=_folder, help=f"results folder (default results/{folder})")
    command.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                         help=f"override a dotted key {example}")


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="ssps", description="Co-simulation of a large planar space structure suspended "
        "by multi-tethers (Ishimura & Higuchi 2007): statics, modes, sweeps and the dynamics "
        "through FMI 2.0 FMUs.")
    commands = parser.add_subparsers(required=True, metavar="COMMAND")
    run = commands.add_parser("run", help="run one scenario file or SSP archive")
    _scenario_arguments(run, "scenario TOML file or SSP archive (.ssp)", "<scenario name>",
                        "with a TOML value, e.g. tethers.diameter=2e-4")
    run.add_argument("--scheduler", metavar="ADDRESS", type=_scheduler,
                     help="a sweep's points or an ensemble's members on the Dask scheduler at "
                     "ADDRESS (tcp://host:port); "
                     "default: an embedded LocalCluster of up to 2 workers; 'none': serially")
    run.set_defaults(command=_run)
    converge = commands.add_parser("converge", help="rerun a simulate scenario at h, h/2, h/4 "
                                   "over its predictable window: observed orders and "
                                   "Richardson's error estimates")
    _scenario_arguments(converge, "scenario TOML file (kind simulate)",
                        "<scenario name>_convergence", ", e.g. simulation.solver=monolithic")
    converge.add_argument("--levels", type=int, default=3, metavar="N",
                          help="steps h, h/2, … h/2^(N-1), N from 3 to 5 (default 3)")
    converge.add_argument("--orbits", type=float, metavar="X",
                          help="the window in orbits (default: up to the earliest horizon of "
                          "a twin at h)")
    converge.add_argument("--scheduler", metavar="ADDRESS", type=_scheduler,
                          help="the runs on the Dask scheduler at ADDRESS; default: an "
                          "embedded LocalCluster of up to 2 workers; 'none': serially")
    converge.set_defaults(command=_converge)
    reproduce = commands.add_parser("reproduce", help="run every paper, Sun and control "
                                    "scenario (simulations with their twins) and the "
                                    "ensembles, and write report.md against the published "
                                    "numbers")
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
    linear = commands.add_parser("linearize", help="the linear model (A, B, C, D) of a simulate "
                                 "scenario's system about its equilibrium: .npz and .mat")
    _scenario_arguments(linear, "scenario TOML file (kind simulate)", "<scenario name>_linear",
                        ", e.g. tethers.diameter=2e-4")
    linear.add_argument("--node", action="append", type=_node, metavar="I,J",
                        help="a tether node whose w and tension are outputs (repeatable; "
                        "default: the centre, a corner and two edge middles)")
    linear.add_argument("--output", action="append", default=[], metavar="NAME",
                        help="another output by name, e.g. Structure.torque_y")
    linear.set_defaults(command=_linearize)
    export = commands.add_parser("export-ssp", help="write a simulate scenario as an SSP 1.0 "
                                 "archive (SystemStructure.ssd + the FMUs in resources/)")
    export.add_argument("scenario", type=Path, help="scenario TOML file (kind simulate)")
    export.add_argument("-o", "--out", type=Path, required=True, help="the .ssp file to write")
    export.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="override a dotted key, e.g. simulation.orbits=1")
    export.set_defaults(command=_export_ssp)
    return parser


if __name__ == "__main__":
    sys.exit(entry_point())
