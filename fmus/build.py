"""Build one FMU from its pythonfmu script: ``build_fmu(name, out_dir, script)``.

The FMU is built by pythonfmu from the script with FMU state (get/set and serialisation)
enabled, bundling the ``components`` package, the facade and the component's own package
folders as project files so that it is self-contained; then the archive is finished by
``fmus.package`` (model description patched, our linux64 binary compiled in front of
pythonfmu's, runtime data) and given the kernels its first load compiles (``fmus.kernels``).
An FMU newer than every source file is not rebuilt. Which FMUs exist, and from which
scripts, is the component registry's to say (``orchestrator.run.fmus.build_fmus``,
``ssps fmus build``).

One build at a time per output folder (an ``flock`` on ``.build.lock`` there, which the kernel
releases however a build ends): under it, a staging folder of a build that was killed is
removed; every temporary file of a build (pythonfmu's too) is inside its staging folder.
"""
from __future__ import annotations

import contextlib
import fcntl
import importlib.util
import os
import shutil
import sys
import tempfile
from pathlib import Path

from pythonfmu import FmuBuilder

from fmus.kernels import bundle_kernels
from fmus.package import finish

FMUS_DIR = Path(__file__).resolve().parent
REPO = FMUS_DIR.parent
COMPONENTS_DIR = REPO / "components"
# modules and sources that make the archive (not bundled)
BUILD_FILES = ("build.py", "kernels.py", "model_description.py", "package.py", "native.py",
               "shim.c")
# facade modules bundled as the package ``fmus`` inside each FMU's resources/
FACADE_FILES = ("__init__.py", "access.py", "facade.py", "fmu_state.py", "host.py", "phases.py",
                "state_format.py")


def sources_of(script: Path, bundle: tuple[Path, ...] = ()) -> list[Path]:
    """Every file whose change requires rebuilding the FMU of ``script`` (which carries the
    package folders ``bundle``)."""
    files = [Path(script)] + [FMUS_DIR / f for f in BUILD_FILES]
    files += [FMUS_DIR / f for f in FACADE_FILES]
    for folder in (COMPONENTS_DIR, *bundle):
        files += sorted(Path(folder).rglob("*.py"))
    return files


def is_up_to_date(fmu: Path, sources: list[Path]) -> bool:
    """True if ``fmu`` exists and is newer than every file of ``sources``."""
    return fmu.exists() and fmu.stat().st_mtime > max(s.stat().st_mtime for s in sources)


STAGE_PREFIX = ".ssps_fmu_"
LOCK = ".build.lock"


@contextlib.contextmanager
def _building_in(out_dir: Path):
    """Hold ``out_dir``'s build lock, with the staging folders of killed builds removed."""
    with open(out_dir / LOCK, "a") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        for stale in out_dir.glob(f"{STAGE_PREFIX}*"):
            shutil.rmtree(stale, ignore_errors=True)
        yield


@contextlib.contextmanager
def _temporary_files_in(folder: str):
    """``tempfile``'s default folder set to ``folder`` (pythonfmu's builder makes its own)."""
    default, tempfile.tempdir = tempfile.tempdir, folder
    try:
        yield
    finally:
        tempfile.tempdir = default


def _model_class(name: str, script: Path):
    """The class ``name`` of the FMU script, imported from its file (the port table it
    exposes)."""
    if str(REPO) not in sys.path:
        sys.path.insert(0, str(REPO))
    spec = importlib.util.spec_from_file_location(f"_ssps_build_{script.stem}", script)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return getattr(module, name)


def build_fmu(name: str, out_dir: Path, script: Path, bundle=(), units=None) -> Path:
    """Build (or keep, when up to date) ``out_dir/<name>.fmu`` and return its path.

    ``script``: the pythonfmu script defining ``class <name>(ComponentSlave)``; ``bundle``:
    package folders the FMU carries besides ``components/`` and the facade; ``units``:
    {unit: SI base-unit exponents} its ports use beyond ``SI_BASE_UNITS``.
    """
    script, bundle, out_dir = Path(script), tuple(Path(b) for b in bundle), Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    fmu = out_dir / f"{name}.fmu"
    sources = sources_of(script, bundle)
    if is_up_to_date(fmu, sources):
        return fmu
    component = _model_class(name, script).component
    with _building_in(out_dir), tempfile.TemporaryDirectory(prefix=STAGE_PREFIX,
                                                            dir=out_dir) as stage:
        if is_up_to_date(fmu, sources):              # built by the build we waited for
            return fmu
        package = Path(stage) / "fmus"
        package.mkdir()
        for f in FACADE_FILES:
            shutil.copy2(FMUS_DIR / f, package)
        with _temporary_files_in(stage):
            built = Path(FmuBuilder.build_FMU(script, dest=stage,
                                              project_files=[COMPONENTS_DIR, package, *bundle],
                                              canGetAndSetFMUstate=True,
                                              canSerializeFMUstate=True))
        finish(built, name, component.PORTS, units or {})
        bundle_kernels(built, component)
        os.replace(built, fmu)            # atomic: only a finished FMU is ever in out_dir
    return fmu
