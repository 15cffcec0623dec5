"""SSP 1.0 archives: export a simulate scenario as ``NAME.ssp``, run any ``.ssp`` through our master.

An archive is a zip holding ``SystemStructure.ssd`` and the FMUs under ``resources/``. The
``.ssd`` uses the SSP 1.0 namespaces with the literal prefixes ``ssd``/``ssc``/``ssv``
(libcosim's parser matches the prefixes, not the namespace URIs). The step size is written as
libcosim's annotation ``com.opensimulationplatform`` →
``osp:Algorithm/osp:FixedStepAlgorithm@baseStepSize`` [s] in the ``DefaultExperiment``, whose
``stopTime`` [s] is the run length; our algorithm settings go in a second annotation
(``org.ssps-cosim``) that other tools ignore.

Running an archive: members are extracted to a temporary folder (a member that is absolute or
escapes the folder is refused), the ``.ssd`` is parsed, one ``FMUSlave`` is built per
component (``source`` relative to the ``.ssd``), its ``ParameterBindings`` (inline or a
``.ssv`` file) become the parameters and its ``Connections`` the system's connections. The
``Elements`` order is the order of initialisation and of Gauss-Seidel. Every problem found
before the run raises ``SSPError`` (a ``ScenarioError``: exit status 2, nothing written).

Running an FMU or an SSP archive runs the code inside it, with this process's rights.
"""
from __future__ import annotations

import math
import os
import sys
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable
from xml.sax.saxutils import quoteattr

from components.ports import INTEGER, shown
from orchestrator.safety import archive as zips
from orchestrator.run import assembly
from orchestrator.safety import atomic, caps, interrupts
from orchestrator.master.algorithms import interface_pair
from orchestrator.safety.folders import check_writable, claimed
from orchestrator.run.assembly import Run, RunSettings
from orchestrator.scenario.keys import type_complaint
from orchestrator.scenario.file import Scenario, ScenarioError, check, load, parse_override

SSD_NAME = "SystemStructure.ssd"
NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
      "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
      "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
      "ssps": "https://github.com/ssps-cosim/ssp"}
OSP_ANNOTATION, OUR_ANNOTATION = "com.opensimulationplatform", "org.ssps-cosim"
# settings of an SSP run taken from our annotation and from --set [their scenario key]
RUN_KEYS = ("simulation.algorithm", "simulation.extrapolation", "simulation.tolerance",
            "simulation.max_iterations", "simulation.step", "simulation.fields_every")
STOP_KEY = "simulation.stop_time"     # [s], SSP runs only (a foreign system has no orbit)
OUTPUTS = ("timeseries.csv", "summary.json", "fields.npz", "euler_angles.png", "slack.png",
           "deformation_history.png")
_TYPES = ("Real", "Integer", "String")
# An .ssd or .ssv file: ours is 54 kB for three components and 500 connectors; 16 MiB holds
# hundreds of such components and parses in ~200 MB (ElementTree keeps ~10 × the text).
MAX_XML_BYTES = 16 * 2 ** 20


class SSPError(ScenarioError):
    """A bad SSP archive or export request; the message names the file and the element."""


# ---------------------------------------------------------------- export


def export(scenario: Scenario, out: str | Path) -> Path:
    """Write the simulate ``scenario`` as the SSP archive ``out``; return its path.

    The FMUs are built (or reused) and the system is checked first; the archive is written to a
    temporary file next to ``out`` and moved into place only when complete.
    """
    from orchestrator.run import simulate
    from orchestrator.scenario.structure import describe

    out = Path(out)
    if scenario.kind != "simulate":
        raise SSPError(f"{scenario.path}: kind = {scenario.kind!r}: only a simulate scenario "
                       "can be exported as SSP")
    if scenario.values["simulation.solver"] != "cosim":
        raise SSPError(f"{scenario.path}: simulation.solver must be 'cosim' to export FMUs")
    if out.suffix != ".ssp":
        raise SSPError(f"-o {out}: the archive name must end in .ssp")
    if out.is_dir() or not out.parent.is_dir():
        raise SSPError(f"-o {out}: is a folder or its folder does not exist")
    simulate.preflight(scenario)           # FMUs build and load, connections check
    v, description = scenario.values, describe(scenario)
    fmus = simulate.fmu_paths(description, Path(v["simulation.fmu_dir"]))
    texts = archive_texts(scenario.name, fmus, description.connections,
                          description.parameters, v["simulation.step"],
                          simulate.settings(scenario).t_end, _settings_of(v))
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


