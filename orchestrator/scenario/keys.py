"""Scenario keys: a dotted name's type, unit, rule and default, and the keys made from a
component's parameter ports (so that a unit or a range is written once, beside the port);
the checks every value of a type gets (``type_complaint``), and the rules between keys that
bound a run's work (sub-steps per step)."""
from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any, Callable

from components.ports import (AT_LEAST_ONE, MAGNITUDE_LIMIT, MAX_SUBSTEPS_PER_STEP,
                              NONNEGATIVE, POSITIVE, SUBSTEP, Port, Range)
from orchestrator.safety.caps import MAX_SWEEP_POINTS, MAX_TEXT_CHARS

Rule = Callable[[Any], "str | None"]
_KINDS = {"Real": float, "Integer": int, "String": str}


def in_range(interval: Range) -> Rule:
    """The rule of a number in ``interval``."""
    return interval.complaint


positive, nonnegative, at_least_one, substep = (in_range(r) for r in (
    POSITIVE, NONNEGATIVE, AT_LEAST_ONE, SUBSTEP))
INT64 = Range(-2 ** 63, 2 ** 63 - 1)   # the integers numpy holds (counts, indices)


def substep_complaint(substep: float, step: float) -> str | None:
    """Why a longest sub-step ``substep`` [s] is too short for the communication ``step``
    [s], or None."""
    if substep * MAX_SUBSTEPS_PER_STEP >= step:
        return None
    return (f"shorter than simulation.step = {step!r} s / {MAX_SUBSTEPS_PER_STEP} "
            f"(more sub-steps per step add only work)")


def at_most_chars(limit: int) -> Rule:
    """The rule of a text of at most ``limit`` characters."""
    return lambda v: None if len(v) <= limit else f"longer than {limit} characters"


def folder_name(v: str) -> str | None:
    ok = re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9._-]*", v)
    return None if ok else "must be a folder name (letters, digits, . _ -)"


@dataclass(frozen=True)
class Key:
    """One scenario key.

    type: float | int | str | list | dict; unit: SI symbol ("1" dimensionless, "" text);
    rule: returns a complaint or None; param: the component parameter it sets (the
    Structure's keys: the ``StructureParams`` field); default: used when the key is absent.
    """

    type: type
    unit: str
    doc: str
    rule: Rule | None = None
    choices: tuple[str, ...] = ()
    param: str | None = None
    default: Any = None


def port_key(port: Port, doc: str | None = None, default: Any = None) -> Key:
    """The key that sets the parameter ``port``: its type, unit, range, choices and (unless
    given) its start value as the default."""
    return Key(_KINDS[port.type], port.unit, doc or port.description,
               None if port.range is None else in_range(port.range), port.choices,
               param=port.name, default=port.start if default is None else default)


def type_complaint(kind: type, unit: str, value: Any) -> str | None:
    """Why ``value`` is not a ``kind`` (float, int, str, list or dict) a scenario may hold,
    or None: a number is finite and within ±``MAGNITUDE_LIMIT`` (an integer of 400 digits is
    no float), an integer within int64, a text at most ``MAX_TEXT_CHARS`` long, an array or
    a table non-empty and an array at most ``MAX_SWEEP_POINTS`` long."""
    unit = f" [{unit}]" if unit else ""
    if kind in (float, int) and (isinstance(value, bool) or not isinstance(value, (int, float))):
        return f"expected a number{unit}" if kind is float else "expected an integer"
    if kind is float:
        return None if -MAGNITUDE_LIMIT <= value <= MAGNITUDE_LIMIT else \
            f"expected a finite number within ±{MAGNITUDE_LIMIT:g}{unit}"
    if kind is int:
        if not isinstance(value, int):
            return "expected an integer"
        return INT64.complaint(value) and f"expected an integer {INT64}"
    if kind is list:
        if not (isinstance(value, list) and value):
            return "expected a non-empty array"
        return None if len(value) <= MAX_SWEEP_POINTS else \
            f"an array of {len(value):,} values, more than {MAX_SWEEP_POINTS:,}"
    if kind is dict:
        return None if isinstance(value, dict) and value else "expected a non-empty table"
    if not isinstance(value, str):
        return "expected a string"
    return None if len(value) <= MAX_TEXT_CHARS else \
        f"a text of {len(value):,} characters, longer than {MAX_TEXT_CHARS}"
