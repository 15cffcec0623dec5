"""What a compiled kernel's code can depend on: the sources of its module and of every module of
the package that module imports, transitively (``sources``, read with ``ast``: a kernel can
only call what its module's imports reach), and their SHA-256 (``digest``), a part of the
kernel's key in ``components.kernel_cache``. numba itself checks only the kernel's own file,
so a caller kept its callee's old code after the callee's file changed; here an edit changes
the key of every kernel that can see it, and of no other. The kernel cache's own modules
(``KEEPERS``) keep compiled code and do not make it: their format is a part of the key of
their own (``kernel_cache.FORMAT``). Standard library only.
"""
from __future__ import annotations

import ast
import functools
import hashlib
import importlib.util
import sys
from pathlib import Path

_PACKAGE = __name__.rpartition(".")[0]
KEEPERS = tuple(f"{_PACKAGE}.kernel_{m}" for m in ("cache", "files", "sources"))
_digests: dict[str, str] = {}


def _module_file(name: str) -> Path | None:
    """The source file of the module ``name``; None for a name that is no module's (a
    function imported from a module) or a module without Python source."""
    module = sys.modules.get(name)
    origin = getattr(module, "__file__", None)
    if module is None:
        parent = sys.modules.get(name.rpartition(".")[0])
        if parent is not None and not hasattr(parent, "__path__"):
            return None                          # ``from module import name``
        try:
            spec = importlib.util.find_spec(name)
        except (ImportError, ValueError):
            return None
        origin = spec.origin if spec else None
    return Path(origin) if origin and origin.endswith(".py") else None


def _statements(body: list) -> list:
    """The module-level statements of ``body``, those under ``if`` and ``try`` included: a
    kernel reaches only what its module's globals hold."""
    found = []
    for node in body:
        found.append(node)
        for block in ("body", "orelse", "finalbody", "handlers"):
            if isinstance(node, (ast.If, ast.Try, ast.ExceptHandler)):
                found += _statements(getattr(node, block, []))
    return found


def _imported(name: str, path: Path) -> frozenset[str]:
    """The module names ``path`` (module ``name``) imports at module level, and the names it
    imports from them (a name that is a submodule is a module too)."""
    info = path.stat()
    return _parsed_imports(name, path, info.st_mtime_ns, info.st_size)


@functools.lru_cache(maxsize=None)
def _parsed_imports(name: str, path: Path, mtime_ns: int, size: int) -> frozenset[str]:
    """``_imported``, once per version of the file (its time stamp and size)."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in _statements(ast.parse(path.read_bytes()).body):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = importlib.util.resolve_name("." * node.level + (node.module or ""), package)
            found.add(base)
            found.update(f"{base}.{alias.name}" for alias in node.names)
    return frozenset(found)


def sources(module: str, packages: tuple[str, ...] = ()) -> dict[str, Path]:
    """{name: source file} of ``module`` and of every module of its top-level package (and
    of ``packages``) it imports, transitively, but the kernel cache's own (``KEEPERS``)."""
    tops = {module.partition(".")[0], *packages}
    seen, todo = {}, [module]
    while todo:
        name = todo.pop()
        path = None if name in seen or name in KEEPERS else _module_file(name)
        if path is not None:
            seen[name] = path
            todo += [n for n in _imported(name, path) if n.partition(".")[0] in tops]
    return seen


def uses_kernels(module: str) -> bool:
    """Whether ``module`` or a module it imports, transitively, of its own package or of
    ours, defines kernels (imports the kernel cache)."""
    return any(KEEPERS[0] in _imported(name, path)
               for name, path in sources(module, (_PACKAGE,)).items())


def digest(module: str) -> str:
    """SHA-256 of the ``sources`` of ``module`` (names and contents), once per process."""
    if module not in _digests:
        sha = hashlib.sha256()
        for name, path in sorted(sources(module).items()):
            sha.update(name.encode() + b"\0" + path.read_bytes() + b"\0")
        _digests[module] = sha.hexdigest()
    return _digests[module]
