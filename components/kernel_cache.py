"""Our numba kernels, compiled once per machine: ``@kernel`` is ``numba.njit`` with a cache of
compiled code keyed by content, not by folder, shared by every clone, process, FMU and tool.

numba's own cache (``cache=True``) keeps a kernel beside its source file and keys it by that
file alone: each folder (a clone, an FMU extracted by a host) compiles again, and a caller
keeps the old code of a callee in another file after that file changed. Here a compiled
kernel is the file ``<module>.<name>-<key>.nbk`` whose key is the SHA-256 of

- the sources of its module and of every module of the package it imports, transitively
  (``components.kernel_sources``): an edit recompiles the kernels that can see it, and only
  those;
- its bytecode, its argument types and the CPU (numba's target triple, CPU name and
  features), numba's, llvmlite's and Python's versions.

It is looked for in the folders ``add_bundle`` registered (the kernels an FMU carries,
compiled on the build machine: ``fmus/kernels.py``), then in the store
``$XDG_CACHE_HOME/ssps-cosim/kernels`` (``~/.cache``), where whatever compiles here is kept.
numba's compile results are pickles, which run code when read: a file is read only from a
folder and as a file that only this user can write, and only when its content matches the
SHA-256 in its header (``components.kernel_files``). A file that does not is dropped and its
kernel compiled again; a store that cannot be written (a full disk) costs a compile per
process, never a failure. Compiling says so on the logger of this module (a warning at the
first compile of a process, a line per kernel compiled); FMUs forward it to their log.
``SSPS_KERNEL_CACHE=off`` compiles everything in memory and reads no file.

numba internals used (numba 0.6x): ``Dispatcher._cache`` (what ``enable_caching`` sets),
``numba.core.caching._Cache``, ``CompileResult._reduce``/``_rebuild``, ``magic_tuple``.
"""
from __future__ import annotations

import hashlib
import json
import logging
import os
import pickle
import re
import sys
import time
from pathlib import Path

import llvmlite
import numba
from numba.core.caching import _Cache
from numba.core.compiler import CompileResult
from numba.core.dispatcher import Dispatcher
from numba.core.registry import cpu_target
from numba.core.serialize import dumps

from components import kernel_files, kernel_sources

log = logging.getLogger(__name__)
SWITCH = "SSPS_KERNEL_CACHE"
FORMAT = 1
_bundles: dict[Path, str] = {}          # folder: the CPU its kernels were compiled for
_record: list[Path] = []                # where every kernel used is also written (a build)
_said: set[str] = set()                 # each problem said once per process
_swept: set[Path] = set()


def kernel(function=None, *, fastmath: bool = False):
    """``numba.njit(fastmath=...)`` with this module's cache: ``@kernel`` or
    ``@kernel(fastmath=True)``."""
    def compiled(f):
        dispatcher = numba.njit(fastmath=fastmath)(f)
        if isinstance(dispatcher, Dispatcher):       # not NUMBA_DISABLE_JIT's plain function
            dispatcher._cache = KernelCache(dispatcher.py_func)
        return dispatcher
    return compiled(function) if function is not None else compiled


def add_bundle(folder: Path, cpu: str = "") -> None:
    """Look for kernels in ``folder`` too (an FMU's, compiled for the CPU named ``cpu``),
    before the store; never written."""
    _bundles[Path(os.path.realpath(folder))] = cpu


def record(folder: Path) -> None:
    """Write every kernel this process loads or compiles from now on also into ``folder``
    (what an FMU build bundles), a callee compiled with its caller too: Python may call it
    later, and numba then finds it compiled in memory, looking for no file. A failure to
    write raises."""
    _record.append(Path(folder))


def store() -> Path:
    """The folder where the kernels compiled on this machine are kept."""
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "ssps-cosim" / "kernels"


def _say(level: int, message: str) -> None:
    if message not in _said:
        _said.add(message)
        log.log(level, message)


def _folders() -> list[tuple[Path, bool]]:
    """(folder, is the store) to look in, the trusted ones only."""
    if os.environ.get(SWITCH, "").lower() == "off":
        return []
    found = []
    for folder, is_store in [*((b, False) for b in _bundles),
                             (Path(os.path.realpath(store())), True)]:
        if not folder.is_dir():
            continue
        problem = kernel_files.untrusted(folder, shared=not is_store)
        if problem:
            _say(logging.WARNING, f"compiled kernels in {folder} are not read: {problem}")
        else:
            found.append((folder, is_store))
    return found


def _writable_store() -> Path | None:
    """The store, made for this user only if missing and swept of what killed writers left
    (once per process); None, said once, when it is switched off or not this user's alone."""
    if os.environ.get(SWITCH, "").lower() == "off":
        return None
    folder = Path(os.path.realpath(store()))
    try:
        folder.mkdir(mode=0o700, parents=True, exist_ok=True)
    except OSError as error:
        _say(logging.WARNING, f"compiled kernels cannot be kept in {folder} "
             f"({error.strerror or error}): they are compiled again in the next process")
        return None
    problem = kernel_files.untrusted(folder)
    if problem:
        _say(logging.WARNING, f"compiled kernels are not kept in {folder}: {problem}")
        return None
    if folder not in _swept:
        _swept.add(folder)
        kernel_files.sweep(folder)
    return folder


