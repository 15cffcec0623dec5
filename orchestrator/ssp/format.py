"""SSP 1.0 as we write and read it: the names, namespaces and annotations, and the texts of an
archive's ``SystemStructure.ssd`` and ``.ssv`` parameter sets.

The ``.ssd`` uses the SSP 1.0 namespaces with the literal prefixes ``ssd``/``ssc``/``ssv``
(libcosim's parser matches the prefixes, not the namespace URIs). The step size is written as
libcosim's annotation ``com.opensimulationplatform`` →
``osp:Algorithm/osp:FixedStepAlgorithm@baseStepSize`` [s] in the ``DefaultExperiment``, whose
``stopTime`` [s] is the run length; our algorithm settings go in a second annotation
(``org.ssps-cosim``) that other tools ignore.
"""
from __future__ import annotations

from typing import Any
from xml.sax.saxutils import quoteattr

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
_TYPES = ("Real", "Integer", "String")
# An .ssd or .ssv file: ours is 54 kB for three components and 500 connectors; 16 MiB holds
# hundreds of such components and parses in ~200 MB (ElementTree keeps ~10 × the text).
MAX_XML_BYTES = 16 * 2 ** 20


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
