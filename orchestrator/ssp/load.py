"""An SSP archive as a run plan: extracted, parsed, its FMUs loaded once and checked against
the ``.ssd`` (declared connectors, bound parameters, connections), its run settings from our
annotation, libcosim's step and ``--set`` — the same ``RunPlan`` a scenario file gives, run
into a folder by the same protocol (``run.folder.run_into``). Every problem found before the
run raises ``BadInput`` (exit status 2, nothing written).

Running an FMU or an SSP archive runs the code inside it, with this process's rights.
"""
from __future__ import annotations

import tempfile
from pathlib import Path
from typing import Any, Iterable

from components.ports import shown
from orchestrator.engine.progress import phase
from orchestrator.master.settings import RunSettings
from orchestrator.master.strong import interface_pair
from orchestrator.master.system import System
from orchestrator.run.plan import RunPlan
from orchestrator.run.simulation import checked_system, load_slaves, terminate
from orchestrator.safety import caps
from orchestrator.safety.errors import BadInput
from orchestrator.scenario import registry
from orchestrator.scenario.file import check, parse_override
from orchestrator.scenario.keys import type_complaint
from orchestrator.scenario.schema import schema
from orchestrator.scenario.structure import Element, SystemStructure
from orchestrator.ssp.format import RUN_KEYS, SSD_NAME, STOP_KEY
from orchestrator.ssp.parse import Component, Description, extract, parse
from orchestrator.ssp.units import Unit, converted, fmu_units, same

def run_settings(description: Description, overrides: Iterable[str], can_rollback: bool,
                 label: str, strong: bool = False) -> RunSettings:
    """Resolve the run's settings: our annotation, libcosim's step, then ``--set``. Without
    our annotation the algorithm is ``strong`` when the system has the pair it couples
    (``strong``: ``algorithms.interface_pair``), else ``iterative`` when every FMU can roll
    back, else ``jacobi``; the step and the rest default to the scenario defaults."""
    defaults = {k: load_defaults()[k] for k in RUN_KEYS}
    values = dict(defaults)
    values["simulation.algorithm"] = "strong" if strong else \
        "iterative" if can_rollback else "jacobi"
    for key, text in description.settings.items():
        dotted = f"simulation.{key}"
        if dotted in RUN_KEYS:
            where = f"{label}: ssps:Simulation@{key}"
            values[dotted] = check(dotted, _typed(text, defaults[dotted], where), f"{where}: ")
    if description.step is not None:
        values["simulation.step"] = check("simulation.step", description.step,
                                          f"{label}: osp:FixedStepAlgorithm@baseStepSize: ")
    stop = description.stop_time
    for text in overrides:
        key, value = parse_override(text)
        if key == STOP_KEY:
            if type_complaint(float, "s", value) or not value > 0:
                raise BadInput(f"--set {key} = {shown(value)}: expected a finite number of "
                               "seconds > 0")
            stop = float(value)
        elif key in RUN_KEYS:
            values[key] = check(key, value, "--set ")
        else:
            raise BadInput(f"--set {key}: not a setting of an SSP run (one of "
                           f"{', '.join(RUN_KEYS + (STOP_KEY,))})")
    if not stop:
        raise BadInput(f"{label}: no ssd:DefaultExperiment@stopTime: give --set {STOP_KEY}=SECONDS")
    step = values["simulation.step"]
    if not stop / step <= caps.MAX_STEPS:                # before rounding: it may be inf
        raise BadInput(f"{label}: stop time {stop!r} s / step {step!r} s = "
                       f"{stop / step:.3g} steps, more than the {caps.MAX_STEPS:,} one run "
                       "may take")
    if abs(stop / step - round(stop / step)) > 1e-9 * max(1.0, stop / step) or stop < step:
        raise BadInput(f"{label}: stop time {stop!r} s is not a whole number of steps of "
                       f"{step!r} s")
    if values["simulation.algorithm"] == "strong" and not strong and not can_rollback:
        raise BadInput(f"{label}: the strong scheme finds no attitude–panel pair to couple, "
                       "and its fallback, the iterative algorithm, needs FMUs with "
                       "canGetAndSetFMUstate; use --set simulation.algorithm=jacobi")
    if values["simulation.algorithm"] == "iterative" and not can_rollback:
        raise BadInput(f"{label}: the iterative algorithm needs FMUs with canGetAndSetFMUstate; "
                       "use --set simulation.algorithm=jacobi")
    return RunSettings(values["simulation.algorithm"], values["simulation.extrapolation"],
                       values["simulation.tolerance"], values["simulation.max_iterations"],
                       step, round(stop / step), "cosim", values["simulation.fields_every"])


def load_defaults() -> dict[str, Any]:
    """The scenario schema's defaults of the run keys."""
    return {k: schema()[k].default for k in RUN_KEYS}


def _typed(text: str, like: Any, where: str) -> Any:
    """The attribute ``text`` as the type of the default ``like``; BadInput naming it."""
    if isinstance(like, str):
        return text
    try:
        return type(like)(text)
    except ValueError:
        kind = "an integer" if isinstance(like, int) else "a number"
        raise BadInput(f"{where} = {shown(text)}: expected {kind}") from None


