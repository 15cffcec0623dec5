"""Reading an SSP archive: its members extracted bounded (``safety.archive``), its
``SystemStructure.ssd`` and ``.ssv`` files parsed into the system's components (FMU file,
declared connectors and their units, bound parameter values and the units they are given in,
with the units the files define: ``ssp.units``), connections and default experiment. Every
flaw raises ``BadInput`` naming the file and the element; a parameter set that gives one
parameter twice is one."""
from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from components.ports import INTEGER, shown
from orchestrator.master.system import Connection
from orchestrator.safety import archive as zips
from orchestrator.safety import caps
from orchestrator.safety.errors import BadInput
from orchestrator.scenario.keys import type_complaint
from orchestrator.ssp.format import MAX_XML_BYTES, NS, OSP_ANNOTATION, OUR_ANNOTATION
from orchestrator.ssp.units import Unit, parse_units


def extract(archive: Path, folder: Path) -> None:
    """Extract the zip ``archive`` into ``folder`` within ``archive.SSP_LIMITS`` (sizes, ratio,
    members; no absolute, escaping or linked member); BadInput naming the member otherwise."""
    try:
        zips.extract(archive, folder, zips.SSP_LIMITS)
    except zips.ArchiveError as exc:
        raise BadInput(str(exc)) from None


def _parsed(path: Path, label: str) -> ET.Element:
    """The root of the XML file ``path`` (at most ``MAX_XML_BYTES``); BadInput otherwise."""
    size = path.stat().st_size
    if size > MAX_XML_BYTES:
        raise BadInput(f"{label}: {size:,} bytes, more than the {MAX_XML_BYTES:,} an SSP "
                       "XML file may have")
    try:
        return ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise BadInput(f"{label}: malformed XML ({exc})") from None


@dataclass
class Component:
    """One ``ssd:Component``: its FMU file, declared connectors and bound parameters; the
    unit a connector declares and the unit a Real parameter value is given in, with its
    definition where the .ssv or the .ssd has one."""

    name: str
    source: Path
    connectors: dict[str, str] = field(default_factory=dict)        # {name: kind}
    parameters: dict[str, Any] = field(default_factory=dict)
    connector_units: dict[str, str] = field(default_factory=dict)   # {connector: unit}
    parameter_units: dict[str, tuple[str, Unit | None]] = field(default_factory=dict)


@dataclass
class Description:
    """What a ``.ssd`` describes."""

    name: str
    components: list[Component]
    connections: list        # list[Connection]
    step: float | None       # [s], from libcosim's annotation
    stop_time: float | None  # [s]
    settings: dict[str, str]  # our annotation's attributes (text)
    units: dict[str, Unit] = field(default_factory=dict)    # the .ssd's ssd:Units


def _q(tag: str) -> str:
    prefix, local = tag.split(":")
    return f"{{{NS[prefix]}}}{local}"


def _required(node: ET.Element, attribute: str, where: str) -> str:
    value = node.get(attribute)
    if value is None or value == "":
        raise BadInput(f"{where}: missing attribute {attribute!r}")
    return value


def parse(ssd: Path) -> Description:
    """Parse ``ssd`` (the folder of it is the base of relative sources); BadInput on any flaw."""
    label = ssd.name
    root = _parsed(ssd, label)
    if root.tag != _q("ssd:SystemStructureDescription"):
        raise BadInput(f"{label}: root element {root.tag!r} is not "
                       "ssd:SystemStructureDescription (SSP 1.0 namespace)")
    system = root.find("ssd:System", NS)
    if system is None:
        raise BadInput(f"{label}: no ssd:System element")
    elements = system.find("ssd:Elements", NS)
    if elements is None or not elements.findall("ssd:Component", NS):
        raise BadInput(f"{label}: ssd:System has no ssd:Elements/ssd:Component")
    found = elements.findall("ssd:Component", NS)
    complaint = caps.components_complaint(len(found))
    if complaint:
        raise BadInput(f"{label}: {complaint}")
    units = parse_units(root.find("ssd:Units", NS), NS, f"{label}: ssd:Units")
    components = [_component(c, ssd, label, units) for c in found]
    names = [c.name for c in components]
    if len(set(names)) != len(names):
        raise BadInput(f"{label}: two ssd:Component elements have the same name")
    connections = []
    for i, c in enumerate(system.findall("ssd:Connections/ssd:Connection", NS)):
        where = f"{label}: ssd:Connection #{i + 1}"
        ends = [_required(c, a, where) if c.get(a) is not None else None for a in
                ("startElement", "startConnector", "endElement", "endConnector")]
        if ends[0] is None or ends[2] is None:
            raise BadInput(f"{where}: a connection to the system's own connectors is not "
                           "supported (startElement and endElement are needed)")
        for element in (ends[0], ends[2]):
            if element not in names:
                raise BadInput(f"{where}: no ssd:Component named {element!r}")
        connections.append(Connection(f"{ends[0]}.{ends[1]}", f"{ends[2]}.{ends[3]}"))
    step, stop, settings = _experiment(root, label)
    return Description(root.get("name", ""), components, connections, step, stop, settings,
                       units)


