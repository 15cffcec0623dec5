"""The kernels an FMU carries (fmus/kernels.py) and what a load reads (fmus/host.py,
components/kernel_cache.py), each load in a fresh process and folder with an empty user
cache, without this project importable, as a foreign Python host loads our FMUs."""
from __future__ import annotations

import json
import os
import pickle
import shutil
import signal
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import pytest

from components import kernel_files
from fmi_driver import FOREIGN_HOST, REPO

# fmpy's FMU2Slave with a logger printing every message (debug logging on), from a folder of
# its own, as a Python host without this project
LOAD = FOREIGN_HOST + """
import tempfile, zipfile
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave
fmu = sys.argv[1]
md = read_model_description(fmu)
folder = tempfile.mkdtemp(dir=os.getcwd())
zipfile.ZipFile(fmu).extractall(folder)
{limit}
slave = FMU2Slave(guid=md.guid, unzipDirectory=folder, instanceName='load',
                  modelIdentifier=md.coSimulation.modelIdentifier)
slave.instantiate(loggingOn=True)
slave.setupExperiment(startTime=0.0)
slave.enterInitializationMode()
slave.exitInitializationMode()
slave.doStep(currentCommunicationPoint=0.0, communicationStepSize=5.0)
slave.terminate()
slave.freeInstance()
print('loaded')
"""


# writes beyond 1 kB fail from the FMU's instantiation on, as on a full disk (EFBIG for ENOSPC);
# no bytecode then: Python would write a .pyc cut at 1 kB without an error (-I ignores
# PYTHONDONTWRITEBYTECODE), which every later import of that module fails on
FULL_DISK = ("import resource, signal, sys; sys.dont_write_bytecode = True; "
             "signal.signal(signal.SIGXFSZ, signal.SIG_IGN); "
             "resource.setrlimit(resource.RLIMIT_FSIZE, (1000, resource.RLIM_INFINITY))")


def load(fmu: Path, cache: Path, work: Path, limit: str = "", **env
         ) -> subprocess.CompletedProcess:
    """One load of ``fmu`` in a new process with the user cache ``cache``; its output."""
    work.mkdir(parents=True, exist_ok=True)
    script = LOAD.replace("{limit}", limit)
    done = subprocess.run([sys.executable, "-I", "-c", script, str(fmu)],
                          cwd=work, capture_output=True, text=True, timeout=900,
                          env={**os.environ, "XDG_CACHE_HOME": str(cache), **env})
    assert "loaded" in done.stdout, done.stdout[-2000:] + done.stderr[-2000:]
    return done


def members(fmu: Path) -> dict[str, bytes]:
    with zipfile.ZipFile(fmu) as archive:
        return {info.filename: archive.read(info) for info in archive.infolist()}


def rewritten(fmu: Path, out: Path, changes: dict[str, bytes]) -> Path:
    """A copy of ``fmu`` at ``out`` with the members ``changes`` replaced or added."""
    entries = members(fmu) | changes
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as archive:
        for name, data in entries.items():
            archive.writestr(name, data)
    return out


def kernels_of(fmu: Path) -> dict[str, bytes]:
    return {n: d for n, d in members(fmu).items() if n.startswith("resources/kernels/")}


def test_our_fmus_carry_their_kernels_compiled_for_this_cpu(fmu_paths):
    from numba.core.registry import cpu_target

    cpu = cpu_target.target_context.codegen().magic_tuple()[1]
    for name in ("Structure", "Attitude", "AttitudeQuaternion"):
        runtime = json.loads(members(fmu_paths[name])["resources/runtime.json"])
        assert runtime["kernel_cpu"] == cpu
        carried = kernels_of(fmu_paths[name])
        assert carried, f"{name} carries no kernels"
        for data in carried.values():
            kernel_files.decode(data)                     # each whole
    assert any("panel_step_outputs" in n for n in kernels_of(fmu_paths["Structure"]))
    assert kernels_of(fmu_paths["Environment"]) == {}, "no kernel: nothing carried"


def test_a_first_load_on_the_build_cpu_compiles_nothing(fmu_paths, tmp_path):
    """The Structure with an empty user cache: its kernels come from the FMU (about 2 s in
    place of a minute's compiling: benchmarks/bench_fmu_load.py), and nothing is written."""
    done = load(fmu_paths["Structure"], tmp_path / "cache", tmp_path / "work")
    assert "compiling" not in done.stdout + done.stderr
    assert not (tmp_path / "cache").exists()


