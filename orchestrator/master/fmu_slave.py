"""An FMI 2 co-simulation FMU as a slave (``slaves.Slave``), driven through fmpy."""
from __future__ import annotations

import math
import os
import shutil
import tempfile
import weakref
from ctypes import byref
from pathlib import Path
from types import MappingProxyType
from typing import Any, Iterable, Mapping

from fmpy.fmi1 import FMICallException, calloc, free
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2Error, fmi2Integer,
                       fmi2OK, fmi2Real, fmi2True, fmi2ValueReference, fmi2Warning)
from fmpy.logging import addLoggerProxy

from components.ports import Port, Range, finite_floats
from orchestrator.master import fmu_description
from orchestrator.master.fmu_description import NotAnFMU
from orchestrator.master.slaves import Slave, SlaveError
from orchestrator.safety import archive
from orchestrator.safety.interrupts import stop_requested

_CAUSALITIES = ("parameter", "input", "output")
_TYPES = ("Real", "Integer", "String")
# (type, ctypes type, FMI function) of a get or set, by type; strings go through fmpy
_GETTERS = (("Real", fmi2Real, "fmi2GetReal"), ("Integer", fmi2Integer, "fmi2GetInteger"),
            ("String", None, None))
_SETTERS = (("Real", fmi2Real, "fmi2SetReal"), ("Integer", fmi2Integer, "fmi2SetInteger"),
            ("String", None, None))