def _component(node: ET.Element, ssd: Path, label: str, units: dict[str, Unit]
               ) -> Component:
    name = _required(node, "name", f"{label}: ssd:Component")
    where = f"{label}: ssd:Component {name!r}"
    source = _required(node, "source", where)
    base = ssd.parent.resolve()
    path = (base / source).resolve()
    if source.startswith(("/", "\\")) or "://" in source or not path.is_relative_to(base):
        raise BadInput(f"{where}: source {source!r} must be a path inside the archive")
    if not path.is_file():
        raise BadInput(f"{where}: source {source!r}: no such FMU in the archive")
    comp = Component(name, path)
    for conn in node.findall("ssd:Connectors/ssd:Connector", NS):
        connector = _required(conn, "name", f"{where}: ssd:Connector")
        comp.connectors[connector] = conn.get("kind", "")
        real = conn.find("ssc:Real", NS)
        if real is not None and real.get("unit"):
            comp.connector_units[connector] = real.get("unit")
    for i, binding in enumerate(node.findall("ssd:ParameterBindings/ssd:ParameterBinding", NS)):
        at = f"{where}: ssd:ParameterBinding #{i + 1}"
        if binding.get("source"):
            sets = [_ssv_file(base, binding.get("source"), at)]
        else:
            sets = binding.findall("ssd:ParameterValues/ssv:ParameterSet", NS)
        for parameter_set in sets:
            values, given_in = _parameter_set(parameter_set, at, units)
            comp.parameters.update(values)
            for name in values:
                comp.parameter_units.pop(name, None)
            comp.parameter_units.update(given_in)
    return comp


def _ssv_file(base: Path, source: str, where: str) -> ET.Element:
    path = (base / source).resolve()
    if not path.is_relative_to(base) or not path.is_file():
        raise BadInput(f"{where}: source {source!r}: no such .ssv file in the archive")
    root = _parsed(path, source)
    if root.tag != _q("ssv:ParameterSet"):
        raise BadInput(f"{source}: root element is not ssv:ParameterSet")
    return root


def _parameter_set(node: ET.Element, where: str, units: dict[str, Unit]
                   ) -> tuple[dict[str, Any], dict[str, tuple[str, Unit | None]]]:
    """({parameter: value}, {parameter: (the unit its Real is given in, its definition from
    the set's ssv:Units or the .ssd's, or None)}); BadInput for a parameter given twice."""
    values, given_in = {}, {}
    units = units | parse_units(node.find("ssv:Units", NS), NS, f"{where}: ssv:Units")
    for p in node.findall("ssv:Parameters/ssv:Parameter", NS):
        name = _required(p, "name", f"{where}: ssv:Parameter")
        if name in values:
            raise BadInput(f"{where}: ssv:Parameter {shown(name)} is given twice in one "
                           "parameter set (which value is meant?)")
        typed = [(t, p.find(f"ssv:{t}", NS)) for t in ("Real", "Integer", "Boolean", "String")]
        typed = [(t, x) for t, x in typed if x is not None]
        if not typed:
            raise BadInput(f"{where}: ssv:Parameter {name!r} has no ssv:Real/Integer/String value")
        kind, value = typed[0]
        at = f"{where}: ssv:Parameter {shown(name)}: ssv:{kind}"
        values[name] = _value(kind, _required(value, "value", at), at)
        if kind == "Real" and value.get("unit"):
            given_in[name] = (value.get("unit"), units.get(value.get("unit")))
    return values, given_in


def _value(kind: str, text: str, where: str) -> Any:
    """The ``value`` attribute ``text`` of an ssv:Real, Integer, Boolean or String: a finite
    Real within ±``MAGNITUDE_LIMIT``, an Integer that FMI 2's 32-bit int holds (4294967311
    arrived as 15); BadInput naming it otherwise."""
    if kind in ("String", "Boolean"):
        return text if kind == "String" else text.strip().lower() in ("true", "1")
    try:
        value = float(text) if kind == "Real" else int(text)
    except ValueError:
        raise BadInput(f"{where}@value = {shown(text)}: not a{'n' * (kind == 'Integer')} "
                       f"{kind}") from None
    complaint = type_complaint(float, "", value) if kind == "Real" else INTEGER.complaint(value)
    if complaint:
        raise BadInput(f"{where}@value = {shown(text)}: {complaint}"
                       f"{' (an FMI 2 Integer)' if kind == 'Integer' else ''}")
    return value


def _experiment(root: ET.Element, label: str) -> tuple[float | None, float | None, dict]:
    experiment = root.find("ssd:DefaultExperiment", NS)
    if experiment is None:
        return None, None, {}
    stop = _number(experiment.get("stopTime"), f"{label}: ssd:DefaultExperiment@stopTime")
    step, settings = None, {}
    for note in experiment.findall("ssd:Annotations/ssc:Annotation", NS):
        if note.get("type") == OSP_ANNOTATION:
            fixed = note.find("osp:Algorithm/osp:FixedStepAlgorithm", NS)
            if fixed is not None:
                step = _number(fixed.get("baseStepSize"),
                               f"{label}: osp:FixedStepAlgorithm@baseStepSize")
        elif note.get("type") == OUR_ANNOTATION:
            ours = note.find("ssps:Simulation", NS)
            settings = dict(ours.attrib) if ours is not None else {}
    return step, stop, settings


def _number(text: str | None, where: str) -> float | None:
    if text is None:
        return None
    try:
        value = float(text)
    except ValueError:
        raise BadInput(f"{where} = {text!r}: not a number") from None
    if not (math.isfinite(value) and value >= 0):
        raise BadInput(f"{where} = {text!r}: must be a finite number >= 0")
    return value


