"""Finish an FMU archive that pythonfmu built: our binary, our model description, runtime.json.

pythonfmu's zip is rewritten once (``finish``):

- ``modelDescription.xml`` patched with units and the ModelStructure (``fmus.model_description``);
- ``binaries/linux64/<id>.so`` becomes ``<id>_pythonfmu.so`` and our compiled layer
  (``fmus.native``) takes its name; the win64 binary stays pythonfmu's;
- ``resources/runtime.json`` (read by ``fmus.host`` when the FMU loads): the build Python's
  version and site-packages and the CPU its compiled kernels are for (``fmus.kernels``); and,
  for a person checking a machine, the Python our binary starts in a host without one
  (``fmus.native.BuildPython``, pinned in the binary).
"""
from __future__ import annotations

import json
import site
import tempfile
import zipfile
from pathlib import Path

from components.ports import Port
from fmus.host import RUNTIME_FILE
from fmus.model_description import MODEL_DESCRIPTION, patched
from fmus.native import BuildPython, compile_shim, real_binary_name

LINUX = "binaries/linux64"


def runtime_json() -> bytes:
    """``resources/runtime.json`` of an FMU built by this Python on this machine."""
    from numba.core.registry import cpu_target

    python = BuildPython.running()
    return json.dumps({"python_version": python.version,
                       "site_packages": site.getsitepackages(),
                       "kernel_cpu": cpu_target.target_context.codegen().magic_tuple()[1],
                       "python_executable": python.executable,
                       "python_stdlib": python.stdlib,
                       "libpython": python.libpython}, indent=1).encode()


def finish(fmu: Path, model_identifier: str, ports: tuple[Port, ...],
           units: dict | None = None) -> None:
    """Rewrite the pythonfmu archive ``fmu`` as described in the module docstring; ``units``:
    {unit: SI base-unit exponents} its ports use beyond ``SI_BASE_UNITS``."""
    with zipfile.ZipFile(fmu) as archive:
        entries = {info.filename: archive.read(info) for info in archive.infolist()}
    entries[MODEL_DESCRIPTION] = patched(entries[MODEL_DESCRIPTION], ports, units)
    ours = f"{LINUX}/{model_identifier}.so"
    entries[f"{LINUX}/{real_binary_name(model_identifier)}"] = entries.pop(ours)
    with tempfile.TemporaryDirectory(prefix="ssps_shim_", dir=fmu.parent) as folder:
        entries[ours] = compile_shim(model_identifier, Path(folder) / "shim.so").read_bytes()
    entries[f"resources/{RUNTIME_FILE}"] = runtime_json()
    with zipfile.ZipFile(fmu, "w", zipfile.ZIP_DEFLATED) as archive:
        for name, data in entries.items():
            archive.writestr(name, data)
