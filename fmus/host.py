"""What an FMU script does before it imports the components: find the packages the FMU needs
and the compiled kernels it carries. Standard library only, until ``components`` imports.

``prepare(script)`` reads ``resources/runtime.json`` (written by ``fmus.package``, data only):

- ``site_packages`` of the Python that built the FMU, appended to ``sys.path`` when this
  interpreter has the same version (an interpreter embedded by a C host knows its standard
  library, not the build's packages); appended, so a Python host's own packages come first;
- ``kernel_cpu``, the CPU the kernels in ``resources/kernels/`` were compiled for at build
  time (``fmus.kernels``): that folder is registered with ``components.kernel_cache``, which
  loads a kernel from it when this CPU is that one, and otherwise compiles it once per
  machine into its store (docs/compilation.md).

The bundled ``components`` is imported from the FMU's own folder: nothing of it is copied or
read from anywhere else, so no other FMU can change the code our FMUs run.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

RUNTIME_FILE = "runtime.json"
KERNELS = "kernels"


def prepare(script: str) -> None:
    """Make numpy & co. importable for the FMU script ``script`` [path of
    ``resources/<name>_fmu.py``] and register its compiled kernels. Idempotent (pythonfmu
    re-executes the script at every instantiation)."""
    resources = Path(script).resolve().parent
    try:
        runtime = json.loads((resources / RUNTIME_FILE).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return                                  # an FMU of an older build: as it is
    if runtime.get("python_version") == "%d.%d" % sys.version_info[:2]:
        sys.path.extend(p for p in runtime.get("site_packages", []) if p not in sys.path)
    if (resources / KERNELS).is_dir():
        try:                             # the first copy of components in the process: an
            from components.kernel_cache import add_bundle    # older one compiles instead
        except ImportError:
            return
        add_bundle(resources / KERNELS, str(runtime.get("kernel_cpu", "")))
