"""A scenario's system structure, as data: its components, their connections and parameter
values (SSP's "system structure description"; nothing is loaded or run here).

A preset system (``preset = "paper"``, the default: ``registry.DEFAULT_COMPONENTS`` and
``DEFAULT_CONNECTIONS``; or ``"sun"``: with the Thermal component, ``registry.PRESETS``) with
what the rest of the scenario's ``[system]`` table changes, close to an SSP system structure:

- ``components = {Torque = "ConstantTorque", Attitude = "AttitudeQuaternion"}``: an
  instance name and a registered component (or an ``.fmu`` file, a component we do not
  know); a new name adds a component, a preset one's name replaces it;
- ``connections = [["Torque.torque_x", "Attitude.external_torque_x"], …]`` added and
  ``disconnect = [[source, target], …]`` removed from the preset's connections;
- ``parameters = {Torque = {torque_x = 1e3}}``: FMU parameter values by instance, over what
  the component's entry makes of the scenario's keys;
- ``order``: every instance name, the order of initialisation and of Gauss-Seidel. Without
  it, added components come after the Environment and before the Attitude and the
  Structure (so that a source or a model reading the attitude steps before the core, as in
  the monolithic solve).

``describe`` checks all of it against the components' port tables (units, causality, types,
one source per input) and raises BadInput naming the key and the value; connections of
an FMU we do not know are checked against its model description when the FMUs load.
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from components.ports import Port, shown
from orchestrator.master.system import (Connection, SystemStructureError, check_structure,
                                        split_endpoint)
from orchestrator.safety import archive, caps
from orchestrator.safety.errors import BadInput
from orchestrator.scenario import registry
from orchestrator.scenario.effects import check_needs
from orchestrator.scenario.keys import substep_complaint
from orchestrator.scenario.registry import ComponentEntry, ScenarioView


@dataclass(frozen=True)
class Element:
    """One component of a system: a registered ``entry``, or only an FMU file (``entry``
    None); ``fmu`` an FMU file to run instead of building the entry's."""

    name: str
    entry: ComponentEntry | None
    fmu: Path | None
    parameters: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class SystemStructure:
    """The elements in the order of initialisation, and the connections."""

    elements: dict[str, Element]
    connections: tuple[Connection, ...]

    @property
    def parameters(self) -> dict[str, dict[str, Any]]:
        return {name: dict(e.parameters) for name, e in self.elements.items()}


def describe(scenario: ScenarioView) -> SystemStructure:
    """The system of a simulate ``scenario``; BadInput naming what is wrong."""
    v, where = scenario.values, f"{scenario.path}: "
    preset, preset_connections = registry.PRESETS[v.get("system.preset", "paper")]
    kinds: dict[str, ComponentEntry | Path] = {name: registry.entry(name) for name in preset}
    given = v.get("system.components") or {}
    complaint = caps.components_complaint(len(kinds.keys() | given.keys()))
    if complaint:                              # before an FMU file is opened
        raise BadInput(f"{where}system.components: {complaint}")
    added = []
    for name, kind in given.items():
        if not (isinstance(name, str) and name.isidentifier()):
            raise BadInput(f"{where}system.components: instance name {shown(name)}: expected "
                           "an identifier")
        if name not in kinds:
            added.append(name)
        kinds[name] = _kind(kind, f"{where}system.components.{name}")
    order = _order(v.get("system.order"), list(preset), added, where)
    elements, fmu_keys = {}, registry.fmu_keys()
    for name in order:
        kind = kinds[name]
        entry = kind if isinstance(kind, ComponentEntry) else None
        fmu = None if entry else kind
        if entry and v.get(fmu_keys.get(name, "")):
            fmu = Path(v[fmu_keys[name]])
        values = entry.parameters(scenario) if entry else {}
        elements[name] = Element(name, entry, fmu, values)
    elements = _with_parameters(elements, v.get("system.parameters") or {}, where)
    overrides = v.get("system.parameters") or {}
    for name, element in elements.items():       # a sub-step: its key or system.parameters
        substep = element.parameters.get("max_substep")
        complaint = substep is not None and substep_complaint(substep, v["simulation.step"])
        if complaint:
            key = next((k for k, spec in element.entry.keys.items()
                        if spec.param == "max_substep"), None) if element.entry else None
            if key is None or "max_substep" in overrides.get(name, {}):
                key = f"system.parameters.{name}.max_substep"
            raise BadInput(f"{where}{key} = {shown(substep)} s: {complaint}")
    _check_constructible(elements, where)
    _check_sizes(elements, scenario.physics().orbit.period, where)
    connections = _connections(v, preset_connections, where)
    check_needs(elements, connections, where)
    structure = SystemStructure(elements, tuple(connections))
    check(structure, where)
    return structure


def _check_constructible(elements: dict[str, Element], where: str) -> None:
    """Each registered component constructed with its parameters, as its slave will be: a
    rule between several parameters (its constructor's ValueError, e.g. two optical fractions
    summing to more than 1) is bad input here, naming the scenario keys of the parameters."""
    for element in elements.values():
        if element.entry is None:
            continue
        try:
            element.entry.component(**element.parameters)
        except ValueError as exc:
            text = str(exc)
            for key, spec in element.entry.keys.items():
                if spec.param:
                    text = re.sub(rf"(?<![\w.]){re.escape(spec.param)}\b", key, text)
            raise BadInput(f"{where}{text}") from None


