"""``ssps export-ssp``: a simulate scenario as an SSP 1.0 archive — ``SystemStructure.ssd``
with its components, connectors, connections and parameter values, a ``.ssv`` per component,
and the FMUs under ``resources/`` — written whole (a temporary file moved into place)."""
from __future__ import annotations

import os
import tempfile
import zipfile
from pathlib import Path
from typing import Any

from orchestrator.run.plan import settings_of, where_in
from orchestrator.run.simulation import open_system
from orchestrator.run.fmus import fmu_paths
from orchestrator.safety.errors import BadInput
from orchestrator.scenario.file import Scenario
from orchestrator.ssp.format import RUN_KEYS, SSD_NAME, _TYPES, ssd_text, ssv_path, ssv_text

def export(scenario: Scenario, out: str | Path) -> Path:
    """Write the simulate ``scenario`` as the SSP archive ``out``; return its path.

    The FMUs are built (or reused), loaded and the system checked first; the archive is
    written to a temporary file next to ``out`` and moved into place only when complete.
    """
    out = Path(out)
    if scenario.kind != "simulate":
        raise BadInput(f"{scenario.path}: kind = {scenario.kind!r}: only a simulate scenario "
                       "can be exported as SSP")
    if scenario.values["simulation.solver"] != "cosim":
        raise BadInput(f"{scenario.path}: simulation.solver must be 'cosim' to export FMUs")
    if out.suffix != ".ssp":
        raise BadInput(f"-o {out}: the archive name must end in .ssp")
    if out.is_dir() or not out.parent.is_dir():
        raise BadInput(f"-o {out}: is a folder or its folder does not exist")
    v, structure = scenario.values, scenario.structure()
    fmu_dir = Path(v["simulation.fmu_dir"])
    system = open_system(structure, "cosim", fmu_dir, where_in(scenario))   # they load, fit
    for slave in system.slaves.values():
        slave.terminate()
    fmus = fmu_paths(structure, fmu_dir)
    texts = archive_texts(scenario.name, fmus, structure.connections, structure.parameters,
                          v["simulation.step"], settings_of(scenario).t_end, _settings_of(v))
    handle, part = tempfile.mkstemp(prefix=f".{out.name}.", suffix=".part", dir=out.parent)
    os.close(handle)
    try:
        with zipfile.ZipFile(part, "w", zipfile.ZIP_DEFLATED) as archive:
            for member, text in texts.items():
                archive.writestr(member, text)
            for name, path in fmus.items():
                archive.write(path, f"resources/{name}.fmu")
        os.replace(part, out)
    finally:
        Path(part).unlink(missing_ok=True)
    return out


def _settings_of(values: dict) -> dict[str, Any]:
    return {k.split(".", 1)[1]: values[k] for k in RUN_KEYS if k != "simulation.step"}


def _variables(path: Path) -> tuple[list, list]:
    """(parameters, inputs and outputs of a supported type; unit definitions) of an FMU."""
    from fmpy import read_model_description

    md = read_model_description(str(path))
    return ([x for x in md.modelVariables
             if x.causality in ("parameter", "input", "output") and x.type in _TYPES],
            md.unitDefinitions)


def archive_texts(name: str, fmus: dict[str, Path], connections,
                  parameters: dict[str, dict], step: float, stop_time: float,
                  settings: dict[str, Any]) -> dict[str, str]:
    """{member: text} of an archive: the ``.ssd`` and each component's ``.ssv``."""
    described = {comp: _variables(path) for comp, path in fmus.items()}
    texts = {SSD_NAME: ssd_text(name, described, connections, parameters, step, stop_time,
                                settings)}
    for comp, values in parameters.items():
        if values:
            types = {x.name: x.type for x in described[comp][0]}
            texts[ssv_path(comp)] = ssv_text(name, values, types)
    return texts


