"""The kernel cache (components/kernel_cache.py, kernel_files.py, kernel_sources.py) on a toy package of two
small kernels, a caller in one module and its callee in another, with a store in a fresh
``XDG_CACHE_HOME``: compiled once, then loaded; recompiled for a change it can see and only
for that; a corrupted, truncated or foreign file dropped and compiled again, never a failed
call; nothing unpickled from a folder or file another user can write. Each "process" is a
fresh import of the toy package (new dispatchers, as a new process has)."""
from __future__ import annotations

import importlib
import logging
import os
import pickle
import re
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from components import kernel_cache, kernel_files, kernel_sources

CALLER = """
from components.kernel_cache import kernel
from {package}.callee import weight


@kernel
def total(x):
    s = 0.0
    for i in range(x.size):
        s += weight(x[i])
    return s
"""
CALLEE = """
from components.kernel_cache import kernel


@kernel
def weight(v):
    return {factor} * v
"""


class Toy:
    """The toy package ``name`` in ``root``: ``load()`` imports it afresh."""

    def __init__(self, root, name):
        self.root, self.name = root, name
        (root / name).mkdir()
        (root / name / "__init__.py").write_text("")
        (root / name / "caller.py").write_text(CALLER.format(package=name))
        self.callee(2.0)
        (root / name / "other.py").write_text("X = 1\n")

    def callee(self, factor):
        (self.root / self.name / "callee.py").write_text(CALLEE.format(factor=factor))

    def load(self):
        for module in [m for m in sys.modules if m.partition(".")[0] == self.name]:
            del sys.modules[module]
        kernel_sources._digests.clear()
        importlib.invalidate_caches()
        return importlib.import_module(f"{self.name}.caller")


@pytest.fixture
def toy(tmp_path, monkeypatch, request):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    monkeypatch.delenv(kernel_cache.SWITCH, raising=False)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(kernel_cache, "_said", set())
    monkeypatch.setattr(kernel_cache.log, "propagate", True)   # to caplog (fmus/facade.py)
    # the toy's sources are rewritten within a second at the same size: a .pyc written for
    # the first would pass Python's check (mtime in seconds, size) for the second
    monkeypatch.setattr(sys, "dont_write_bytecode", True)
    name = "toy_" + re.sub(r"\W", "_", request.node.name)[:60]
    yield Toy(tmp_path, name)
    for module in [m for m in sys.modules if m.partition(".")[0] == name]:
        del sys.modules[module]


def run(module):
    """(the caller's result, whether it was compiled in this "process")."""
    value = module.total(np.arange(4.0))
    return value, bool(module.total.stats.cache_misses)


def files():
    return sorted(kernel_cache.store().glob(f"*{kernel_files.SUFFIX}"))


def test_compiled_once_then_loaded(toy):
    assert run(toy.load()) == (12.0, True)
    assert [f.name.split("-")[0] for f in files()] == [f"{toy.name}.callee.weight",
                                                       f"{toy.name}.caller.total"]
    assert run(toy.load()) == (12.0, False), "a new process loads what the first compiled"
    assert oct(kernel_cache.store().stat().st_mode & 0o777) == "0o700"


def test_a_change_the_kernel_can_see_recompiles_it_and_elsewhere_does_not(toy):
    run(toy.load())
    (toy.root / toy.name / "other.py").write_text("X = 2\n")
    assert run(toy.load()) == (12.0, False), "a module the kernels do not import"
    toy.callee(3.0)
    assert run(toy.load()) == (18.0, True), "the caller compiled again with its new callee"


@pytest.mark.parametrize("damage", ["truncated", "flipped", "not a pickle", "link",
                                    "group-writable", "another owner"])