class FMUSlave(Slave):
    """An FMI 2 co-simulation FMU driven through fmpy's ``FMU2Slave``, addressed by name.

    Parameters
    ----------
    path : str or Path
        The ``.fmu`` file; it is extracted to a temporary folder removed at ``terminate``.
    name : str
        Instance name of the slave (also the FMU instance name).

    Notes
    -----
    Rollback is offered only if the model description declares ``canGetAndSetFMUstate``
    (pythonfmu answers ``getFMUstate`` even when it does not). The FMU's log messages are
    collected in ``log`` as (status, message); a failed call or a non-OK ``doStep`` raises
    SlaveError with the messages logged since the call began — or KeyboardInterrupt when
    Ctrl-C or SIGTERM came during the command (``interrupts.stop_requested``): a pythonfmu
    FMU runs in this interpreter, and the interrupt raised inside its code comes back as an
    FMI error.
    """

    def __init__(self, path: str | Path, name: str):
        super().__init__(name)
        self.path = Path(path)
        if not self.path.is_file():
            raise SlaveError(name, None, f"no FMU file {str(self.path)!r}")
        self.fmu = None
        self.log: list[tuple[int, str]] = []
        self._initialized = False
        self._time: float | None = None
        self._unzipped = tempfile.mkdtemp(prefix="ssps_fmu_")
        try:
            self._load(name)
        except BaseException:
            self.terminate()            # the folder, and the instance if there is one
            raise

    def _load(self, name: str) -> None:
        """Extract the FMU within ``archive.FMU_LIMITS`` (ArchiveError: bad input), read its
        model description from the extracted folder and instantiate it."""
        archive.extract(self.path, Path(self._unzipped), archive.FMU_LIMITS)
        md = fmu_description.read(self.path, Path(self._unzipped))
        self._variables = {v.name: v for v in md.modelVariables
                           if v.causality in _CAUSALITIES and v.type in _TYPES}
        self._ports = {n: _port_of(v) for n, v in self._variables.items()}
        self.unit_definitions = tuple(md.unitDefinitions)     # fmpy's Unit objects
        self.model_name = md.modelName
        self._can_rollback = bool(md.coSimulation.canGetAndSetFMUstate)
        here = os.getcwd()
        try:
            fmu = FMU2Slave(guid=md.guid, unzipDirectory=self._unzipped,
                            modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        except Exception as exc:          # fmpy: "Failed to load shared library …: reason"
            reason = str(exc).rpartition(": ")[2] or str(exc)
            raise NotAnFMU(f"member {fmu_description.binary_member(md)} cannot be loaded "
                           f"({reason})") from None
        finally:
            # fmpy changes into the binary's folder to load it and, when that fails, does not
            # change back: the process stayed in the extraction folder removed next
            os.chdir(here)
        self._callbacks = fmi2CallbackFunctions()
        self._callbacks.logger = fmi2CallbackLoggerTYPE(self._log_message)
        self._callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self._callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(byref(self._callbacks))
        self._parameters: dict[str, Any] = {}
        self._pending_inputs: dict[str, Any] = {}
        self._plans: dict[tuple[str, ...], list] = {}
        self._write_plans: dict[tuple[str, ...], list] = {}
        self._plain_sets: dict[tuple[str, ...], bool] = {}
        self._checked_inputs: set[tuple[str, ...]] = set()
        _INSTANCES[name] = self
        self._call(fmu.instantiate, loggingOn=True, callbacks=self._callbacks)
        self.fmu = fmu                  # instantiated: terminate frees it

    def _log_message(self, environment, instance_name, status, category, message) -> None:
        # pythonfmu FMUs share one interpreter and may call the logger registered by another
        # instance (seen: the Attitude's error arrived at the Structure's callback), so route
        # by the instance name the message carries
        name = instance_name.decode(errors="replace") if instance_name else self.name
        target = _INSTANCES.get(name, self)
        target.log.append((status, message.decode(errors="replace")))

    def _call(self, function, *args, **kwargs):
        """Call an FMI function; a failure status or a logged error raises SlaveError."""
        first = len(self.log)
        try:
            result = function(*args, **kwargs)
        except FMICallException as error:
            if stop_requested():        # the FMU's code took our KeyboardInterrupt
                raise KeyboardInterrupt from error
            raise SlaveError(self.name, self._time, self._messages(first, str(error))) from error
        self._status(fmi2OK, function.__name__, first)       # fmpy raised for a bad status
        return result

    def _messages(self, first: int, fallback: str) -> str:
        lines = [message for _, message in self.log[first:]]
        return "; ".join(lines) if lines else fallback

    def ports(self) -> Mapping[str, Port]:
        return MappingProxyType(self._ports)

    def set_parameters(self, values: dict[str, Any]) -> None:
        self._unknown(values, "parameter")
        self._parameters.update(values)

    def _set(self, values: dict[str, Any]) -> None:
        """Set variables by value reference, one fmi2Set call per type (``_plan``); a value
        the port rejects raises ValueError."""
        for chosen, write in self._plan(self._write_plans, tuple(values), _SETTERS,
                                        self._writer):
            given = [values[name] for name in chosen]
            if not (self._plain(chosen) and finite_floats(given)):
                given = [self._ports[name].coerce(value) for name, value in zip(chosen, given)]
            write(given)

    def _plain(self, names: list[str]) -> bool:
        """Whether the variables ``names`` are all Reals without a range (their values need
        only be finite floats)."""
        key = tuple(names)
        plain = self._plain_sets.get(key)
        if plain is None:
            plain = self._plain_sets[key] = all(
                self._ports[n].type == "Real" and self._ports[n].range is None for n in names)
        return plain

    def _writer(self, refs: list[int], c_type, name: str | None):
        if name is None:
            return lambda values: self._call(self.fmu.setString, refs, list(values))
        vr = (fmi2ValueReference * len(refs))(*refs)
        value = (c_type * len(refs))()
        function = self._raw(name)

        def write(values: list) -> None:
            value[:] = values
            first = len(self.log)
            self._status(function(self.fmu.component, vr, len(refs), value), name, first)
        return write

    def _raw(self, name: str):
        """The FMU's C function ``name`` as fmpy binds it with ctypes, without fmpy's
        per-call wrapper: the hot paths (get, set, doStep) check the status in ``_status``."""
        return getattr(self.fmu.dll, name)

    def _status(self, status: int, function: str, first: int) -> None:
        """SlaveError for a status above warning, or an error logged since ``first`` (the
        log's length before the call), with the messages logged since."""
        if status > fmi2Warning or (len(self.log) > first
                                    and any(s >= fmi2Error for s, _ in self.log[first:])):
            if stop_requested():        # Ctrl-C or SIGTERM inside the FMU's code: the stop
                raise KeyboardInterrupt
            raise SlaveError(self.name, self._time,
                             self._messages(first, f"{function} returned status {status}"))

    def enter_initialization(self, t0: float) -> None:
        self._time = float(t0)
        self._call(self.fmu.setupExperiment, startTime=self._time)
        self._call(self.fmu.enterInitializationMode)
        self._guard_values(lambda: self._set({**self._parameters, **self._pending_inputs}))
        self._initialized = True

    def exit_initialization(self) -> None:
        self._call(self.fmu.exitInitializationMode)

    def _guard_values(self, call) -> None:
        """A value the port table rejects (wrong type, not finite) becomes a SlaveError."""
        try:
            call()
        except ValueError as error:
            raise SlaveError(self.name, self._time, str(error)) from error

    def set_inputs(self, values: dict[str, Any]) -> None:
        names = tuple(values)
        if names not in self._checked_inputs:     # a master sets the same names every step
            self._unknown(values, "input")
            self._checked_inputs.add(names)
        if self._initialized:
            self._guard_values(lambda: self._set(values))
        else:
            self._pending_inputs.update(values)

    def get_outputs(self, names: Iterable[str] | None = None) -> dict[str, Any]:
        names = tuple(n for n, p in self._ports.items() if p.causality == "output") \
            if names is None else tuple(names)
        out: dict[str, Any] = {}
        for chosen, read in self._plan(self._plans, names, _GETTERS, self._reader):
            out.update(zip(chosen, read()))         # each read checks its status
        return out

    def _plan(self, cache: dict, names: tuple[str, ...], calls, make) -> list:
        """(names, call) per variable type of ``names``, made once per tuple of names (the
        master reads and writes the same ones at every communication point): ``make(refs,
        c_type, function)`` returns a call that moves all of one type in one fmi2Get/Set
        through arrays allocated here."""
        plan = cache.get(names)
        if plan is None:
            plan = []
            for kind, c_type, function in calls:
                chosen = [n for n in names if self._variables[n].type == kind]
                if chosen:
                    refs = [self._variables[n].valueReference for n in chosen]
                    plan.append((chosen, make(refs, c_type, function)))
            cache[names] = plan
        return plan

    def _reader(self, refs: list[int], c_type, get: str | None):
        if get is None:                                  # strings: fmpy decodes nothing
            return lambda: [v.decode() for v in self._call(self.fmu.getString, refs)]
        vr = (fmi2ValueReference * len(refs))(*refs)
        value = (c_type * len(refs))()
        function = self._raw(get)

        def read() -> list:
            first = len(self.log)
            self._status(function(self.fmu.component, vr, len(refs), value), get, first)
            return value[:]
        read.__name__ = get
        return read

    def do_step(self, t: float, h: float) -> None:
        self._time = float(t)
        first = len(self.log)
        self._status(self._raw("fmi2DoStep")(self.fmu.component, self._time, float(h),
                                              fmi2True), "fmi2DoStep", first)

    @property
    def can_rollback(self) -> bool:
        return self._can_rollback

    def save_state(self) -> Any:
        self._require_rollback()
        return self._call(self.fmu.getFMUstate)

    def restore_state(self, token: Any) -> None:
        self._require_rollback()
        self._call(self.fmu.setFMUstate, token)

    def free_state(self, token: Any) -> None:
        self._require_rollback()
        self._call(self.fmu.freeFMUstate, token)

    def _require_rollback(self) -> None:
        if not self._can_rollback:
            raise SlaveError(self.name, self._time,
                             "the FMU does not declare canGetAndSetFMUstate: no rollback")

    def terminate(self) -> None:
        """Terminate and free the instance, once (a second call does nothing: freeing an
        instance twice aborts the host), and remove the extracted folder."""
        fmu, self.fmu = self.fmu, None
        try:
            if fmu is not None and self._initialized:
                self._call(fmu.terminate)
        except KeyboardInterrupt:
            if not stop_requested():
                raise
            # stopping already: an FMU stopped in its initialisation cannot terminate
        finally:
            if fmu is not None:
                fmu.freeInstance()
            shutil.rmtree(self._unzipped, ignore_errors=True)


_INSTANCES: "weakref.WeakValueDictionary[str, FMUSlave]" = weakref.WeakValueDictionary()


def _port_of(variable) -> Port:
    """The Port of one fmpy ScalarVariable; a variable without a unit gets the empty unit, a
    parameter with ``min`` or ``max`` that (closed) range, so that a value set on it beyond
    them is bad input before the FMU sees it."""
    rule = None
    if variable.causality == "parameter" and (variable.min is not None
                                             or variable.max is not None):
        rule = Range(-math.inf if variable.min is None else float(variable.min),
                     math.inf if variable.max is None else float(variable.max))
    return Port(variable.name, variable.causality, variable.unit or "",
                variable.description or "", _start_of(variable), variable.type, rule)


def _start_of(variable) -> Any:
    """The start value of a variable as its Python type (None for outputs without one)."""
    if variable.start is None:
        return None
    return {"Real": float, "Integer": int, "String": str}[variable.type](variable.start)


def model_ports(path: str | Path) -> dict[str, Port]:
    """The ports of the FMU file ``path`` as its modelDescription.xml declares them (only the
    XML is read: nothing is extracted or instantiated)."""
    md = fmu_description.read(Path(path))
    return {v.name: _port_of(v) for v in md.modelVariables
            if v.causality in _CAUSALITIES and v.type in _TYPES}
