"""Port tables: the one place where a component's variables are named, typed and given units.

The FMU facades (``fmus/``), the in-process slaves of the orchestrator and the docs are all
generated from a component's ``PORTS`` tuple, so a name or a unit is written once.
"""
from __future__ import annotations

import abc
import copy
import dataclasses
import functools
import math
import reprlib
from dataclasses import dataclass
from typing import Any, ClassVar, Iterable, Mapping, NamedTuple

import numpy as np

CAUSALITIES = ("parameter", "input", "output")
TYPES = {"Real": float, "Integer": int, "String": str}


@dataclass(frozen=True)
class Range:
    """The admissible interval of a number, each end open or closed (infinite: unbounded)."""

    low: float = -math.inf
    high: float = math.inf
    low_open: bool = False
    high_open: bool = False

    def complaint(self, value: float) -> str | None:
        """Why ``value`` is outside, or None."""
        above = value > self.low if self.low_open else value >= self.low
        below = value < self.high if self.high_open else value <= self.high
        return None if above and below else f"must be {self}"

    def __str__(self) -> str:
        low, high = _bound(self.low), _bound(self.high)
        if self.high == math.inf:
            return f"{'>' if self.low_open else '>='} {low}"
        if self.low == -math.inf:
            return f"{'<' if self.high_open else '<='} {high}"
        return (f"in {'(' if self.low_open else '['}{low}, {high}"
                f"{')' if self.high_open else ']'}")


# the attitude's answer to a torque, ∂θ̈/∂τ [rad s⁻² / (N m)], and its SI base-unit exponents:
# the interface of the strongly coupled scheme (the Attitude gives it, the Structure takes it)
RESPONSE_UNIT = "rad/(s2 N m)"
RESPONSE_UNITS = {RESPONSE_UNIT: {"rad": 1, "kg": -1, "m": -2}}
def _bound(x: float) -> str:
    """``x`` as ``:g`` writes it, or in full when that would round it (2147483647)."""
    text = f"{x:g}"
    if float(text) == x:
        return text
    return str(int(x)) if float(x).is_integer() else repr(x)


POSITIVE = Range(0.0, low_open=True)
NONNEGATIVE = Range(0.0)
AT_LEAST_ONE = Range(1.0)
# Largest magnitude of any number a port takes [its SI unit]. 1e30 is beyond every quantity
# of these models (the largest, an inertia, is ~1e13 kg m2; the Sun's mass is 2e30 kg), and
# keeps the products of several that the models form (an inertia m L², an energy I ω²) finite
# in double precision (1.8e308): `panel_mass = 1e400` or `altitude = 1e200` ended in an
# OverflowError deep in the physics.
MAGNITUDE_LIMIT = 1e30
# An FMI 2 Integer is a 32-bit C int: a larger value would wrap (4294967311 arrived as 15).
INTEGER = Range(-2.0 ** 31, 2.0 ** 31 - 1)
# The longest sub-step of a component's integrator [s]: at least 1 ms, 1/4600 of the default
# panel's shortest natural period (4.6 s) and still 1/10 of that of the finest mesh the memory
# cap admits (the highest frequency grows as elements_per_subpanel²); shorter sub-steps add
# only work (5e-324 s asked for 10^324 of them).
SUBSTEP = Range(1e-3)
# Sub-steps of a component's integrator per communication step: the Attitude sub-steps to cut
# its Newmark error over an orbit (1 s against the 5 s step makes it 25 × smaller); past 1000
# sub-steps a step that error is at round-off and only the work grows.
MAX_SUBSTEPS_PER_STEP = 1000


