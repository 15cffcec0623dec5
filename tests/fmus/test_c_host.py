"""Each FMU in a host that does not embed Python (``c_host.c``: dlopen RTLD_NOW | RTLD_LOCAL),
run from a bare environment (``env -i PATH=/usr/bin:/bin``: a tool started from a desktop or a
service; the first python3 there is Debian's, not the build's), equals the same FMU driven by
fmpy to 1e-12; with a Python that cannot run it, fmi2Instantiate returns NULL naming the
Python it looked for, what it found and the fix, and a host that calls on regardless gets
fmi2Error, NaN and empty strings, never a crash.

The C host runs instantiate → setup → initialisation → 100 steps → getReal → terminate →
free. Both hosts run the same Python code on the same inputs in the same order, so the only
room for a difference is the libm/BLAS the embedded interpreter loads; 1e-12 relative (to
each output's largest magnitude over the run) leaves that room and nothing more. The FMUs
carry their kernels compiled for this machine's CPU: no load compiles (docs/compilation.md).
"""
import json
import shutil
import subprocess
import venv
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave

from fmus.native import FMI_HEADERS, BuildPython, compile_shim

HOST_SOURCE = Path(__file__).with_name("c_host.c")
BARE = {"PATH": "/usr/bin:/bin"}          # env -i PATH=/usr/bin:/bin
STEPS = 100
CASES = {  # name: (step [s], Real parameters and inputs set in initialization mode)
    "Attitude": (5.0, {"pitch0": 1e-3, "roll_rate0": 1e-6, "torque_y": 2e3}),
    "Environment": (50.0, {"true_anomaly0": 0.3}),
    "Structure": (5.0, {"temperature_difference": -0.5, "pitch": 1e-4}),
    "AttitudeQuaternion": (5.0, {"pitch0": 1e-3, "torque_x": 1e3}),
    "Thermal": (10.0, {"sun_x": -0.6, "sun_z": -0.8, "pitch": 0.1, "orbit_radius": 6878.137e3,
                       "orbit_rate": 1.1068e-3}),
    "AttitudeController": (5.0, {"roll": 1e-3, "pitch_rate": 1e-6, "yaw_command": 2e-3,
                                 "integral_ratio": 0.3, "notch1_frequency": 0.05,
                                 "sample_period": 20.0}),
}


@pytest.fixture(scope="module")
def c_host(tmp_path_factory):
    compiler = shutil.which("cc") or shutil.which("gcc")
    if compiler is None:
        pytest.skip("no C compiler (cc or gcc) on PATH to build the C host")
    exe = tmp_path_factory.mktemp("c_host") / "c_host"
    subprocess.run([compiler, "-O1", f"-I{FMI_HEADERS}", HOST_SOURCE, "-o", str(exe), "-ldl"],
                   check=True, capture_output=True)
    return exe


def real_outputs(md):
    return [v for v in md.modelVariables
            if v.causality == "output" and v.type == "Real" and "[" not in v.name]


def fmpy_trajectory(path, folder, md, h, values, outputs):
    """The Real ``outputs`` after each of STEPS steps of ``path`` through fmpy's FMU2Slave."""
    with zipfile.ZipFile(path) as archive:
        archive.extractall(folder)
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=str(folder),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="fmpy")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    by_name = {v.name: v.valueReference for v in md.modelVariables}
    fmu.setReal([by_name[n] for n in values], list(values.values()))
    fmu.exitInitializationMode()
    rows = []
    for k in range(STEPS):
        fmu.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
        rows.append(fmu.getReal([v.valueReference for v in outputs]))
    fmu.terminate()
    fmu.freeInstance()
    return np.array(rows)


def extracted(fmu, folder):
    with zipfile.ZipFile(fmu) as archive:
        archive.extractall(folder)
    return folder


def run_c_host(c_host, folder, md, h, steps, values, outputs, *options):
    """``c_host`` on the FMU extracted to ``folder``, from the bare environment."""
    by_name = {v.name: v.valueReference for v in md.modelVariables}
    binary = folder / "binaries" / "linux64" / f"{md.coSimulation.modelIdentifier}.so"
    return subprocess.run(
        [str(c_host), *options, str(binary), (folder / "resources").as_uri(), md.guid, repr(h),
         str(steps), *(f"{by_name[n]}={v!r}" for n, v in values.items()), "--",
         *(str(v.valueReference) for v in outputs)],
        capture_output=True, text=True, env=BARE, timeout=600)


@pytest.mark.parametrize("name", CASES)
def test_c_host_equals_fmpy(c_host, fmu_paths, tmp_path, name):
    h, values = CASES[name]
    path = fmu_paths[name]
    md = read_model_description(str(path))
    outputs = real_outputs(md)
    done = run_c_host(c_host, extracted(path, tmp_path / "c"), md, h, STEPS, values, outputs)
    assert done.returncode == 0, done.stderr[-3000:]
    theirs = np.array([[float(x) for x in line.split()] for line in done.stdout.splitlines()])
    ours = fmpy_trajectory(path, tmp_path / "fmpy", md, h, values, outputs)
    assert theirs.shape == ours.shape == (STEPS, len(outputs))
    assert np.ptp(ours, axis=0).max() > 0.0, f"{name}: nothing moved in {STEPS} steps"
    scale = np.maximum(np.abs(ours).max(axis=0), 1e-300)
    worst = (np.abs(theirs - ours) / scale).max()
    assert worst <= 1e-12, f"{name}: C host and fmpy differ by {worst:.2e} (relative)"


