"""How often a process that ran our FMUs dies at exit (issue 22: SIGABRT, "corrupted
double-linked list", after complete results): N fresh processes of one workload, each exit
status counted.

    .venv/bin/python benchmarks/exit_aborts.py fmpy 85      # 3 FMUs in fmpy, 10 steps each
    .venv/bin/python benchmarks/exit_aborts.py ssps 120     # ssps run fig19b, 0.05 orbits

Prints the statuses and, for none aborted, the rule-of-three bound (3 / N at 95 %).
"""
from __future__ import annotations

import collections
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
FIG19B = REPO / "scenarios" / "paper" / "fig19b_dynamics_leo_thermal.toml"
FMPY = """
import sys
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
for path in sys.argv[1:]:
    md = read_model_description(path)
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(path),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName=md.modelName)
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    for k in range(10):
        fmu.doStep(currentCommunicationPoint=k * 5.0, communicationStepSize=5.0)
    fmu.terminate()
    fmu.freeInstance()
"""


def command(workload: str, fmus: Path, out: Path) -> list[str]:
    if workload == "fmpy":
        return [sys.executable, "-c", FMPY,
                *(str(fmus / f"{n}.fmu") for n in ("Environment", "Attitude", "Structure"))]
    return [sys.executable, "-m", "orchestrator.cli", "run", str(FIG19B),
            "--set", "simulation.orbits=0.05", "--set", f'simulation.fmu_dir="{fmus}"',
            "--out", str(out)]


def main(workload: str, runs: int) -> None:
    from orchestrator.run.fmus import build_fmus

    with tempfile.TemporaryDirectory(prefix="exit_aborts_") as work:
        fmus = Path(work) / "fmus"
        build_fmus(fmus)
        statuses = collections.Counter()
        for k in range(runs):
            done = subprocess.run(command(workload, fmus, Path(work) / f"run{k}"), cwd=REPO,
                                  capture_output=True, text=True)
            statuses[done.returncode] += 1
            if done.returncode != 0:
                print(f"run {k}: exit {done.returncode}: {done.stderr.strip()[-300:]}")
    print(f"{workload}: {runs} runs, exit statuses {dict(statuses)}")
    if set(statuses) == {0} and runs >= 3:
        print(f"no abort: the rate is below 1 in {runs / 3:.0f} at 95 % confidence")


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]))