def ssv_path(component: str) -> str:
    """The archive member of a component's parameter values."""
    return f"resources/{component}.ssv"


def ssv_text(set_name: str, values: dict[str, Any], types: dict[str, str]) -> str:
    """An SSP 1.0 ``ssv:ParameterSet`` ``set_name`` of ``values`` ({name: value}) typed by
    ``types``. Every component's set carries the system's name: an importer that applies
    parameter sets by name (ecos: ``init(parameter_set=name)``) applies them all at once."""
    body = "".join(
        f"<ssv:Parameter name={quoteattr(k)}><ssv:{types[k]} value={quoteattr(_text(v))}/>"
        f"</ssv:Parameter>" for k, v in values.items())
    return "\n".join([
        '<?xml version="1.0" encoding="UTF-8"?>',
        f'<ssv:ParameterSet xmlns:ssv="{NS["ssv"]}" version="1.0" '
        f'name={quoteattr(set_name)}>',
        f"<ssv:Parameters>{body}</ssv:Parameters></ssv:ParameterSet>", ""])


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


def ssd_text(name: str, described: dict[str, tuple], connections,
             parameters: dict[str, dict], step: float, stop_time: float,
             settings: dict[str, Any]) -> str:
    """The ``SystemStructure.ssd`` of components ``described`` ({name: (variables, unit
    definitions)} of ``_variables``, in order): connectors, connections, a ParameterBinding
    to each component's ``.ssv`` (the SSP's file form, which importers read), the
    ``ssd:Units`` of every unit a connector uses, the default experiment."""
    elements, units = [], {}
    for comp, (variables, definitions) in described.items():
        connectors = "".join(
            f"<ssd:Connector name={quoteattr(x.name)} kind=\"{x.causality}\">"
            f"<ssc:{x.type}{_unit_attr(x.unit) if x.type == 'Real' else ''}/></ssd:Connector>"
            for x in variables)
        used = {x.unit for x in variables if x.type == "Real" and x.unit}
        units.update({u.name: u for u in definitions if u.name in used})
        binding = (f'<ssd:ParameterBindings><ssd:ParameterBinding '
                   f'source="{ssv_path(comp)}"/></ssd:ParameterBindings>'
                   if parameters.get(comp) else "")
        elements.append(
            f'<ssd:Component name={quoteattr(comp)} type="application/x-fmu-sharedlibrary" '
            f'source="resources/{comp}.fmu"><ssd:Connectors>{connectors}</ssd:Connectors>'
            f'{binding}</ssd:Component>')
    links = "".join(
        f'<ssd:Connection startElement={quoteattr(c.source_slave)} '
        f'startConnector={quoteattr(c.source_variable)} endElement={quoteattr(c.target_slave)} '
        f'endConnector={quoteattr(c.target_variable)}/>' for c in connections)
    ours = " ".join(f"{k}={quoteattr(_text(val))}" for k, val in settings.items())
    namespaces = " ".join(f'xmlns:{p}="{uri}"' for p, uri in NS.items())
    return "\n".join([
        '<?xml version="1.0" encoding="UTF-8"?>',
        f'<ssd:SystemStructureDescription {namespaces} version="1.0" name={quoteattr(name)}>',
        f'<ssd:System name={quoteattr(name)}><ssd:Elements>', *elements, "</ssd:Elements>",
        f"<ssd:Connections>{links}</ssd:Connections></ssd:System>",
        _units_text(units.values()),
        f'<ssd:DefaultExperiment startTime="0.0" stopTime="{stop_time!r}"><ssd:Annotations>',
        f'<ssc:Annotation type="{OSP_ANNOTATION}"><osp:Algorithm>'
        f'<osp:FixedStepAlgorithm baseStepSize="{float(step)!r}"/></osp:Algorithm>'
        f'</ssc:Annotation>',
        f'<ssc:Annotation type="{OUR_ANNOTATION}"><ssps:Simulation {ours}/></ssc:Annotation>',
        "</ssd:Annotations></ssd:DefaultExperiment>",
        "</ssd:SystemStructureDescription>", ""])


_BASE_EXPONENTS = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")