def _progress(message: str) -> None:
    """A line of the compile's progress: on stderr as it comes (an FMU's log gets it only
    when the call returns), and on the log."""
    print(f"ssps-cosim: {message}", file=sys.stderr, flush=True)
    log.info(message)


class _Compiling:
    """What is being compiled in this process, for the progress lines."""

    def __init__(self):
        self.stack: list[tuple[str, float]] = []
        self.count, self.seconds = 0, 0.0

    def start(self, name: str) -> None:
        if not self.count and not self.stack:
            cpu = cpu_target.target_context.codegen().magic_tuple()[1]
            carried = sorted({c for c in _bundles.values() if c})
            note = f" (the FMU's are compiled for {', '.join(carried)})" if carried else ""
            _say(logging.WARNING, f"compiling numba kernels for this CPU, {cpu}{note}: once "
                 f"per machine, kept in {store()}")
        if not self.stack:
            _progress(f"compiling {name} ...")
        self.stack.append((name, time.perf_counter()))

    def done(self, name: str) -> None:
        while self.stack:
            started_name, started = self.stack.pop()
            if started_name == name:
                seconds = time.perf_counter() - started
                self.count += 1
                if not self.stack:
                    self.seconds += seconds
                    _progress(f"compiled {name} in {seconds:.1f} s ({self.count} kernels, "
                              f"{self.seconds:.0f} s in all)")
                elif seconds >= 2.0:
                    _progress(f"compiled {name} in {seconds:.1f} s")
                return


_compiling = _Compiling()


class KernelCache(_Cache):
    """numba's per-function cache interface over the verified, content-keyed kernel files."""

    def __init__(self, py_func):
        self._py_func = py_func
        self._name = f"{py_func.__module__}.{py_func.__qualname__}"
        self._sources = kernel_sources.digest(py_func.__module__)
        self._enabled = True

    @property
    def cache_path(self):
        return str(store())

    def enable(self):
        self._enabled = True

    def disable(self):
        self._enabled = False

    def flush(self):
        """Nothing to forget: a file serves only the exact key it is named by."""

    def file_name(self, sig, codegen) -> str:
        """The file of this kernel compiled for the argument types ``sig`` by ``codegen``."""
        closure = self._py_func.__closure__
        cells = dumps(tuple(c.cell_contents for c in closure)) if closure else b""
        key = json.dumps([FORMAT, self._name, self._py_func.__code__.co_firstlineno,
                          self._sources, str(sig), list(codegen.magic_tuple()),
                          hashlib.sha256(self._py_func.__code__.co_code).hexdigest(),
                          hashlib.sha256(cells).hexdigest(), numba.__version__,
                          llvmlite.__version__, list(sys.version_info[:2])])
        safe = re.sub(r"[^A-Za-z0-9_.]", "_", self._name)[:150]
        return f"{safe}-{hashlib.sha256(key.encode()).hexdigest()[:40]}{kernel_files.SUFFIX}"

    def load_overload(self, sig, target_context):
        target_context.refresh()
        if not self._enabled:
            return None
        name = self.file_name(sig, target_context.codegen())
        for folder, is_store in _folders():
            path = folder / name
            try:
                payload = kernel_files.read(path, shared=not is_store)
                if payload is None:
                    continue
                result = CompileResult._rebuild(target_context, *pickle.loads(payload))
            except Exception as error:             # anything numba's unpickling raises too
                self._drop(path, is_store, error)
                continue
            self._record(name, payload)
            return result
        _compiling.start(self._name)
        return None

    def _drop(self, path: Path, is_store: bool, error: Exception) -> None:
        reason = f"{error}" if isinstance(error, kernel_files.Corrupt) \
            else f"cannot be loaded ({type(error).__name__}: {error})"
        if is_store:
            try:
                path.unlink()
            except OSError:
                pass
            log.warning(f"dropped the compiled kernel {path}: {reason}; compiling it again")
        else:
            _say(logging.WARNING, f"the FMU's compiled kernel {path} is not used: {reason}")

    def save_overload(self, sig, cres):
        _compiling.done(self._name)
        if not self._enabled or any(not x.can_cache for x in cres.lifted) \
                or cres.library.has_dynamic_globals:
            return
        name = self.file_name(sig, cres.codegen)
        payload = dumps(cres._reduce())
        self._record(name, payload)
        folder = _writable_store()
        if folder is None:
            return
        try:
            kernel_files.write(folder, name, payload)
        except OSError as error:
            _say(logging.WARNING, f"compiled kernels cannot be kept in {folder} "
                 f"({error.strerror or error}): they are compiled again in the next process")

    def _record(self, name: str, payload: bytes) -> None:
        for folder in _record:
            kernel_files.write(folder, name, payload)
