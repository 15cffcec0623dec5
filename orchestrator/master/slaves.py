"""Slaves: one interface over an FMU (``fmu_slave.FMUSlave``, through fmpy) and over an
in-process ``PortedComponent`` (``InProcessSlave``).

Lifecycle of every slave, as the master drives it::

    set_parameters(values) → set_inputs(values)* → initialize(t0) → { set_inputs → do_step }*
    → terminate()

``get_outputs`` is valid from ``initialize`` on. Inputs set before ``initialize`` are applied at
initialisation (the FMU receives them in initialization mode). ``save_state`` /
``restore_state`` / ``free_state`` exist when ``can_rollback`` is true. Any failure of the
model raises ``SlaveError`` carrying the slave's name, the time and the model's messages, so
the two kinds of slave fail in the same way.
"""
from __future__ import annotations

import abc
import itertools
from types import MappingProxyType
from typing import Any, Iterable, Mapping

from components.ports import Port, PortedComponent


class SlaveError(RuntimeError):
    """A slave failed: ``slave`` (name), ``time`` [s] (None before initialisation), ``message``."""

    def __init__(self, slave: str, time: float | None, message: str):
        self.slave, self.time, self.message = slave, time, message
        where = "before initialisation" if time is None else f"at t = {time!r} s"
        super().__init__(f"slave {slave!r} failed {where}: {message}")


class Slave(abc.ABC):
    """A simulation unit addressed by variable name; see the module docstring for the lifecycle."""

    def __init__(self, name: str):
        self.name = name

    @abc.abstractmethod
    def ports(self) -> Mapping[str, Port]:
        """{variable name: Port} of every parameter, input and output (causality, unit, type),
        read-only."""

    @abc.abstractmethod
    def set_parameters(self, values: dict[str, Any]) -> None:
        """Set parameters (before ``initialize``); an unknown name raises SlaveError."""

    def initialize(self, t0: float) -> None:
        """Build the model at the start time ``t0`` [s]; afterwards every output is valid."""
        self.enter_initialization(t0)
        self.exit_initialization()

    @abc.abstractmethod
    def enter_initialization(self, t0: float) -> None:
        """Start initialisation at ``t0`` [s]: from now on outputs follow the inputs set."""

    @abc.abstractmethod
    def exit_initialization(self) -> None:
        """End initialisation: the outputs at t0 are final and stepping may start."""

    @abc.abstractmethod
    def set_inputs(self, values: dict[str, Any]) -> None:
        """Set input values (held over the next ``do_step``)."""

    @abc.abstractmethod
    def get_outputs(self, names: Iterable[str] | None = None) -> dict[str, Any]:
        """{name: value} of the listed outputs (all outputs if ``names`` is None)."""

    @abc.abstractmethod
    def do_step(self, t: float, h: float) -> None:
        """Advance from ``t`` to ``t + h`` [s] with the inputs as set."""

    @property
    @abc.abstractmethod
    def can_rollback(self) -> bool:
        """True if ``save_state`` / ``restore_state`` / ``free_state`` are available."""

    @abc.abstractmethod
    def save_state(self) -> Any:
        """An opaque token of the complete current state."""

    @abc.abstractmethod
    def restore_state(self, token: Any) -> None:
        """Return to the state saved as ``token`` (the token stays valid)."""

    @abc.abstractmethod
    def free_state(self, token: Any) -> None:
        """Release the state saved as ``token``."""

    @abc.abstractmethod
    def terminate(self) -> None:
        """End the simulation and release the model."""

    def _unknown(self, names: Iterable[str], causality: str) -> None:
        """Raise SlaveError if any of ``names`` is not a port of this causality."""
        ports = self.ports()
        bad = sorted(n for n in names if n not in ports or ports[n].causality != causality)
        if bad:
            raise SlaveError(self.name, None, f"no {causality} named {bad[0]!r}")


class InProcessSlave(Slave):
    """A ``PortedComponent`` subclass driven directly, constructed at ``initialize``.

    Parameters
    ----------
    component_class : type[PortedComponent]
        The component; its port table for ``parameters`` is the slave's (``ports_for``: the
        Structure's fields are named by its mesh's nodes).
    name : str
        Instance name of the slave in the system.
    parameters : mapping, optional
        The parameters it will be given, as far as its port table depends on them.
    """

    def __init__(self, component_class: type[PortedComponent], name: str,
                 parameters: Mapping[str, Any] | None = None):
        super().__init__(name)
        self.component_class = component_class
        self._ports = {p.name: p for p in component_class.ports_for(parameters or {})}
        self._parameters: dict[str, Any] = {}
        self._pending_inputs: dict[str, Any] = {}
        self.model: PortedComponent | None = None
        self._initializing = False
        self._states: dict[int, dict] = {}
        self._tokens = itertools.count()

    def ports(self) -> Mapping[str, Port]:
        return MappingProxyType(self._ports)

    def set_parameters(self, values: dict[str, Any]) -> None:
        self._unknown(values, "parameter")
        self._parameters.update(values)

    def _guarded(self, time: float | None, call, *args):
        """Run a component call; its ValueError/RuntimeError becomes a SlaveError at ``time``."""
        try:
            return call(*args)
        except (ValueError, RuntimeError) as error:
            raise SlaveError(self.name, time, str(error)) from error

    def enter_initialization(self, t0: float) -> None:
        def build():
            model = self.component_class(**self._parameters)
            model.set_inputs(**self._pending_inputs)
            model.initialize(t0)
            return model
        self.model = self._guarded(t0, build)
        self._initializing = True

    def exit_initialization(self) -> None:
        self._initializing = False

    def set_inputs(self, values: dict[str, Any]) -> None:
        if self.model is None:
            self._unknown(values, "input")
            self._pending_inputs.update(values)
            return
        self._guarded(self.model.time, lambda: self.model.set_inputs(**values))
        if self._initializing:          # outputs at t0 follow the inputs
            self._guarded(self.model.time, self.model.initialize, self.model.time)

    def get_outputs(self, names: Iterable[str] | None = None) -> dict[str, Any]:
        outputs = self.model.outputs()
        return outputs if names is None else {n: outputs[n] for n in names}

    def do_step(self, t: float, h: float) -> None:
        self._guarded(t, self.model.step, t, h)

    @property
    def can_rollback(self) -> bool:
        return True

    def save_state(self) -> int:
        token = next(self._tokens)
        self._states[token] = self.model.get_state()
        return token

    def restore_state(self, token: int) -> None:
        self.model.set_state(self._states[token])

    def free_state(self, token: int) -> None:
        del self._states[token]

    def terminate(self) -> None:
        self.model = None
        self._states.clear()