def _units_text(units) -> str:
    """``ssd:Units``: each FMU unit definition as an ``ssc:Unit`` with its SI exponents."""
    def base(u) -> str:
        b = u.baseUnit
        exponents = [f'{k}="{getattr(b, k)}"' for k in _BASE_EXPONENTS if b and getattr(b, k)]
        if b and b.factor != 1.0:
            exponents.append(f'factor="{b.factor!r}"')
        if b and b.offset != 0.0:
            exponents.append(f'offset="{b.offset!r}"')
        return f"<ssc:BaseUnit {' '.join(exponents)}/>"
    return "<ssd:Units>" + "".join(f"<ssc:Unit name={quoteattr(u.name)}>{base(u)}</ssc:Unit>"
                                   for u in sorted(units, key=lambda u: u.name)) + "</ssd:Units>"


def _unit_attr(unit: str | None) -> str:
    return f" unit={quoteattr(unit)}" if unit else ""


def _text(value: Any) -> str:
    return repr(float(value)) if isinstance(value, float) else str(value)


# ---------------------------------------------------------------- extract and parse


def extract(archive: Path, folder: Path) -> None:
    """Extract the zip ``archive`` into ``folder`` within ``archive.SSP_LIMITS`` (sizes, ratio,
    members; no absolute, escaping or linked member); SSPError naming the member otherwise."""
    try:
        zips.extract(archive, folder, zips.SSP_LIMITS)
    except zips.ArchiveError as exc:
        raise SSPError(str(exc)) from None


def _parsed(path: Path, label: str) -> ET.Element:
    """The root of the XML file ``path`` (at most ``MAX_XML_BYTES``); SSPError otherwise."""
    size = path.stat().st_size
    if size > MAX_XML_BYTES:
        raise SSPError(f"{label}: {size:,} bytes, more than the {MAX_XML_BYTES:,} an SSP "
                       "XML file may have")
    try:
        return ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise SSPError(f"{label}: malformed XML ({exc})") from None


@dataclass
class Component:
    """One ``ssd:Component``: its FMU file, declared connectors and bound parameters."""

    name: str
    source: Path
    connectors: dict[str, str] = field(default_factory=dict)        # {name: kind}
    parameters: dict[str, Any] = field(default_factory=dict)


@dataclass
class Description:
    """What a ``.ssd`` describes."""

    name: str
    components: list[Component]
    connections: list        # list[Connection]
    step: float | None       # [s], from libcosim's annotation
    stop_time: float | None  # [s]
    settings: dict[str, str]  # our annotation's attributes (text)


def _q(tag: str) -> str:
    prefix, local = tag.split(":")
    return f"{{{NS[prefix]}}}{local}"


def _required(node: ET.Element, attribute: str, where: str) -> str:
    value = node.get(attribute)
    if value is None or value == "":
        raise SSPError(f"{where}: missing attribute {attribute!r}")
    return value


def parse(ssd: Path) -> Description:
    """Parse ``ssd`` (the folder of it is the base of relative sources); SSPError on any flaw."""
    from orchestrator.master.system import Connection

    label = ssd.name
    root = _parsed(ssd, label)
    if root.tag != _q("ssd:SystemStructureDescription"):
        raise SSPError(f"{label}: root element {root.tag!r} is not "
                       "ssd:SystemStructureDescription (SSP 1.0 namespace)")
    system = root.find("ssd:System", NS)
    if system is None:
        raise SSPError(f"{label}: no ssd:System element")
    elements = system.find("ssd:Elements", NS)
    if elements is None or not elements.findall("ssd:Component", NS):
        raise SSPError(f"{label}: ssd:System has no ssd:Elements/ssd:Component")
    found = elements.findall("ssd:Component", NS)
    complaint = caps.components_complaint(len(found))
    if complaint:
        raise SSPError(f"{label}: {complaint}")
    components = [_component(c, ssd, label) for c in found]
    names = [c.name for c in components]
    if len(set(names)) != len(names):
        raise SSPError(f"{label}: two ssd:Component elements have the same name")
    connections = []
    for i, c in enumerate(system.findall("ssd:Connections/ssd:Connection", NS)):
        where = f"{label}: ssd:Connection #{i + 1}"
        ends = [_required(c, a, where) if c.get(a) is not None else None for a in
                ("startElement", "startConnector", "endElement", "endConnector")]
        if ends[0] is None or ends[2] is None:
            raise SSPError(f"{where}: a connection to the system's own connectors is not "
                           "supported (startElement and endElement are needed)")
        for element in (ends[0], ends[2]):
            if element not in names:
                raise SSPError(f"{where}: no ssd:Component named {element!r}")
        connections.append(Connection(f"{ends[0]}.{ends[1]}", f"{ends[2]}.{ends[3]}"))
    step, stop, settings = _experiment(root, label)
    return Description(root.get("name", ""), components, connections, step, stop, settings)


