"""The compiled kernels an FMU carries: ``bundle_kernels(fmu, component)``.

The built FMU of a component whose code reaches a kernel (``kernel_sources.uses_kernels``)
is loaded once in a new Python process, as a host would load it (fmpy's ``FMU2Slave``:
instantiate, initialise with its start values, two steps of the default experiment's step,
every output read), while ``components.kernel_cache.record`` writes each numba kernel the
load uses into a folder, loaded from the machine's store or compiled there (the first build
on a machine compiles them, a minute or more, and says so on stderr). The kernels are then
added to the archive as ``resources/kernels/``: on any machine with the build machine's CPU
the first load of the FMU compiles nothing (docs/compilation.md). A load that fails is a
failed build, with the process's messages.

    python -m fmus.kernels FMU FOLDER     # the load itself, recording into FOLDER
"""
from __future__ import annotations

import collections
import ctypes
import logging
import os
import signal
import subprocess
import sys
import tempfile
import threading
import zipfile
from pathlib import Path

from components.kernel_files import SUFFIX
from components.kernel_sources import uses_kernels
from fmus.host import KERNELS

REPO = Path(__file__).resolve().parents[1]
STEPS = 2
TIMEOUT_S = 3600            # compiling every kernel takes 1-3 min on a busy 2-core machine


class KernelBuildError(RuntimeError):
    """The built FMU could not be loaded to record its kernels."""


def _die_with_parent() -> None:
    """In the child: SIGKILL when the build dies (Linux ``prctl(PR_SET_PDEATHSIG)``), so a
    build killed with -9 leaves no load writing into its staging folder."""
    ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)


def bundle_kernels(fmu: Path, component: type) -> int:
    """Add the kernels a first load of ``fmu``, the FMU of ``component``, uses to it as
    ``resources/kernels/``; their number. The load's messages (compiling, ...) are shown on
    stderr as they come. A component whose code reaches no kernel is not loaded."""
    if not uses_kernels(component.__module__):
        return 0
    fmu = Path(fmu).resolve()
    with tempfile.TemporaryDirectory(prefix=".kernels_", dir=fmu.parent) as folder:
        env = {**os.environ, "PYTHONPATH": os.pathsep.join(
            [str(REPO), *filter(None, [os.environ.get("PYTHONPATH")])])}
        load = subprocess.Popen([sys.executable, "-m", "fmus.kernels", str(fmu), folder],
                                cwd=folder, env=env, stdin=subprocess.DEVNULL,
                                preexec_fn=_die_with_parent,
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        watchdog = threading.Timer(TIMEOUT_S, load.kill)
        watchdog.start()
        tail = collections.deque(maxlen=40)
        try:
            for line in load.stdout:
                tail.append(line)
                if line.startswith("ssps-cosim: "):
                    print(line, end="", file=sys.stderr, flush=True)
        finally:
            watchdog.cancel()
        if load.wait() != 0:
            raise KernelBuildError(f"{fmu.name}: its first load failed (exit status "
                                   f"{load.returncode}):\n{''.join(tail)}")
        kernels = sorted(Path(folder).glob(f"*{SUFFIX}"))
        with zipfile.ZipFile(fmu, "a", zipfile.ZIP_DEFLATED) as archive:
            for path in kernels:
                archive.write(path, f"resources/{KERNELS}/{path.name}")
    return len(kernels)


def _load(fmu: str, folder: str) -> None:
    """Load ``fmu`` once (module docstring), recording its kernels into ``folder``. An FMU
    that its start values cannot initialise or step (the Thermal needs its orbit input)
    records what it reached: the rest compiles where it is first used."""
    from fmpy import extract, read_model_description
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import FMU2Slave

    from components import kernel_cache

    handler = logging.StreamHandler(sys.stderr)           # warnings; progress is printed
    handler.setFormatter(logging.Formatter("ssps-cosim: %(message)s"))
    handler.setLevel(logging.WARNING)
    kernel_cache.log.addHandler(handler)
    kernel_cache.record(Path(folder))
    md = read_model_description(fmu)
    step = float((md.defaultExperiment.stepSize if md.defaultExperiment else None) or 5.0)
    slave = FMU2Slave(guid=md.guid, modelIdentifier=md.coSimulation.modelIdentifier,
                      unzipDirectory=extract(fmu, unzipdir=tempfile.mkdtemp(dir=folder)),
                      instanceName="kernels")
    outputs = [v.valueReference for v in md.modelVariables
               if v.causality == "output" and v.type == "Real"]
    slave.instantiate()
    try:
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        for k in range(STEPS):
            slave.doStep(currentCommunicationPoint=k * step, communicationStepSize=step)
            slave.getReal(outputs)
        slave.terminate()
    except FMICallException as error:
        print(f"{Path(fmu).name}: its start values stop the load at {error}; "
              f"what it uses beyond compiles at its first use", file=sys.stderr)
    slave.freeInstance()


if __name__ == "__main__":
    _load(*sys.argv[1:3])
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(0)     # the kernels are written: skip pythonfmu 0.7's exit, which can abort
