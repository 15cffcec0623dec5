"""Units as SSP 1.0 and FMI 2.0 define them: a unit is SI base-unit exponents with a factor
and an offset, value_SI = factor · value + offset (SSP 1.0 §5.3.2 ``ssc:BaseUnit``, FMI 2.0
§2.2.2 ``BaseUnit``). An ``.ssv`` value given in a unit is converted into the unit of the FMU
variable it sets, through SI, when both are defined and of the same dimension; otherwise it
is refused (``altitude = 500`` with ``unit="km"`` ran at 500 m). A unit is defined by the
``ssv:Units`` of its parameter set, the ``.ssd``'s ``ssd:Units`` or the FMU's
``UnitDefinitions``, in that order; a unit the FMU names without defining it is taken as
itself only.
"""
from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from typing import Mapping

from components.ports import shown
from orchestrator.safety.errors import BadInput

BASE = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")


@dataclass(frozen=True)
class Unit:
    """One unit: its SI base-unit exponents (in the order of ``BASE``), factor and offset."""

    exponents: tuple[int, ...]
    factor: float = 1.0
    offset: float = 0.0

    def dimension(self) -> str:
        """The exponents as a text: 'm', 'kg m2 s-2', '1'."""
        parts = [b if e == 1 else f"{b}{e}" for b, e in zip(BASE, self.exponents) if e]
        return " ".join(parts) or "1"


def parse_units(container: ET.Element | None, ns: Mapping[str, str], where: str
                ) -> dict[str, Unit]:
    """{name: Unit} of the ``ssc:Unit`` elements of an ``ssd:Units`` or ``ssv:Units``
    element (None: none); BadInput naming a malformed one."""
    units: dict[str, Unit] = {}
    if container is None:
        return units
    for node in container.findall("ssc:Unit", ns):
        name = node.get("name")
        at = f"{where}: ssc:Unit {shown(name)}"
        if not name:
            raise BadInput(f"{where}: an ssc:Unit without a name")
        if name in units:
            raise BadInput(f"{at}: defined twice")
        base = node.find("ssc:BaseUnit", ns)
        if base is None:
            raise BadInput(f"{at}: no ssc:BaseUnit")
        units[name] = _base_unit(base, at)
    return units


def _base_unit(base: ET.Element, where: str) -> Unit:
    try:
        exponents = tuple(int(base.get(b, "0")) for b in BASE)
        factor, offset = float(base.get("factor", "1")), float(base.get("offset", "0"))
    except ValueError:
        raise BadInput(f"{where}: ssc:BaseUnit {dict(base.attrib)!r}: exponents must be "
                       "integers, factor and offset numbers") from None
    if not (math.isfinite(factor) and factor != 0.0 and math.isfinite(offset)
            and all(abs(e) <= 100 for e in exponents)):
        raise BadInput(f"{where}: ssc:BaseUnit factor {factor!r}, offset {offset!r}: must be "
                       "finite, the factor not 0")
    return Unit(exponents, factor, offset)


def fmu_units(definitions) -> dict[str, Unit]:
    """{name: Unit} of an FMU's ``UnitDefinitions`` (fmpy's ``Unit`` objects)."""
    units = {}
    for u in definitions:
        b = u.baseUnit
        units[u.name] = Unit(tuple(int(getattr(b, x)) for x in BASE), float(b.factor),
                             float(b.offset)) if b is not None else Unit((0,) * len(BASE))
    return units


def converted(value: float, given: str, target: str, known: Mapping[str, Unit],
              where: str) -> float:
    """``value`` [``given``] in the unit ``target`` (an FMU variable's), through SI;
    BadInput unless both are defined (``known``) and of the same dimension."""
    if given == target:
        return value
    missing = [u for u in (given, target) if u not in known]
    if missing:
        raise BadInput(f"{where}: unit {shown(missing[0])} is not defined (no ssc:Unit in the "
                       f".ssv or the .ssd, nor in the FMU's UnitDefinitions): cannot convert "
                       f"{shown(given)} to {shown(target)}")
    a, b = known[given], known[target]
    if a.exponents != b.exponents:
        raise BadInput(f"{where}: unit {shown(given)} ({a.dimension()}) does not convert to "
                       f"the FMU variable's {shown(target)} ({b.dimension()})")
    result = ((a.factor * value + a.offset) - b.offset) / b.factor
    if not math.isfinite(result):
        raise BadInput(f"{where}: {value!r} {given} is {result!r} {target}: not finite")
    return result


def same(given: str, target: str, known: Mapping[str, Unit]) -> bool:
    """Whether the units ``given`` and ``target`` are one: the same name, or both defined
    alike (exponents, factor and offset)."""
    return given == target or (given in known and target in known
                               and known[given] == known[target])