def _component(node: ET.Element, ssd: Path, label: str) -> Component:
    name = _required(node, "name", f"{label}: ssd:Component")
    where = f"{label}: ssd:Component {name!r}"
    source = _required(node, "source", where)
    base = ssd.parent.resolve()
    path = (base / source).resolve()
    if source.startswith(("/", "\\")) or "://" in source or not path.is_relative_to(base):
        raise SSPError(f"{where}: source {source!r} must be a path inside the archive")
    if not path.is_file():
        raise SSPError(f"{where}: source {source!r}: no such FMU in the archive")
    comp = Component(name, path)
    for conn in node.findall("ssd:Connectors/ssd:Connector", NS):
        comp.connectors[_required(conn, "name", f"{where}: ssd:Connector")] = conn.get("kind", "")
    for i, binding in enumerate(node.findall("ssd:ParameterBindings/ssd:ParameterBinding", NS)):
        at = f"{where}: ssd:ParameterBinding #{i + 1}"
        if binding.get("source"):
            sets = [_ssv_file(base, binding.get("source"), at)]
        else:
            sets = binding.findall("ssd:ParameterValues/ssv:ParameterSet", NS)
        for parameter_set in sets:
            comp.parameters.update(_parameter_set(parameter_set, at))
    return comp


def _ssv_file(base: Path, source: str, where: str) -> ET.Element:
    path = (base / source).resolve()
    if not path.is_relative_to(base) or not path.is_file():
        raise SSPError(f"{where}: source {source!r}: no such .ssv file in the archive")
    root = _parsed(path, source)
    if root.tag != _q("ssv:ParameterSet"):
        raise SSPError(f"{source}: root element is not ssv:ParameterSet")
    return root


def _parameter_set(node: ET.Element, where: str) -> dict[str, Any]:
    values = {}
    for p in node.findall("ssv:Parameters/ssv:Parameter", NS):
        name = _required(p, "name", f"{where}: ssv:Parameter")
        typed = [(t, p.find(f"ssv:{t}", NS)) for t in ("Real", "Integer", "Boolean", "String")]
        typed = [(t, x) for t, x in typed if x is not None]
        if not typed:
            raise SSPError(f"{where}: ssv:Parameter {name!r} has no ssv:Real/Integer/String value")
        kind, value = typed[0]
        at = f"{where}: ssv:Parameter {shown(name)}: ssv:{kind}"
        values[name] = _value(kind, _required(value, "value", at), at)
    return values