def test_a_damaged_file_is_dropped_and_compiled_again(toy, caplog, damage):
    run(toy.load())
    path = files()[-1]                                      # the caller's
    data = path.read_bytes()
    if damage == "truncated":
        path.write_bytes(data[:len(data) // 2])
    elif damage == "flipped":
        path.write_bytes(data[:-10] + bytes([data[-10] ^ 1]) + data[-9:])
    elif damage == "not a pickle":
        path.write_bytes(kernel_files.encode(b"garbage"))
    elif damage == "link":
        path.unlink()
        (path.parent / "elsewhere").write_bytes(data)
        path.symlink_to(path.parent / "elsewhere")
    elif damage == "group-writable":
        path.chmod(0o620)
    else:
        if os.geteuid() != 0:
            pytest.skip("giving a file to another user needs root")
        os.chown(path, 12345, 12345)
    with caplog.at_level(logging.WARNING, logger=kernel_cache.__name__):
        assert run(toy.load()) == (12.0, True)
    assert "dropped the compiled kernel" in caplog.text
    assert kernel_files.read(path) is not None, "replaced by a good file"
    assert run(toy.load()) == (12.0, False)


class _Planted:
    """A pickle that, when read, writes a marker file: what a hostile cache file would do."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return (open, (self.marker, "w"))


@pytest.mark.parametrize("where", ["store writable by others", "store of another owner"])
def test_nothing_is_unpickled_from_a_folder_others_can_write(toy, tmp_path, caplog, where):
    run(toy.load())
    path = files()[-1]
    marker = tmp_path / "marker"
    path.write_bytes(kernel_files.encode(pickle.dumps(_Planted(marker))))
    if where == "store writable by others":
        kernel_cache.store().chmod(0o777)
    elif os.geteuid() == 0:
        os.chown(kernel_cache.store(), 12345, 12345)
    else:
        pytest.skip("giving a folder to another user needs root")
    with caplog.at_level(logging.WARNING, logger=kernel_cache.__name__):
        assert run(toy.load()) == (12.0, True)
    assert not marker.exists(), "the planted pickle ran"
    assert "are not read" in caplog.text and "are not kept" in caplog.text


def test_an_fmu_bundle_is_read_before_the_store_and_never_written(toy, tmp_path):
    run(toy.load())
    bundle = tmp_path / "bundle"
    bundle.mkdir(mode=0o700)
    for path in files():
        path.rename(bundle / path.name)
    kernel_cache.add_bundle(bundle, "somecpu")
    try:
        assert run(toy.load()) == (12.0, False)
        assert files() == []
    finally:
        kernel_cache._bundles.clear()


def test_switched_off_nothing_is_read_or_written(toy, monkeypatch):
    run(toy.load())
    before = {p: p.read_bytes() for p in files()}
    monkeypatch.setenv(kernel_cache.SWITCH, "off")
    assert run(toy.load()) == (12.0, True)
    assert {p: p.read_bytes() for p in files()} == before


def test_a_full_disk_costs_a_compile_not_a_failure(toy, tmp_path):
    """Writes beyond 1 kB fail (RLIMIT_FSIZE: EFBIG, as ENOSPC on a full disk) in a process
    that compiles the toy kernels: the call still answers, the process says why nothing is
    kept and leaves no temporary file; the next process compiles and keeps them."""
    script = textwrap.dedent(f"""
        import resource, signal, sys
        import numpy as np
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        sys.path.insert(0, {str(toy.root)!r})
        from components import kernel_cache
        kernel_cache.store().mkdir(parents=True)
        resource.setrlimit(resource.RLIMIT_FSIZE, (1000, resource.RLIM_INFINITY))
        from {toy.name}.caller import total
        print(total(np.arange(4.0)))
    """)
    # no bytecode under the limit: Python would write a .pyc cut at 1 kB without an error,
    # which every later import of that module fails on
    env = {**os.environ, "XDG_CACHE_HOME": os.environ["XDG_CACHE_HOME"],
           "PYTHONDONTWRITEBYTECODE": "1"}
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          env=env, timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["12.0"]
    assert "cannot be kept" in done.stderr and "File too large" in done.stderr
    assert os.listdir(kernel_cache.store()) == []
    assert run(toy.load()) == (12.0, True)
    assert len(files()) == 2


def test_a_killed_writers_temporary_file_is_swept(toy):
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True).stdout.strip()
    store = kernel_cache.store()
    store.mkdir(parents=True, mode=0o700)
    left = store / f"x.nbk.tmp-{dead}-0123abcd"
    left.write_bytes(b"half")
    ours = store / f"y.nbk.tmp-{os.getpid()}-0123abcd"
    ours.write_bytes(b"being written")
    run(toy.load())
    assert not left.exists() and ours.exists()


def test_the_project_kernels_are_keyed_by_what_they_import():
    """The Structure's step sees the banded solver and the Woodbury update it calls, not the
    Thermal model, nor the cache's own code."""
    import components.thermal.model  # noqa: F401

    sources = kernel_sources.sources("components.structure.panel_step")
    assert {"components.banded", "components.structure.woodbury",
            "components.structure.panel_step"} <= set(sources)
    assert not any(n.startswith("components.thermal") or n.startswith("components.kernel_")
                   for n in sources)


def test_a_build_loads_only_the_fmus_whose_component_reaches_a_kernel():
    """fmus/kernels.py skips the recording load of the Environment and the Thermal."""
    assert kernel_sources.uses_kernels("components.structure.model")
    assert kernel_sources.uses_kernels("components.attitude.quaternion")
    assert not kernel_sources.uses_kernels("components.environment.model")
    assert not kernel_sources.uses_kernels("components.thermal.model")