def load_archive(archive: str | Path, overrides: Iterable[str] = ()) -> RunPlan:
    """The run plan of the SSP ``archive``: extracted to a temporary folder (removed when the
    plan closes), parsed, its FMUs loaded once and checked, its settings resolved
    (``run_settings``); BadInput naming the problem, nothing kept then."""
    archive = Path(archive)
    if not archive.is_file():
        raise BadInput(f"{archive}: no such SSP archive")
    folder = tempfile.TemporaryDirectory(prefix="ssps_ssp_")
    try:
        extract(archive, Path(folder.name))
        ssd = Path(folder.name) / SSD_NAME
        if not ssd.is_file():
            raise BadInput(f"{archive}: no {SSD_NAME} at the top of the archive")
        description = parse(ssd)
        label = f"{archive}: {SSD_NAME}"
        structure = SystemStructure(
            {c.name: Element(c.name, None, c.source, c.parameters)
             for c in description.components}, tuple(description.connections))
        where = (lambda name: f"{label}: ssd:Component {name!r}: " if name else f"{label}: ")
        with phase(archive.stem, "loading the FMUs"):
            slaves = load_slaves(structure, Path(folder.name), where)
        try:
            for comp in description.components:
                _check_connectors(comp, slaves[comp.name], label, description.units)
                _in_fmu_units(comp, slaves[comp.name], label, description.units)
                _check_size(comp, slaves[comp.name], label)
        except BaseException:
            terminate(slaves)
            raise
        system = checked_system(slaves, structure, where)
        plan = RunPlan(archive.stem, "simulate", archive.name, {"ssp": {"file": str(archive)}},
                       structure=structure, system=system, closers=[folder.cleanup])
        try:
            plan.settings = _settings(description, overrides, system, label)
        except BaseException:
            plan.close()
            raise
        return plan
    except BaseException:
        folder.cleanup()
        raise


def _settings(description: Description, overrides: Iterable[str], system: System,
              label: str) -> RunSettings:
    """The checked parameters, then the run's settings (``run_settings``) within the
    machine's caps."""
    slaves = system.slaves
    for comp in description.components:
        _check_parameters(comp, slaves[comp.name], label)
    settings = run_settings(description, overrides,
                            all(s.can_rollback for s in slaves.values()), label,
                            not isinstance(interface_pair(system), str))
    fields = sum("[" in n and p.causality == "output" for slave in slaves.values()
                 for n, p in slave.ports().items())
    complaint = caps.run_complaint(settings.steps, settings.fields_every, fields)
    if complaint:
        raise BadInput(f"{label}: {complaint}")
    return settings


def _check_parameters(comp: Component, slave, label: str) -> None:
    """The bound parameter values against the FMU's variables (type, finite, an Integer of
    32 bits): a value the FMU cannot hold is bad input here, not a wrapped one in the run."""
    ports = slave.ports()
    for name, value in comp.parameters.items():
        try:
            ports[name].coerce(value)
        except ValueError as exc:
            raise BadInput(f"{label}: ssd:Component {comp.name!r}: ssv:Parameter {exc}") \
                from None


def _in_fmu_units(comp: Component, slave, label: str, ssd_units: dict[str, Unit]) -> None:
    """Each Real parameter value given in a unit converted into the unit of the FMU
    variable it sets (``units.converted``: defined by the .ssv, the .ssd or the FMU, of the
    same dimension; BadInput otherwise)."""
    ports, fmu = slave.ports(), fmu_units(slave.unit_definitions)
    for name, (unit, definition) in comp.parameter_units.items():
        port = ports.get(name)
        if port is None:
            continue                            # refused by checked_system
        where = f"{label}: ssd:Component {comp.name!r}: ssv:Parameter {shown(name)}"
        if not port.unit:
            raise BadInput(f"{where}: given in {shown(unit)}, but its FMU declares no unit "
                           "for it: give it without a unit, in the FMU's own")
        known = {**ssd_units, **fmu}
        given = definition or ssd_units.get(unit) or fmu.get(unit)
        if given is not None:
            known[unit] = given
        comp.parameters[name] = converted(comp.parameters[name], unit, port.unit, known, where)


def _check_size(comp: Component, slave, label: str) -> None:
    """An FMU of a registered component (by its model name) sized from its parameters, its
    start values and the archive's, before it is initialised (``ComponentEntry.size``: an
    .ssv nx = 100000 took the Structure 6.7 GB)."""
    entry = registry.entries().get(slave.model_name)
    if entry is None:
        return
    values = {n: p.start for n, p in slave.ports().items() if p.causality == "parameter"}
    complaint = entry.size(values | comp.parameters, None)
    if complaint:
        raise BadInput(f"{label}: ssd:Component {comp.name!r}: {complaint}")


def _check_connectors(comp: Component, slave, label: str, ssd_units: dict[str, Unit]) -> None:
    """The declared connectors against the FMU's variables: the name, the kind and the
    unit (one the FMU's variable has, by name or by the same definition)."""
    ports = slave.ports()
    known = {**ssd_units, **fmu_units(slave.unit_definitions)}
    for name, kind in comp.connectors.items():
        where = f"{label}: ssd:Component {comp.name!r}: ssd:Connector {name!r}"
        if name not in ports:
            raise BadInput(f"{where} is not a variable of its FMU")
        if kind in ("input", "output", "parameter") and ports[name].causality != kind:
            raise BadInput(f"{where} has kind {kind!r}, the FMU says "
                           f"{ports[name].causality!r}")
        unit, fmu_unit = comp.connector_units.get(name), ports[name].unit
        if unit and fmu_unit and not same(unit, fmu_unit, known):
            raise BadInput(f"{where} has unit {shown(unit)}, its FMU's variable "
                           f"{shown(fmu_unit)}: a connector carries its variable's unit")
