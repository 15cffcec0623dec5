"""Our FMUs: each registered component's, built when missing or older than its sources
(``fmus.build``), and the FMU file of every element of a system structure."""
from __future__ import annotations

from pathlib import Path

from orchestrator.scenario import registry
from orchestrator.scenario.registry import ComponentEntry
from orchestrator.scenario.structure import SystemStructure


def build(entry: ComponentEntry, out_dir: str | Path) -> Path:
    """The FMU of ``entry`` in ``out_dir``, built when missing or older than its sources."""
    from fmus.build import build_fmu          # pythonfmu: only when an FMU is built

    return build_fmu(entry.name, Path(out_dir), entry.fmu_script, entry.bundle, entry.units)


def build_fmus(out_dir: str | Path) -> dict[str, Path]:
    """{name: FMU path} of every registered component, built into ``out_dir`` as needed."""
    return {name: build(e, out_dir) for name, e in registry.entries().items()}


def fmu_paths(structure: SystemStructure, fmu_dir: Path) -> dict[str, Path]:
    """The FMU of every element: its own file, or ours built into ``fmu_dir``."""
    return {name: element.fmu if element.fmu is not None else build(element.entry, fmu_dir)
            for name, element in structure.elements.items()}
