"""The linux64 binary of an FMU: our FMI layer (``shim.c``) compiled in front of pythonfmu's.

pythonfmu 0.7's binary cannot be loaded by a host that does not embed Python (it does not
link libpython: pythonfmu issues #202 and #206), returns fmi2OK whatever its Python side
logged, and crashes on a stale instance. ``shim.c`` (see its header) fixes the three; this
module compiles it with the system C compiler, once per FMU, against the FMI 2.0 headers that
fmpy ships, with the Python running the build pinned in it (``BuildPython``): a host without
Python of its own starts that one, whatever ``python3`` comes first on its ``PATH``.
"""
from __future__ import annotations

import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path
from typing import NamedTuple

import fmpy

SHIM_SOURCE = Path(__file__).resolve().parent / "shim.c"
FMI_HEADERS = Path(fmpy.__file__).resolve().parent / "c-code"


class NativeBuildError(RuntimeError):
    """The FMU's binary could not be compiled (no compiler, or it failed)."""


REAL_SUFFIX = "_pythonfmu.so"


def real_binary_name(model_identifier: str) -> str:
    """File name of pythonfmu's binary beside ours in ``binaries/linux64/``."""
    return f"{model_identifier}{REAL_SUFFIX}"


def libpython() -> str:
    """The shared libpython of this Python [absolute path], or its soname when this Python
    has none (a C host then needs one on the loader's path)."""
    name = sysconfig.get_config_var("INSTSONAME") or sysconfig.get_config_var("LDLIBRARY")
    folder = sysconfig.get_config_var("LIBDIR")
    if sysconfig.get_config_var("Py_ENABLE_SHARED") and folder and (Path(folder) / name).is_file():
        return str(Path(folder) / name)
    return name


class BuildPython(NamedTuple):
    """The Python an FMU runs in when its host has none: ``executable`` [path] as the build
    ran it (a venv's ``bin/python`` brings the venv's site-packages), ``stdlib`` the folder of
    its standard library, ``libpython`` its shared library, ``version`` "3.11"."""

    executable: str
    stdlib: str
    libpython: str
    version: str

    @classmethod
    def running(cls) -> "BuildPython":
        """The Python running this build."""
        return cls(sys.executable, sysconfig.get_paths()["stdlib"], libpython(),
                   "%d.%d" % sys.version_info[:2])


def _c_string(text: str) -> str:
    """``text`` as a C string literal."""
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def compile_shim(model_identifier: str, out: Path, python: BuildPython | None = None) -> Path:
    """Compile ``shim.c`` for ``model_identifier`` into the shared library ``out``, pinned to
    ``python`` (default: the running one)."""
    compiler = shutil.which("cc") or shutil.which("gcc")
    if compiler is None:
        raise NativeBuildError("building an FMU needs a C compiler (cc) for its linux64 "
                               "binary: install one (Debian: apt-get install gcc)")
    python = python or BuildPython.running()
    command = [compiler, "-shared", "-fPIC", "-O2", "-std=c11", "-fvisibility=hidden",
               f"-I{FMI_HEADERS}",
               f"-DMODEL_IDENTIFIER={_c_string(model_identifier)}",
               f"-DLIBPYTHON={_c_string(python.libpython)}",
               f"-DPYTHON_EXECUTABLE={_c_string(python.executable)}",
               f"-DPYTHON_STDLIB={_c_string(python.stdlib)}",
               f"-DPYTHON_VERSION={_c_string(python.version)}",
               f"-DREAL_BINARY={_c_string(real_binary_name(model_identifier))}",
               f"-DREAL_SUFFIX={_c_string(REAL_SUFFIX)}",
               str(SHIM_SOURCE), "-o", str(out), "-ldl", "-lpthread"]
    done = subprocess.run(command, capture_output=True, text=True)
    if done.returncode != 0:
        raise NativeBuildError(f"compiling {SHIM_SOURCE.name} failed:\n{done.stderr}")
    return out