def _check_sizes(elements: dict[str, Element], period: float, where: str) -> None:
    """Each registered component's size estimated from its parameters before anything is
    built (``ComponentEntry.size``: the Structure's memory, the Thermal's start), whether
    they come from the scenario's keys or from ``system.parameters``."""
    for name, element in elements.items():
        complaint = element.entry and element.entry.size(element.parameters, period)
        if complaint:
            raise BadInput(f"{where}component {name!r}: {complaint}")


def _kind(kind: Any, where: str) -> ComponentEntry | Path:
    """A registered entry, or the path of an FMU file."""
    if not isinstance(kind, str):
        raise BadInput(f"{where} = {shown(kind)}: expected a component name or an .fmu file")
    if kind.endswith(".fmu"):
        return fmu_file(kind, where)
    try:
        return registry.entry(kind)
    except KeyError as exc:
        raise BadInput(f"{where} = {shown(kind)}: {exc.args[0]}") from None


def fmu_file(path: str, where: str) -> Path:
    """The FMU file ``path`` that a key (``where``) names, checked from its zip headers
    (``archive.check_fmu``: limits, names, a modelDescription.xml) before anything is built
    or extracted; BadInput otherwise."""
    if not Path(path).is_file():
        raise BadInput(f"{where} = {shown(path)}: no such FMU file")
    try:
        archive.check_fmu(Path(path))
    except archive.ArchiveError as exc:
        raise BadInput(f"{where} = {shown(path)}: {exc}") from None
    return Path(path)


def _order(given: Any, defaults: list[str], added: list[str], where: str) -> list[str]:
    everyone = defaults[:1] + added + defaults[1:]
    if given is None:
        return everyone
    if not (isinstance(given, list) and sorted(map(str, given)) == sorted(everyone)
            and len(set(given)) == len(given)):
        raise BadInput(f"{where}system.order = {shown(given)}: expected every instance once: "
                       f"{', '.join(everyone)}")
    return list(given)


def _with_parameters(elements: dict[str, Element], given: dict, where: str
                     ) -> dict[str, Element]:
    out = dict(elements)
    for name, values in given.items():
        key = f"{where}system.parameters.{name}"
        if name not in elements:
            raise BadInput(f"{key}: no component {shown(name)} in the system "
                           f"({', '.join(elements)})")
        if not isinstance(values, dict):
            raise BadInput(f"{key} = {shown(values)}: expected a table {{parameter: value}}")
        element, checked = elements[name], dict(values)
        if element.entry is not None:
            ports = {p.name: p for p in element.entry.component.PORTS}
            for parameter, value in values.items():
                port = ports.get(parameter)
                if port is None or port.causality != "parameter":
                    raise BadInput(f"{key}.{parameter} = {shown(value)}: "
                                   f"{element.entry.name} has no parameter {shown(parameter)}")
                try:
                    checked[parameter] = port.coerce(value)
                except ValueError as exc:
                    raise BadInput(f"{key}.{parameter}: {exc}") from None
        out[name] = Element(name, element.entry, element.fmu, {**element.parameters, **checked})
    return out


def _pairs(value: Any, key: str) -> list[Connection]:
    if not isinstance(value, list):
        raise BadInput(f"{key} = {shown(value)}: expected an array of [source, target] pairs")
    out = []
    for i, pair in enumerate(value):
        if not (isinstance(pair, list) and len(pair) == 2
                and all(isinstance(x, str) for x in pair)):
            raise BadInput(f"{key}[{i}] = {shown(pair)}: expected [\"A.output\", \"B.input\"]")
        try:
            for endpoint in pair:
                split_endpoint(endpoint)
        except SystemStructureError as exc:
            raise BadInput(f"{key}[{i}] = {shown(pair)}: {exc}") from None
        out.append(Connection(*pair))
    return out


def _connections(v: dict, preset: tuple[Connection, ...], where: str) -> list[Connection]:
    connections = list(preset)
    for i, c in enumerate(_pairs(v.get("system.disconnect", []), f"{where}system.disconnect")):
        if c not in connections:
            raise BadInput(f"{where}system.disconnect[{i}] = {shown([c.source, c.target])}: "
                           "not a connection of the preset system")
        connections.remove(c)
    return connections + _pairs(v.get("system.connections", []), f"{where}system.connections")


def check(structure: SystemStructure, where: str = "",
          foreign: Mapping[str, Mapping[str, Port]] | None = None) -> None:
    """The connections checked against the port tables of the registered components and the
    ``foreign`` FMUs' ({element: its model description's ports}, when read): those of a
    foreign FMU not given wait for its model description (``master.system.check_structure``).
    BadInput naming the connection otherwise."""
    ports = {name: {p.name: p for p in e.entry.component.ports_for(e.parameters)}
             for name, e in structure.elements.items() if e.entry is not None}
    ports |= dict(foreign or {})
    for c in structure.connections:
        for end in (c.source_slave, c.target_slave):
            if end not in structure.elements:
                raise BadInput(f"{where}connection {shown(c.source)} -> {shown(c.target)}: "
                               f"no component {shown(end)} in the system "
                               f"({', '.join(structure.elements)})")
    known = [c for c in structure.connections
             if c.source_slave in ports and c.target_slave in ports]
    try:
        check_structure(ports, known)
    except SystemStructureError as exc:
        raise BadInput(f"{where}[system]: {exc}") from None
