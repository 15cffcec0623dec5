"""System structure: named slaves, the connections between their variables, their parameters.

A connection joins ``"slave.variable"`` endpoints; the slave name ends at the FIRST dot, so a
variable name may itself contain dots or brackets (``"structure.w[3]"``). ``System.check``
validates the whole structure before any slave is initialised or stepped.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from components.ports import Port

if TYPE_CHECKING:
    from orchestrator.master.slaves import Slave


# units that mean "dimensionless or none": compatible only with each other
_DIMENSIONLESS = ("", "1")


class SystemStructureError(ValueError):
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
        """The Port of ``"slave.variable"``; SystemStructureError naming an unknown slave or variable."""
        slave, variable = split_endpoint(endpoint)
        if slave not in self.slaves:
            raise SystemStructureError(f"{endpoint!r}: unknown slave {slave!r} "
                              f"(slaves: {', '.join(self.slaves)})")
        ports = self.slaves[slave].ports()
        if variable not in ports:
            raise SystemStructureError(f"{endpoint!r}: slave {slave!r} has no variable {variable!r}")
        return ports[variable]

    def check(self) -> None:
        """Validate connections and parameters; raise SystemStructureError naming the first problem."""
        for name, slave in self.slaves.items():
            if slave.name != name:
                raise SystemStructureError(f"slave registered as {name!r} is named {slave.name!r}")
        sources: dict[str, str] = {}
        for c in self.connections:
            self._check_connection(c)
            if c.target in sources:
                raise SystemStructureError(f"input {c.target!r} has two sources: "
                                  f"{sources[c.target]!r} and {c.source!r}")
            sources[c.target] = c.source
        for slave, values in self.parameters.items():
            for variable in values:
                endpoint = f"{slave}.{variable}"
                if self.port(endpoint).causality != "parameter":
                    raise SystemStructureError(f"{endpoint!r} is not a parameter")

    def _check_connection(self, c: Connection) -> None:
        source, target = self.port(c.source), self.port(c.target)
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

    def apply_parameters(self) -> None:
        """Hand each slave its parameters (before initialisation)."""
        for slave, values in self.parameters.items():
            self.slaves[slave].set_parameters(values)

    def inputs_of(self, slave: str) -> list[Connection]:
        """The connections whose target is an input of ``slave``."""
        return [c for c in self.connections if c.target_slave == slave]