@dataclass(frozen=True)
class Port:
    """One variable of a component.

    name: FMI structured name; causality: parameter | input | output;
    unit: SI symbol ("1" for dimensionless, "" for strings); start: default value;
    range: the values a number may take; choices: the values a string may take (any if
    empty). ``coerce`` checks both, so a rule is written once, beside the port.
    depends_on (outputs): the inputs whose values at initialisation the output depends on
    (None: every input) — the FMU's ModelStructure/InitialUnknowns.
    """

    name: str
    causality: str
    unit: str
    description: str
    start: Any
    type: str = "Real"
    range: Range | None = None
    choices: tuple[str, ...] = ()
    depends_on: tuple[str, ...] | None = None

    def __post_init__(self):
        if self.causality not in CAUSALITIES:
            raise ValueError(f"port {self.name!r}: causality {self.causality!r} not in {CAUSALITIES}")
        if self.type not in TYPES:
            raise ValueError(f"port {self.name!r}: type {self.type!r} not in {tuple(TYPES)}")

    @property
    def variability(self) -> str:
        """FMI 2 variability: parameters are fixed; Real signals continuous, others discrete."""
        if self.causality == "parameter":
            return "fixed"
        return "continuous" if self.type == "Real" else "discrete"

    def coerce(self, value: Any) -> Any:
        """Return ``value`` as this port's type, or raise ValueError naming the port and value
        (a wrong type, a number that is not finite or out of ``range``, a string not among
        ``choices``)."""
        if type(value) is float and self.type == "Real" and self.range is None \
                and -MAGNITUDE_LIMIT <= value <= MAGNITUDE_LIMIT:
            return value                     # the common case (inputs), checked first
        kind = TYPES[self.type]
        if kind is str:
            if not isinstance(value, str):
                raise ValueError(f"{self.name} = {value!r}: expected a string")
            if self.choices and value not in self.choices:
                raise ValueError(f"{self.name} = {value!r}: expected one of "
                                 f"{', '.join(self.choices)}")
            return value
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f"{self.name} = {shown(value)}: expected a number [{self.unit}]")
        if not -MAGNITUDE_LIMIT <= value <= MAGNITUDE_LIMIT:     # NaN fails too
            raise ValueError(f"{self.name} = {shown(value)}: not a finite number within "
                             f"±{MAGNITUDE_LIMIT:g} [{self.unit}]")
        if kind is int:
            if float(value) != int(value):
                raise ValueError(f"{self.name} = {value!r}: expected an integer")
            value = int(value)
            complaint = INTEGER.complaint(value)
            if complaint:
                raise ValueError(f"{self.name} = {value!r}: {complaint} (an FMI 2 Integer)")
        else:
            value = float(value)
        complaint = None if self.range is None else self.range.complaint(value)
        if complaint:
            unit = f" {self.unit}" if self.unit not in ("", "1") else ""
            raise ValueError(f"{self.name} = {value!r}{unit}: {complaint}")
        return value


class Parameter(NamedTuple):
    """The unit, description and admissible values of one field of a component's parameter
    dataclass (a ``PARAMETERS`` table: its ports, FMU variables and scenario keys)."""

    unit: str
    description: str
    range: Range | None = None
    choices: tuple[str, ...] = ()


_KINDS = {float: "Real", int: "Integer", str: "String"}


def check_fields(params: Any, rules: dict[str, Parameter]) -> None:
    """ValueError naming the field and the value of the first field of the dataclass
    ``params`` that breaks its rule: a string not among its choices, a number not finite, not
    an integer where the default is one, or outside its range."""
    for f in dataclasses.fields(params):
        v, rule = getattr(params, f.name), rules[f.name]
        if rule.choices:
            if v not in rule.choices:
                raise ValueError(f"{f.name} = {v!r}: expected one of {rule.choices}")
            continue
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise ValueError(f"{f.name} = {v!r}: expected a finite number")
        if isinstance(f.default, int) and int(v) != v:
            raise ValueError(f"{f.name} = {v!r}: must be an integer {rule.range}")
        complaint = None if rule.range is None else rule.range.complaint(v)
        if complaint:
            raise ValueError(f"{f.name} = {v!r}: {complaint}")


def parameter_ports(params_class: type, rules: dict[str, Parameter]) -> list[Port]:
    """One parameter port per field of the dataclass ``params_class``, its default the start,
    its unit, description, range and choices from ``rules``."""
    defaults = params_class()
    out = []
    for f in dataclasses.fields(params_class):
        rule, value = rules[f.name], getattr(defaults, f.name)
        out.append(Port(f.name, "parameter", rule.unit, rule.description, value,
                        _KINDS[type(value)], rule.range, rule.choices))
    return out


def finite_floats(values) -> bool:
    """Whether every one of ``values`` is a finite float: the common case of inputs, checked
    at C speed before any port looks at them one by one."""
    return set(map(type, values)) <= {float} and all(map(math.isfinite, values))
_SHORT = reprlib.Repr()
_SHORT.maxstring = _SHORT.maxlong = _SHORT.maxother = 100
_SHORT.maxlist = _SHORT.maxtuple = _SHORT.maxdict = 8


def shown(value: Any, limit: int = 100) -> str:
    """``repr(value)`` cut to about ``limit`` characters: a message names a value, it does
    not echo a 50 MB one."""
    try:
        text = _SHORT.repr(value)
    except ValueError:                  # an int beyond Python's 4300-digit str conversion
        return f"<an integer of {value.bit_length()} bits>"
    return text if len(text) <= limit else f"{text[:limit - 3]}..."


def state_copy(value: Any) -> Any:
    """A deep copy of a component's state value: numbers, strings, arrays and the dicts,
    lists and tuples of them directly (a master saves and restores states every pass, and
    ``copy.deepcopy`` costs ~20 µs on a dict of 13 floats), anything else by
    ``copy.deepcopy``. References shared between values are not kept shared."""
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    if isinstance(value, np.ndarray):
        return value.copy()
    if isinstance(value, dict):
        return {k: state_copy(v) for k, v in value.items()}
    if type(value) in (list, tuple):
        return type(value)(state_copy(v) for v in value)
    return copy.deepcopy(value)