def unusable_python(case: str, folder: Path) -> BuildPython:
    """The build's Python with one part of it missing (``case``)."""
    python = BuildPython.running()
    if case == "no executable":
        return python._replace(executable=str(folder / "gone" / "bin" / "python3"))
    if case == "no standard library":
        return python._replace(stdlib=str(folder))
    if case == "no libpython":
        return python._replace(libpython=str(folder / Path(python.libpython).name))
    venv.create(folder / "venv", with_pip=False)            # its standard library only
    return python._replace(executable=str(folder / "venv" / "bin" / "python"))


UNUSABLE = {  # case: what the failure must say (looked for, found, fix)
    "no executable": ["this FMU runs in the Python it was built with",
                      "gone/bin/python3 is not there or not executable",
                      "the first python3 on PATH, /usr/bin/python3, is not used",
                      "Fix: rebuild the FMUs on this machine"],
    "no standard library": ["found: no standard library (no ", "/os.py)",
                            "Fix: rebuild the FMUs on this machine"],
    "no libpython": ["found: cannot load ", "cannot open shared object file", "Fix: rebuild"],
    "no numpy": ["the model could not start in the Python this FMU started",
                 "No module named 'numpy'",
                 "Fix: if a module is missing: {executable} -m pip install numpy scipy numba"],
}


@pytest.mark.parametrize("case", UNUSABLE)
def test_an_unusable_python_fails_instantiate_naming_it(c_host, fmu_paths, tmp_path, case):
    """The Environment's binary compiled for a Python with a part missing, in a bare
    environment: fmi2Instantiate returns NULL, and the reason is logged at the error level
    and on stderr (Ecos shows the FMI log at debug level only). The old binary took the first
    python3 on PATH and said only "No module named 'math'" at fmi2Fatal."""
    md = read_model_description(str(fmu_paths["Environment"]))
    folder = extracted(fmu_paths["Environment"], tmp_path / "fmu")
    python = unusable_python(case, tmp_path / "python")
    compile_shim("Environment", folder / "binaries" / "linux64" / "Environment.so", python)
    runtime = folder / "resources" / "runtime.json"     # no build site-packages either
    runtime.write_text(json.dumps({**json.loads(runtime.read_text()), "site_packages": []}))
    outputs = [v for v in real_outputs(md) if v.name in ("true_anomaly", "orbit_rate")]
    done = run_c_host(c_host, folder, md, 50.0, 1, {}, outputs)
    assert done.returncode == 1, done.stderr[-3000:]
    assert "c_host: fmi2Instantiate returned NULL" in done.stderr
    logged = [line for line in done.stderr.splitlines() if line.startswith("[c_host 3 ")]
    said = [line for line in done.stderr.splitlines()
            if line.startswith("Environment: fmi2Instantiate of 'c_host' failed: ")]
    assert logged and said, done.stderr[-3000:]
    for part in UNUSABLE[case]:
        part = part.format(executable=python.executable)
        assert part in logged[-1] and part in said[0], (part, said[0])


def test_a_host_that_ignores_the_null_instance_gets_errors_not_a_crash(c_host, fmu_paths,
                                                                       tmp_path):
    """Ecos 0.7.2 calls on after fmi2Instantiate returned NULL, reading strings with strlen:
    every call on NULL is fmi2Error (said once, naming why the instantiation failed), Reals
    read NaN and strings empty (the old binary left the host's buffers: a segfault in Ecos, a
    CSV of zeros)."""
    md = read_model_description(str(fmu_paths["Environment"]))
    folder = extracted(fmu_paths["Environment"], tmp_path / "fmu")
    compile_shim("Environment", folder / "binaries" / "linux64" / "Environment.so",
                 unusable_python("no executable", tmp_path / "python"))
    outputs = [v for v in real_outputs(md) if v.name in ("true_anomaly", "orbit_rate")]
    done = run_c_host(c_host, folder, md, 50.0, 2, {"true_anomaly0": 0.3}, outputs, "-k")
    assert done.returncode == 1, (done.returncode, done.stderr[-3000:])
    assert done.stdout.splitlines() == ["nan nan", "strings: |"] * 2
    dead = [line for line in done.stderr.splitlines() if "which is not an instance" in line]
    assert len(dead) == 2, done.stderr[-3000:]      # once on stderr, once to the logger
    assert "fmi2SetupExperiment on NULL" in dead[0]
    assert "fmi2Instantiate failed: this FMU runs in the Python it was built with" in dead[0]


def test_wrong_resource_location_fails_instantiate_without_crash(c_host, fmu_paths, tmp_path):
    """pythonfmu alone dereferenced a null class for a resource folder without its script
    (the host died with SIGSEGV); fmi2Instantiate must return NULL with a message."""
    md = read_model_description(str(fmu_paths["Environment"]))
    folder = extracted(fmu_paths["Environment"], tmp_path / "env")
    done = subprocess.run([str(c_host), str(folder / "binaries" / "linux64" / "Environment.so"),
                           folder.as_uri(), md.guid, "50.0", "1", "--"],
                          capture_output=True, text=True, env=BARE, timeout=120)
    assert done.returncode == 1, (done.returncode, done.stderr[-2000:])
    assert "fmi2Instantiate returned NULL" in done.stderr
    assert "is not the file: URI of this FMU's resources folder" in done.stderr