def _value(kind: str, text: str, where: str) -> Any:
    """The ``value`` attribute ``text`` of an ssv:Real, Integer, Boolean or String: a finite
    Real within ±``MAGNITUDE_LIMIT``, an Integer that FMI 2's 32-bit int holds (4294967311
    arrived as 15); SSPError naming it otherwise."""
    if kind in ("String", "Boolean"):
        return text if kind == "String" else text.strip().lower() in ("true", "1")
    try:
        value = float(text) if kind == "Real" else int(text)
    except ValueError:
        raise SSPError(f"{where}@value = {shown(text)}: not a{'n' * (kind == 'Integer')} "
                       f"{kind}") from None
    complaint = type_complaint(float, "", value) if kind == "Real" else INTEGER.complaint(value)
    if complaint:
        raise SSPError(f"{where}@value = {shown(text)}: {complaint}"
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
        raise SSPError(f"{where} = {text!r}: not a number") from None
    if not (math.isfinite(value) and value >= 0):
        raise SSPError(f"{where} = {text!r}: must be a finite number >= 0")
    return value


# ---------------------------------------------------------------- run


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
                raise SSPError(f"--set {key} = {shown(value)}: expected a finite number of "
                               "seconds > 0")
            stop = float(value)
        elif key in RUN_KEYS:
            values[key] = check(key, value, "--set ")
        else:
            raise SSPError(f"--set {key}: not a setting of an SSP run (one of "
                           f"{', '.join(RUN_KEYS + (STOP_KEY,))})")
    if not stop:
        raise SSPError(f"{label}: no ssd:DefaultExperiment@stopTime: give --set {STOP_KEY}=SECONDS")
    step = values["simulation.step"]
    if not stop / step <= caps.MAX_STEPS:                # before rounding: it may be inf
        raise SSPError(f"{label}: stop time {stop!r} s / step {step!r} s = "
                       f"{stop / step:.3g} steps, more than the {caps.MAX_STEPS:,} one run "
                       "may take")
    if abs(stop / step - round(stop / step)) > 1e-9 * max(1.0, stop / step) or stop < step:
        raise SSPError(f"{label}: stop time {stop!r} s is not a whole number of steps of "
                       f"{step!r} s")
    if values["simulation.algorithm"] == "strong" and not strong and not can_rollback:
        raise SSPError(f"{label}: the strong scheme finds no attitude–panel pair to couple, "
                       "and its fallback, the iterative algorithm, needs FMUs with "
                       "canGetAndSetFMUstate; use --set simulation.algorithm=jacobi")
    if values["simulation.algorithm"] == "iterative" and not can_rollback:
        raise SSPError(f"{label}: the iterative algorithm needs FMUs with canGetAndSetFMUstate; "
                       "use --set simulation.algorithm=jacobi")
    return RunSettings(values["simulation.algorithm"], values["simulation.extrapolation"],
                       values["simulation.tolerance"], values["simulation.max_iterations"],
                       step, round(stop / step), "cosim", values["simulation.fields_every"])


def load_defaults() -> dict[str, Any]:
    """The scenario schema's defaults of the run keys."""
    from orchestrator.scenario.file import schema

    return {k: schema()[k].default for k in RUN_KEYS}


def _typed(text: str, like: Any, where: str) -> Any:
    """The attribute ``text`` as the type of the default ``like``; SSPError naming it."""
    if isinstance(like, str):
        return text
    try:
        return type(like)(text)
    except ValueError:
        kind = "an integer" if isinstance(like, int) else "a number"
        raise SSPError(f"{where} = {shown(text)}: expected {kind}") from None


@dataclass
class Prepared:
    """An extracted, parsed and checked SSP archive, ready to run (``close`` when done)."""

    path: Path
    folder: tempfile.TemporaryDirectory
    description: Description
    system: Any              # System
    settings: RunSettings

    def close(self) -> None:
        for slave in self.system.slaves.values():
            slave.terminate()
        self.folder.cleanup()


def prepare(archive: str | Path, overrides: Iterable[str] = ()) -> Prepared:
    """Extract, parse and check ``archive``; SSPError naming the problem (nothing kept)."""
    from orchestrator.master.slaves import FMUSlave, SlaveError
    from orchestrator.master.system import System, SystemStructureError

    archive = Path(archive)
    if not archive.is_file():
        raise SSPError(f"{archive}: no such SSP archive")
    folder = tempfile.TemporaryDirectory(prefix="ssps_ssp_")
    slaves: dict = {}
    try:
        extract(archive, Path(folder.name))
        ssd = Path(folder.name) / SSD_NAME
        if not ssd.is_file():
            raise SSPError(f"{archive}: no {SSD_NAME} at the top of the archive")
        description = parse(ssd)
        label = f"{archive}: {SSD_NAME}"
        for comp in description.components:
            try:
                slaves[comp.name] = FMUSlave(comp.source, comp.name)
            except (SlaveError, zips.ArchiveError) as exc:
                raise SSPError(f"{label}: ssd:Component {comp.name!r}: {exc}") from None
            except Exception as exc:     # fmpy: not a zip, no modelDescription.xml, …
                raise SSPError(f"{label}: ssd:Component {comp.name!r}: source is not a "
                               f"usable FMU ({type(exc).__name__}: {exc})") from None
            _check_connectors(comp, slaves[comp.name], label)
        system = System(slaves, description.connections,
                        {c.name: c.parameters for c in description.components if c.parameters})
        try:
            system.check()
        except SystemStructureError as exc:
            raise SSPError(f"{label}: {exc}") from None
        for comp in description.components:
            _check_parameters(comp, slaves[comp.name], label)
        settings = run_settings(description, overrides,
                                all(s.can_rollback for s in slaves.values()), label,
                                not isinstance(interface_pair(system), str))
        fields = sum("[" in n and p.causality == "output" for slave in slaves.values()
                     for n, p in slave.ports().items())
        complaint = caps.run_complaint(settings.steps, settings.fields_every, fields)
        if complaint:
            raise SSPError(f"{label}: {complaint}")
        return Prepared(archive, folder, description, system, settings)
    except BaseException:
        for slave in slaves.values():
            slave.terminate()
        folder.cleanup()
        raise


def _check_parameters(comp: Component, slave, label: str) -> None:
    """The bound parameter values against the FMU's variables (type, finite, an Integer of
    32 bits): a value the FMU cannot hold is bad input here, not a wrapped one in the run."""
    ports = slave.ports()
    for name, value in comp.parameters.items():
        try:
            ports[name].coerce(value)
        except ValueError as exc:
            raise SSPError(f"{label}: ssd:Component {comp.name!r}: ssv:Parameter {exc}") \
                from None


def _check_connectors(comp: Component, slave, label: str) -> None:
    ports = slave.ports()
    for name, kind in comp.connectors.items():
        if name not in ports:
            raise SSPError(f"{label}: ssd:Component {comp.name!r}: ssd:Connector {name!r} is "
                           "not a variable of its FMU")
        if kind in ("input", "output", "parameter") and ports[name].causality != kind:
            raise SSPError(f"{label}: ssd:Component {comp.name!r}: ssd:Connector {name!r} has "
                           f"kind {kind!r}, the FMU says {ports[name].causality!r}")


def execute(prepared: Prepared, progress: bool = False) -> Run:
    """Run a prepared archive with our master (``orchestrator.run.assembly``), with a progress
    bar if ``progress``; the slaves are terminated at the end."""
    return assembly.run(prepared.system, prepared.settings,
                        label=prepared.path.stem if progress else None)


def run(archive: str | Path, overrides: Iterable[str] = ()) -> Run:
    """Run the SSP ``archive`` through our orchestrator (Python API); SSPError on bad input."""
    prepared = prepare(archive, overrides)
    try:
        return execute(prepared)
    finally:
        prepared.folder.cleanup()


def summary(archive: Path, outcome: Run) -> dict[str, Any]:
    """The summary.json of an SSP run: the ``simulate`` keys that the recorded outputs allow
    (``assembly.summary``, as for a scenario file), ``complete`` and, when a slave failed,
    ``error`` (as a scenario's summary has them)."""
    data = {"ssp": {"file": str(archive)}, "simulate": assembly.summary(outcome)}
    if outcome.result.error is not None:
        data["error"] = str(outcome.result.error)
    return data | {"complete": data["simulate"]["complete"]}


def export_command(scenario_path: Path, out: Path, overrides: list[str]) -> int:
    """``ssps export-ssp``: 0, or SSPError/ScenarioError for the caller (exit 2). Says first
    where our FMUs are built or reused (``simulation.fmu_dir``, relative to the current
    folder), since a first export builds them there."""
    scenario = load(scenario_path, overrides)
    fmu_dir = scenario.values.get("simulation.fmu_dir")
    if scenario.kind == "simulate" and fmu_dir:
        print(f"ssps: our FMUs are built (when missing or older than the sources) or reused "
              f"in {Path(fmu_dir).resolve()} (simulation.fmu_dir)")
    path = export(scenario, out)
    print(f"ssps: wrote {path}")
    return 0


def run_command(archive: Path, out: Path | None, overrides: list[str]) -> int:
    """``ssps run NAME.ssp``: 0 done, 1 a slave failed, 130 interrupted; bad input raises
    (an unwritable or busy results folder too, before the archive is extracted or run).
    Each file is written whole and summary.json last, always, with ``complete``."""
    out = out or Path("results") / archive.stem
    check_writable(out)
    prepared = prepare(archive, overrides)
    try:
        with claimed(out) as folder:
            outcome = _run_into(archive, prepared, folder)
    finally:
        prepared.close()
    if outcome.result.error is not None:
        print(f"ssps: {archive}: {outcome.result.error}", file=sys.stderr)
        return 1
    if not outcome.result.complete:
        print(f"ssps: {archive}: interrupted; what was computed is in {folder}",
              file=sys.stderr)
        return 130
    print(f"ssps: {archive}: {outcome.result.steps} steps in "
          f"{outcome.result.wall_time_s:.1f} s; results in {folder}")
    return 0


def _run_into(archive: Path, prepared: Prepared, folder: Path) -> Run:
    """Run ``prepared`` and write its results into the claimed ``folder``."""
    for name in OUTPUTS:
        (folder / name).unlink(missing_ok=True)
    data: dict[str, Any] = {"ssp": {"file": str(archive)}, "complete": False}
    try:
        outcome = execute(prepared, progress=True)
        data = summary(archive, outcome)
        with interrupts.shielded():
            assembly.write(outcome, folder, archive.name)
    except BaseException as exc:          # a full disk, Ctrl-C, SIGTERM
        data |= {"complete": False,
                 "error": interrupts.STOPPED if interrupts.ctrl_c(exc) else
                 f"{type(exc).__name__}: {exc}"}
        raise
    finally:
        with interrupts.shielded():
            atomic.write_json(folder / "summary.json", data)
    return outcome
