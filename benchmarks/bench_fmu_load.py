"""Load time of each FMU as a third-party host sees it: every load a whole new process, from a
fresh extraction folder, without this project importable.

A load is instantiate → initialise → one 5 s step (numba loads or compiles a kernel at its
first call) → free, timed from outside as a whole process (what a user waits for). "first"
runs with an empty user cache (``XDG_CACHE_HOME`` pointed at a new folder), "second" in a new
process with that cache kept. Hosts: ``fmpy.fmi2.FMU2Slave`` (our extraction folder),
``fmpy.simulate_fmu`` (its own temporary folder per call) and a C host that does not embed
Python (``tests/fmus/c_host.c``). On this machine's CPU the kernels come from the FMU
(``fmus/kernels.py``); ``--other-cpu`` makes numba compile for another CPU
(``NUMBA_CPU_NAME=generic``), where the first load compiles once and the second loads what it
kept (through ``FMU2Slave`` only: the compile is the same in every host). Targets (issue 21): first load <= 15 s, second <= 5 s. Prints each time, its ratio to
the target and the load average beside it (a shared machine: compare figures of one run).

    .venv/bin/python benchmarks/bench_fmu_load.py [--other-cpu] [NAME ...]
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
import zipfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from fmus.native import FMI_HEADERS  # noqa: E402
from orchestrator.run.fmus import build_fmus  # noqa: E402

TARGETS_S = {"first": 15.0, "second": 5.0}
HOSTS = ("FMU2Slave", "simulate_fmu", "C host")
# the child drops the repository and the editable finder from its path (as a foreign host)
CHILD = """
import os, sys, zipfile
repo, venv = {repo!r}, os.path.join({repo!r}, ".venv")
sys.path[:] = [p for p in sys.path
               if p and (not p.startswith(repo) or p.startswith(venv + os.sep))]
sys.meta_path[:] = [f for f in sys.meta_path if "__editable__" not in str(f)]
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave
fmu, folder, how = sys.argv[1], sys.argv[2], sys.argv[3]
if how == "simulate_fmu":
    simulate_fmu(fmu, stop_time=5.0, step_size=5.0, output_interval=5.0)
else:
    md = read_model_description(fmu)
    zipfile.ZipFile(fmu).extractall(folder)
    slave = FMU2Slave(guid=md.guid, unzipDirectory=folder,
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bench")
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    slave.doStep(currentCommunicationPoint=0.0, communicationStepSize=5.0)
    slave.terminate()
    slave.freeInstance()
"""


def c_host(work: Path) -> Path:
    """The C host of the FMU tests, compiled into ``work``."""
    exe = work / "c_host"
    subprocess.run([shutil.which("cc") or "gcc", "-O1", f"-I{FMI_HEADERS}",
                    str(REPO / "tests" / "fmus" / "c_host.c"), "-o", str(exe), "-ldl"],
                   check=True)
    return exe


def command(fmu: Path, how: str, folder: Path, host: Path) -> list[str]:
    """The command line of one load of ``fmu`` by the host ``how``."""
    if how != "C host":
        return [sys.executable, "-I", "-c", CHILD.format(repo=str(REPO)), str(fmu),
                str(folder), how]
    with zipfile.ZipFile(fmu) as archive:
        archive.extractall(folder)
        guid = archive.read("modelDescription.xml").decode().split('guid="')[1].split('"')[0]
    return [str(host), str(folder / "binaries" / "linux64" / f"{fmu.stem}.so"),
            (folder / "resources").as_uri(), guid, "5.0", "1", "--"]


def load_time(fmu: Path, how: str, cache: Path, work: Path, host: Path, env: dict) -> float:
    """Wall seconds of one load of ``fmu`` in a new process (module docstring); a process
    that failed, or died at exit, is reported, not hidden."""
    folder = Path(tempfile.mkdtemp(prefix="extract_", dir=work))
    env = {k: v for k, v in {**os.environ, **env, "XDG_CACHE_HOME": str(cache)}.items()
           if k not in ("PYTHONPATH", "LD_PRELOAD")}
    start = time.perf_counter()
    done = subprocess.run(command(fmu, how, folder, host), capture_output=True, text=True,
                          env=env, cwd=work, timeout=1800)
    seconds = time.perf_counter() - start
    if done.returncode != 0:
        print(f"  {fmu.name} via {how}: exit status {done.returncode} "
              f"({done.stderr.strip()[-300:]})", flush=True)
    return seconds


def main(args: list[str]) -> None:
    other = "--other-cpu" in args
    names = [a for a in args if not a.startswith("--")] or ["Structure", "Attitude",
                                                            "Environment"]
    env = {"NUMBA_CPU_NAME": "generic"} if other else {}
    with tempfile.TemporaryDirectory(prefix="bench_fmu_load_") as work:
        work = Path(work)
        fmus, host, rows = build_fmus(work / "fmus"), c_host(work), []
        for name in names:
            for how in HOSTS[:1] if other else HOSTS:
                cache = Path(tempfile.mkdtemp(prefix="cache_", dir=work))
                row = {"fmu": name, "host": how, "other_cpu": other,
                       "load_average": os.getloadavg()[0]}
                for which in ("first", "second"):
                    row[f"{which}_s"] = round(load_time(fmus[name], how, cache, work, host,
                                                        env), 2)
                print(f"{name:12s} {how:13s} first {row['first_s']:6.2f} s "
                      f"({row['first_s'] / TARGETS_S['first']:.2f} x target)  second "
                      f"{row['second_s']:6.2f} s ({row['second_s'] / TARGETS_S['second']:.2f}"
                      f" x target)  load average {row['load_average']:.1f}", flush=True)
                rows.append(row)
        print(json.dumps(rows))


if __name__ == "__main__":
    main(sys.argv[1:])
