"""The ``ssps`` command: ``ssps run SCENARIO.toml``, ``ssps reproduce``, ``ssps fmus build``.

Exit status: 0 success; 2 bad input (message on stderr, nothing written): a bad key or value,
a number out of its range or beyond the machine's caps, a bad profile file, SSP archive or
FMU, an unwritable results folder or one in use by another run; 1 a failure during the run
(message on stderr; ``summary.json`` records it, ``complete: false``); 130 a run stopped by
Ctrl-C or SIGTERM (what was computed is kept, ``complete: false``).
"""
from __future__ import annotations

import argparse
import sys
import traceback
from pathlib import Path

from orchestrator.safety.folders import check_writable, claimed
from orchestrator.safety.interrupts import stops_interrupt
from orchestrator.scenario.file import ScenarioError, load

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130
DEFAULT_RESULTS = Path("results")


def main(argv: list[str] | None = None) -> int:
    """Parse ``argv`` (default: the command line), run the command, return the exit status.
    SIGTERM stops a command as Ctrl-C does (``interrupts.stops_interrupt``)."""
    args = _parser().parse_args(argv)
    try:
        with stops_interrupt():
            return args.command(args)
    except ScenarioError as exc:
        print(f"ssps: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("ssps: interrupted (Ctrl-C or SIGTERM)", file=sys.stderr)
        return EXIT_INTERRUPTED


def _run(args: argparse.Namespace) -> int:
    if args.scenario.suffix.lower() == ".ssp":      # an SSP archive (orchestrator.ssp.archive)
        from orchestrator.ssp.archive import run_command

        return run_command(args.scenario, args.out, args.set)
    scenario = load(args.scenario, args.set)
    out = args.out or DEFAULT_RESULTS / scenario.name
    check_writable(out)                             # before any work
    # Imported after validation: bad input is reported without loading the solvers.
    from orchestrator.engine.cluster import engine_for
    from orchestrator.run.folder import execute
    from orchestrator.run.simulate import preflight

    preflight(scenario)
    engine = engine_for(scenario, args.scheduler)   # an unreachable scheduler: exit 2 here
    try:
        with claimed(out), engine:                  # a folder in use by another run: exit 2
            summary = execute(scenario, out)
    except ScenarioError:                           # bad input, reported by main
        raise
    except Exception:
        traceback.print_exc()
        return EXIT_FAILED
    if "error" in summary:
        print(f"ssps: {scenario.name}: {summary['error']}", file=sys.stderr)
        return EXIT_FAILED
    if False in (summary.get("simulate", {}).get("complete"),
                 summary.get("sweep", {}).get("complete")):
        print(f"ssps: {scenario.name}: interrupted; what was computed is in {out}",
              file=sys.stderr)
        return EXIT_INTERRUPTED
    print(f"ssps: {scenario.name}: results in {out}")
    return EXIT_OK


def _reproduce(args: argparse.Namespace) -> int:
    from orchestrator.report.reproduce import reproduce

    return EXIT_OK if reproduce(args.out or DEFAULT_RESULTS / "reproduce", args.set) \
        else EXIT_FAILED


def _export_ssp(args: argparse.Namespace) -> int:
    from orchestrator.ssp.archive import export_command

    return export_command(args.scenario, args.out, args.set)


def _fmus_build(args: argparse.Namespace) -> int:
    from orchestrator.scenario.registry import build_fmus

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
    parser = argparse.ArgumentParser(prog="ssps", description="Planar space structure on "
                                     "multi-tethers (Ishimura & Higuchi 2007): statics and modes.")
    commands = parser.add_subparsers(required=True, metavar="COMMAND")
    run = commands.add_parser("run", help="run one scenario file")
    run.add_argument("scenario", type=Path, help="scenario TOML file or SSP archive (.ssp)")
    run.add_argument("--out", type=_folder,
                     help="results folder (default results/<scenario name>)")
    run.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                     help="override a dotted key with a TOML value, e.g. tethers.diameter=2e-4")
    run.add_argument("--scheduler", metavar="ADDRESS",
                     help="a sweep's points on the Dask scheduler at ADDRESS (tcp://host:port); "
                     "default: an embedded 2-worker LocalCluster; 'none': serially")
    run.set_defaults(command=_run)
    reproduce = commands.add_parser("reproduce", help="run every paper scenario and write "
                                    "report.md against the published numbers")
    reproduce.add_argument("--out", type=_folder, help="folder (default results/reproduce)")
    reproduce.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                           help="override a key in every scenario that has it, e.g. "
                           "simulation.orbits=0.1 for a quick pass")
    reproduce.set_defaults(command=_reproduce)
    fmus = commands.add_parser("fmus", help="FMI 2.0 co-simulation FMUs of the components")
    fmus_commands = fmus.add_subparsers(required=True, metavar="ACTION")
    build = fmus_commands.add_parser("build", help="build Structure, Environment, Attitude and "
                                     "AttitudeQuaternion .fmu (skipped when newer than the "
                                     "sources)")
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
