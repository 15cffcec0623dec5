"""The layering of the code, read from the imports of every module (ast, nothing run):
components meet only through ports and the shared root modules; physics never imports FMI or
the orchestrator; no two packages import each other, directly or around a cycle."""
from __future__ import annotations

import ast
from pathlib import Path


REPO = Path(__file__).resolve().parents[1]
LAYERS = ("components", "fmus", "orchestrator")      # each may import only those before it
# packages of components/ that are not components: they couple several on purpose
COUPLING_PACKAGES = {"components.coupled"}


def modules() -> dict[str, Path]:
    """{dotted module name: file} of every module of the three layers."""
    found = {}
    for layer in LAYERS:
        for path in sorted((REPO / layer).rglob("*.py")):
            parts = path.relative_to(REPO).with_suffix("").parts
            if parts[-1] == "__init__":
                parts = parts[:-1]
            found[".".join(parts)] = path
    return found


def imported(name: str, path: Path) -> set[str]:
    """The absolute names of the modules ``name`` imports (relative imports resolved)."""
    package = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
    out = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            out.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = package[:len(package) - node.level + 1] if node.level else []
            target = ".".join(base + ([node.module] if node.module else []))
            out.add(target)
            out.update(f"{target}.{alias.name}" for alias in node.names)
    return {m for m in out if m.split(".")[0] in LAYERS}


def package_of(module: str) -> str:
    """components.<pkg> for a module inside a package of components/, ``components`` for
    the root modules, the layer itself otherwise."""
    parts = module.split(".")
    if parts[0] == "components" and len(parts) > 1:
        sub = REPO / "components" / parts[1]
        if sub.is_dir():
            return f"components.{parts[1]}"
    return parts[0]


def package_graph() -> dict[str, set[str]]:
    known = modules()
    graph: dict[str, set[str]] = {}
    for name, path in known.items():
        source = package_of(name)
        targets = {package_of(m) for m in imported(name, path) if m in known}
        graph.setdefault(source, set()).update(targets - {source})
    return graph


def test_no_component_imports_another():
    """A component package (structure, attitude, environment, …) imports only itself and the
    shared root modules of components/; the root modules import no component."""
    bad = []
    for source, targets in package_graph().items():
        if not source.startswith("components") or source in COUPLING_PACKAGES:
            continue
        bad += [f"{source} imports {t}" for t in sorted(targets)
                if t.startswith("components.")]
    assert not bad, "; ".join(bad)


def test_no_component_imports_scipy_signal():
    """Every module of components/ is imported in every FMU (fmus.facade): with scipy.signal
    among them the Attitude FMU crashed (SIGSEGV) in 3 of 16 runs of the C host
    (tests/fmus/test_c_host.py), without it in none of 20 (components/linear.py)."""
    bad = []
    for path in sorted((REPO / "components").rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import) else
                     [f"{node.module}." + a.name for a in node.names]
                     if isinstance(node, ast.ImportFrom) and node.module else [])
            bad += [f"{path.relative_to(REPO)}: {n}" for n in names
                    if n == "scipy.signal" or n.startswith("scipy.signal.")]
    assert not bad, "; ".join(bad)


def test_layers_import_only_the_layers_below():
    """components/ imports neither fmus/ nor orchestrator/; fmus/ does not import
    orchestrator/."""
    bad = []
    for source, targets in package_graph().items():
        layer = LAYERS.index(source.split(".")[0])
        bad += [f"{source} imports {t}" for t in sorted(targets)
                if LAYERS.index(t.split(".")[0]) > layer]
    assert not bad, "; ".join(bad)


def circle(graph: dict[str, set[str]]) -> list[str] | None:
    """A path of ``graph`` that returns to its start (depth first), or None."""
    state: dict[str, int] = {}        # 1 on the current path, 2 done

    def visit(node: str, path: list[str]) -> list[str] | None:
        state[node] = 1
        for target in sorted(graph.get(node, ())):
            if state.get(target) == 1:
                return path[path.index(target):] + [target]
            if target not in state and (found := visit(target, path + [target])):
                return found
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state and (found := visit(node, [node])):
            return found
    return None


def test_no_import_cycle_between_packages():
    found = circle(package_graph())
    assert found is None, "import cycle: " + " -> ".join(found or [])


def test_the_walk_sees_the_packages():
    """The checks above pass vacuously if the walk finds nothing: it must see the three
    component packages, the coupled solve and their imports of the root modules."""
    graph = package_graph()
    for package in ("components.structure", "components.attitude", "components.environment",
                    "components.coupled"):
        assert package in graph, package
    assert "components" in graph["components.structure"]
    assert {"components.structure", "components.attitude"} <= graph["components.coupled"]


# the orchestrator's layers, bottom to top: each imports only itself and the layers before it
ORCHESTRATOR_LAYERS = ("safety", "master", "scenario", "engine", "results", "run", "ssp",
                       "report", "cli")


def orchestrator_graph() -> dict[str, set[str]]:
    """{module: the orchestrator modules it imports}, every import counted — at the top, in a
    function or under TYPE_CHECKING — so that a deferred import cannot hide a circle."""
    known = modules()
    graph = {}
    for name, path in known.items():
        if name.startswith("orchestrator."):
            graph[name] = {m for m in imported(name, path)
                           if m in known and m.startswith("orchestrator.") and m != name}
    return graph


def layer_of(module: str) -> str:
    return module.split(".")[1]


def test_orchestrator_modules_import_no_circle():
    """No module of orchestrator/ reaches itself through imports, deferred ones included."""
    found = circle(orchestrator_graph())
    assert found is None, "import circle: " + " -> ".join(found or [])


def test_orchestrator_layers_import_only_the_layers_below():
    """safety (bad input, archives, files, folders, signals, caps) < master (slaves, system,
    algorithms, execution, observers) < scenario (keys, schema, registry, system structure)
    < engine (Dask, progress) < results (records, files, figures) < run (plan, folder
    protocol) < ssp < report < cli: a module imports only its own layer and those below."""
    graph = orchestrator_graph()
    bad = [f"{source} imports {target}" for source, targets in graph.items()
           for target in sorted(targets)
           if ORCHESTRATOR_LAYERS.index(layer_of(target)) >
           ORCHESTRATOR_LAYERS.index(layer_of(source))]
    assert not bad, "; ".join(bad)


def test_every_orchestrator_module_is_in_a_layer():
    """The walk sees the layers: every module of orchestrator/ (but its package file) lies in
    one of them, and each layer has modules."""
    graph = orchestrator_graph()
    assert {layer_of(m) for m in graph if m != "orchestrator"} == set(ORCHESTRATOR_LAYERS)
    assert graph["orchestrator.cli"], "the command imports the layers it runs"
