"""Load time of each FMU as a third-party Python host sees it: every load in a fresh process,
from a fresh extraction folder, without this project importable.

A load is instantiate → initialise → one 5 s step (numba compiles a kernel at its first call)
→ free, timed inside the process from before fmpy is imported. "first" runs with an empty
user cache (``XDG_CACHE_HOME`` pointed at a new folder), "second" in a new process with that
cache kept: the bundled components were copied there by the first load (``fmus.host``), so
numba finds the kernels it compiled. Through ``fmpy.fmi2.FMU2Slave`` (our extraction folder)
and ``fmpy.simulate_fmu`` (its own temporary folder per call). Target: second load <= 5 s.

    .venv/bin/python benchmarks/bench_fmu_load.py [NAME ...]
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from orchestrator.run.fmus import build_fmus  # noqa: E402

TARGET_S = 5.0
# the child drops the repository and the editable finder from its path (as a foreign host)
CHILD = """
import os, sys, time
start = time.perf_counter()
repo, venv = {repo!r}, os.path.join({repo!r}, ".venv")
sys.path[:] = [p for p in sys.path
               if p and (not p.startswith(repo) or p.startswith(venv + os.sep))]
sys.meta_path[:] = [f for f in sys.meta_path if "__editable__" not in str(f)]
import zipfile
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
print(time.perf_counter() - start)
"""


def load_time(fmu: Path, how: str, cache: Path, work: Path) -> float:
    """Seconds of one load of ``fmu`` in a new process (see the module docstring); a
    process that timed its load but then died at exit is reported, not hidden."""
    folder = Path(tempfile.mkdtemp(prefix="extract_", dir=work))
    env = {**os.environ, "XDG_CACHE_HOME": str(cache)}
    done = subprocess.run([sys.executable, "-I", "-c", CHILD.format(repo=str(REPO)), str(fmu),
                           str(folder), how], capture_output=True, text=True, env=env,
                          cwd=work, timeout=900)
    if not done.stdout.strip():
        raise RuntimeError(f"{fmu.name} via {how}: {done.stderr[-2000:]}")
    if done.returncode != 0:
        print(f"  {fmu.name} via {how}: exit status {done.returncode} after the load "
              f"({done.stderr.strip()[-200:]})", flush=True)
    return float(done.stdout.split()[-1])


def main(names: list[str]) -> None:
    with tempfile.TemporaryDirectory(prefix="bench_fmu_load_") as work:
        work = Path(work)
        fmus = build_fmus(work / "fmus")
        rows = []
        for name in names or ["Structure", "Attitude", "Environment"]:
            for how in ("FMU2Slave", "simulate_fmu"):
                cache = Path(tempfile.mkdtemp(prefix="cache_", dir=work))
                first = load_time(fmus[name], how, cache, work)
                second = load_time(fmus[name], how, cache, work)
                rows.append({"fmu": name, "host": how, "first_s": round(first, 2),
                             "second_s": round(second, 2),
                             "second_over_target": round(second / TARGET_S, 2)})
                print(f"{name:12s} {how:13s} first {first:6.2f} s  second {second:6.2f} s  "
                      f"({second / TARGET_S:.2f} x the {TARGET_S:.0f} s target)", flush=True)
        print(json.dumps(rows))


if __name__ == "__main__":
    main(sys.argv[1:])