def pick(values: dict[str, Any], names: Iterable[str] | None) -> dict[str, Any]:
    """``values`` restricted to ``names`` (all of them if None)."""
    return values if names is None else {name: values[name] for name in names}


class PortedComponent(abc.ABC):
    """Base of the three components: parameters and inputs checked against ``PORTS``.

    Lifecycle: ``__init__(**parameters)`` → ``initialize(t0)`` → ``step(t, h)`` … ;
    ``outputs()`` is valid after ``initialize``. ``get_state`` / ``set_state`` copy the whole
    internal state (numpy arrays included), so a rollback repeats a step bit for bit.
    """

    PORTS: ClassVar[tuple[Port, ...]] = ()
    # the longest sub-step of the component's integrator [s]; None: it takes a step whole
    max_substep: float | None = None
    # the parameters some outputs are named by (the Structure's mesh: its fields' nodes);
    # PORTS is the table at their start values, the one an FMU of the component is built with,
    # and a component that names any also defines ``port_table(**their values)``
    port_parameters: ClassVar[tuple[str, ...]] = ()

    def __init__(self, **parameters: Any):
        self.parameters = self._checked("parameter", parameters, fill=True)
        self.inputs = {p.name: p.coerce(p.start) for p in self.ports("input")}
        self.time = 0.0

    @classmethod
    @functools.cache
    def ports(cls, causality: str | None = None) -> tuple[Port, ...]:
        """The ports of one causality (all if None), in table order."""
        return tuple(p for p in cls.PORTS if causality is None or p.causality == causality)

    @classmethod
    def ports_for(cls, parameters: Mapping[str, Any]) -> tuple[Port, ...]:
        """The port table of an instance with ``parameters``: ``PORTS`` unless one of the
        ``port_parameters`` differs from its start value (then the component's
        ``port_table`` of those)."""
        changed = {n: cls.port(n).coerce(parameters[n]) for n in cls.port_parameters
                   if n in parameters and cls.port(n).coerce(parameters[n]) != cls.port(n).start}
        return cls.port_table(**changed) if changed else cls.PORTS

    @classmethod
    def port(cls, name: str) -> Port:
        for p in cls.PORTS:
            if p.name == name:
                return p
        raise KeyError(f"{cls.__name__} has no port {name!r}")

    @classmethod
    @functools.cache
    def _known(cls, causality: str) -> dict[str, Port]:
        """{name: port} of one causality."""
        return {p.name: p for p in cls.ports(causality)}

    @classmethod
    @functools.cache
    def _ruled(cls, causality: str) -> frozenset[str]:
        """The ports of ``causality`` that a finite float does not satisfy by itself: those
        not Real, or with a range."""
        return frozenset(p.name for p in cls.ports(causality)
                         if p.type != "Real" or p.range is not None)

    @classmethod
    def _checked(cls, causality: str, values: dict, fill: bool) -> dict:
        known = cls._known(causality)
        unknown = sorted(values.keys() - known.keys())
        if unknown:
            raise ValueError(f"{cls.__name__}: unknown {causality} {unknown[0]!r} "
                             f"(known: {', '.join(sorted(known))})")
        if not fill and finite_floats(values.values()):
            out = dict(values)           # finite floats: only the ruled ports to check
            for n in cls._ruled(causality).intersection(values):
                out[n] = known[n].coerce(values[n])
            return out
        out = {n: known[n].coerce(v) for n, v in values.items()}
        if fill:
            for n, p in known.items():
                out.setdefault(n, p.coerce(p.start))
        return out

    def set_inputs(self, **values: Any) -> None:
        """Set input ports; a non-finite or unknown input raises ValueError naming it."""
        self.inputs.update(self._checked("input", values, fill=False))

    @abc.abstractmethod
    def outputs(self, names: Iterable[str] | None = None) -> dict[str, Any]:
        """Current values of the output ports ``names`` (every one if None), valid from
        ``initialize`` on."""

    @abc.abstractmethod
    def initialize(self, t0: float = 0.0) -> None:
        """Build the model from the parameters and compute the outputs at ``t0`` [s]."""

    @abc.abstractmethod
    def step(self, t: float, h: float) -> None:
        """Advance from ``t`` to ``t + h`` [s] with the inputs held as set."""

    def get_state(self) -> dict:
        """A deep copy of everything that evolves (inputs, time and internal arrays)."""
        skip = self._static_attrs() | self._cache_attrs()
        return {k: state_copy(v) for k, v in vars(self).items() if k not in skip}

    def set_state(self, state: dict) -> None:
        vars(self).update({k: state_copy(v) for k, v in state.items()})

    def _static_attrs(self) -> set[str]:
        """Attributes that never change after construction (not copied by ``get_state``)."""
        return {"parameters"}

    def _cache_attrs(self) -> set[str]:
        """Caches derived from the state, keyed so that they miss after ``set_state`` (not
        copied by ``get_state`` either)."""
        return set()
