"""System structure: named slaves, the connections between their variables, their parameters.

A connection joins ``"slave.variable"`` endpoints; the slave name ends at the FIRST dot, so a
variable name may itself contain dots or brackets (``"structure.w[3]"``). ``System.check``
validates the whole structure before any slave is initialised or stepped.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Mapping

from components.ports import Port
from orchestrator.safety.errors import BadInput

if TYPE_CHECKING:
    from orchestrator.master.slaves import Slave


# units that mean "dimensionless or none": compatible only with each other
_DIMENSIONLESS = ("", "1")


class SystemStructureError(BadInput):
    """The system structure is invalid (unknown endpoint, causality, unit or duplicate source)."""


def split_endpoint(endpoint: str) -> tuple[str, str]:
    """``"slave.variable"`` → (slave, variable), split at the first dot.

    Raises
    ------
    SystemStructureError
        If there is no dot, or either side is empty.
    """
    slave, dot, variable = endpoint.partition(".")
    if not dot or not slave or not variable:
        raise SystemStructureError(f"endpoint {endpoint!r}: expected 'slave.variable'")
    return slave, variable


@dataclass(frozen=True)
class Connection:
    """The value of output ``source`` is transferred to input ``target`` ("slave.variable")."""

    source: str
    target: str

    @property
    def source_slave(self) -> str:
        return split_endpoint(self.source)[0]

    @property
    def source_variable(self) -> str:
        return split_endpoint(self.source)[1]

    @property
    def target_slave(self) -> str:
        return split_endpoint(self.target)[0]

    @property
    def target_variable(self) -> str:
        return split_endpoint(self.target)[1]


def units_match(a: str, b: str) -> bool:
    """Exactly equal units; "" and "1" (dimensionless) are compatible only with each other."""
    return a == b or (a in _DIMENSIONLESS and b in _DIMENSIONLESS)


class System:
    """Slaves, connections and per-slave parameters.

    Parameters
    ----------
    slaves : dict[str, Slave]
        {name: slave}; the dict order is the default order of initialisation.
    connections : list[Connection]
        Output → input transfers.
    parameters : dict[str, dict[str, Any]], optional
        {slave name: {parameter name: value}}, applied by ``apply_parameters``.
    """

    def __init__(self, slaves: dict[str, Slave], connections: list[Connection],
                 parameters: dict[str, dict[str, Any]] | None = None):
        self.slaves = dict(slaves)
        self.connections = list(connections)
        self.parameters = {name: dict(values) for name, values in (parameters or {}).items()}

    def port(self, endpoint: str) -> Port:
        """The Port of ``"slave.variable"``; SystemStructureError naming an unknown slave or
        variable."""
        return port_of({name: slave.ports() for name, slave in self.slaves.items()}, endpoint)

    def check(self) -> None:
        """Validate connections and parameters; raise SystemStructureError naming the first
        problem."""
        for name, slave in self.slaves.items():
            if slave.name != name:
                raise SystemStructureError(f"slave registered as {name!r} is named "
                                           f"{slave.name!r}")
        check_structure({name: slave.ports() for name, slave in self.slaves.items()},
                        self.connections, self.parameters)

    def apply_parameters(self) -> None:
        """Hand each slave its parameters (before initialisation)."""
        for slave, values in self.parameters.items():
            self.slaves[slave].set_parameters(values)

    def inputs_of(self, slave: str) -> list[Connection]:
        """The connections whose target is an input of ``slave``."""
        return [c for c in self.connections if c.target_slave == slave]


def port_of(ports: Mapping[str, Mapping[str, Port]], endpoint: str) -> Port:
    """The Port of ``"slave.variable"`` among ``ports`` ({slave: {variable: Port}});
    SystemStructureError naming an unknown slave or variable."""
    slave, variable = split_endpoint(endpoint)
    if slave not in ports:
        raise SystemStructureError(f"{endpoint!r}: unknown slave {slave!r} "
                                   f"(slaves: {', '.join(ports)})")
    if variable not in ports[slave]:
        raise SystemStructureError(f"{endpoint!r}: slave {slave!r} has no variable "
                                   f"{variable!r}")
    return ports[slave][variable]


def check_structure(ports: Mapping[str, Mapping[str, Port]], connections: list[Connection],
                    parameters: Mapping[str, Mapping[str, Any]] | None = None) -> None:
    """The connections and parameters of slaves with ``ports`` ({slave: {variable: Port}}),
    before anything is loaded or run: each end exists, an output feeds an input of the same
    unit and type, no input has two sources, each parameter is one; SystemStructureError
    naming the first problem."""
    sources: dict[str, str] = {}
    for c in connections:
        _check_connection(ports, c)
        if c.target in sources:
            raise SystemStructureError(f"input {c.target!r} has two sources: "
                                       f"{sources[c.target]!r} and {c.source!r}")
        sources[c.target] = c.source
    for slave, values in (parameters or {}).items():
        for variable in values:
            endpoint = f"{slave}.{variable}"
            if port_of(ports, endpoint).causality != "parameter":
                raise SystemStructureError(f"{endpoint!r} is not a parameter")


def _check_connection(ports: Mapping[str, Mapping[str, Port]], c: Connection) -> None:
    source, target = port_of(ports, c.source), port_of(ports, c.target)
    if source.causality != "output":
        raise SystemStructureError(f"connection source {c.source!r} is not an output "
                                   f"(causality {source.causality!r})")
    if target.causality != "input":
        raise SystemStructureError(f"connection target {c.target!r} is not an input "
                                   f"(causality {target.causality!r})")
    if not units_match(source.unit, target.unit):
        raise SystemStructureError(f"unit mismatch: {c.source!r} [{source.unit}] → "
                                   f"{c.target!r} [{target.unit}]")
    if source.type != target.type:
        raise SystemStructureError(f"type mismatch: {c.source!r} ({source.type}) → "
                                   f"{c.target!r} ({target.type})")