@pytest.mark.parametrize("planted", ["components", "kernels"])
def test_a_foreign_fmu_cannot_change_the_code_our_fmus_run(fmu_paths, tmp_path, planted):
    """Somebody else's FMU: our Attitude.fmu, runtime.json and all, but for one module that
    leaves a mark, or with kernel pickles that leave one, named as its own torque_power's and
    as every kernel our Structure carries. Loaded once, then our Attitude and our Structure,
    in new processes sharing one user cache: ours must run our code. On the old code both
    went through: the first-load cache, trusted by its name, kept the foreign components and
    numba's cache files (an index pickle planted for the Structure's step ran in our next
    Structure load)."""
    marker = tmp_path / "marker"
    ours = fmu_paths["Attitude"]
    if planted == "components":
        name = "resources/components/orbit.py"
        changes = {name: members(ours)[name] + f"\nopen({str(marker)!r}, 'a').close()\n"
                   .encode()}
    else:
        names = [n for n in kernels_of(ours) if "torque_power" in n]
        names += list(kernels_of(fmu_paths["Structure"]))
        changes = {n: kernel_files.encode(pickle.dumps(_Mark(marker))) for n in names}
    foreign = rewritten(ours, tmp_path / "Attitude.fmu", changes)
    cache = tmp_path / "cache"
    load(foreign, cache, tmp_path / "foreign")
    assert marker.exists(), "the foreign FMU ran its own code, in its own process"
    marker.unlink()
    for name in ("Attitude", "Structure"):
        done = load(fmu_paths[name], cache, tmp_path / name)
        assert not marker.exists(), f"our {name} ran the foreign FMU's code"
        assert "compiling" not in done.stdout + done.stderr


class _Mark:
    """A pickle that leaves ``marker`` when read (what a hostile kernel file can do)."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return (open, (self.marker, "a"))


def test_a_damaged_kernel_in_the_fmu_is_compiled_instead(fmu_paths, tmp_path):
    """A truncated kernel in the FMU: the load works, compiling that kernel, and says so."""
    ours = fmu_paths["AttitudeQuaternion"]
    name = next(n for n in kernels_of(ours) if "euler_equation" in n)
    damaged = rewritten(ours, tmp_path / "AttitudeQuaternion.fmu",
                        {name: kernels_of(ours)[name][:1000]})
    done = load(damaged, tmp_path / "cache", tmp_path / "work")
    assert "is not used: its content does not match its SHA-256" in done.stdout
    assert "compiling components.attitude.dynamics.euler_equation" in done.stderr


@pytest.mark.slow
def test_another_cpu_compiles_once_and_says_so(fmu_paths, tmp_path):
    """The Attitude where numba compiles for another CPU (NUMBA_CPU_NAME): the first load
    compiles, tells the FMU log (a warning) and stderr (a line per kernel), and keeps the
    kernels; so does one whose disk cannot take them (a 1 kB file size limit), with a warning
    and nothing left behind; the load after compiles nothing."""
    cache, other = tmp_path / "cache", {"NUMBA_CPU_NAME": "generic"}
    (cache / "ssps-cosim" / "kernels").mkdir(parents=True)
    full = load(fmu_paths["Attitude"], cache, tmp_path / "full", limit=FULL_DISK, **other)
    assert "cannot be kept" in full.stdout and "File too large" in full.stdout
    assert os.listdir(cache / "ssps-cosim" / "kernels") == []
    first = load(fmu_paths["Attitude"], cache, tmp_path / "work", **other)
    assert "compiling numba kernels for this CPU, generic (the FMU's are compiled for" \
        in first.stdout                                   # fmpy prints the FMU log here
    assert "[WARNING]" in first.stdout
    assert "ssps-cosim: compiled components.attitude.dynamics.step_response in" in first.stderr
    second = load(fmu_paths["Attitude"], cache, tmp_path / "work", **other)
    assert "compiling" not in second.stdout + second.stderr


def test_a_killed_build_leaves_nothing_behind(tmp_path):
    """``ssps fmus build`` killed with -9 while it loads a built FMU to record its kernels:
    the next build into that folder removes the staging folder, and no build writes a
    temporary file outside it (pythonfmu's own included)."""
    out, temporary = tmp_path / "dist", tmp_path / "tmp"
    temporary.mkdir()
    env = {**os.environ, "TMPDIR": str(temporary)}
    build = subprocess.Popen([sys.executable, "-m", "orchestrator.cli", "fmus", "build",
                              "--out", str(out)], cwd=REPO, env=env,
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 600
    while not list(out.glob(".ssps_fmu_*/.kernels_*")) and time.monotonic() < deadline:
        time.sleep(0.05)
    build.send_signal(signal.SIGKILL)
    build.wait()
    assert list(out.glob(".ssps_fmu_*")), "killed while staging"
    subprocess.run([sys.executable, "-m", "orchestrator.cli", "fmus", "build", "--out",
                    str(out)], cwd=REPO, env=env, check=True, capture_output=True,
                   timeout=900)
    assert sorted(p.name for p in out.iterdir() if p.name.startswith(".")) == [".build.lock"]
    assert os.listdir(temporary) == []
    shutil.rmtree(out)
