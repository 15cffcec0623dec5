"""Generic pythonfmu facade: one ``Fmi2Slave`` around any ``PortedComponent``.

The FMU variables are generated from the component's ``PORTS`` table, so the FMU holds no
physics and no variable list of its own. Lifecycle, as FMI 2 co-simulation sees it (the
state machine is ``fmus.phases``; a call out of it is an error):

- before ``exitInitializationMode`` the importer sets parameters and inputs (stored);
- a get in initialization mode answers outputs that reflect the parameters and inputs set so
  far, as FMI 2 requires (libcosim reads them there to propagate initial values): the
  component is constructed, given the inputs and ``initialize(t0)``-ed on the first such get
  and again only when a parameter or input changed since (a Structure construction costs
  0.2–0.5 s). A construction that fails there is silent: the outputs keep their start values;
- ``exitInitializationMode`` keeps the component built from the current values, or constructs
  it. Parameters that the component rejects are an error. Inputs it rejects (a master that
  sets every input to 0 before initialisation: ``orbit_rate = 0``) are a warning: the
  construction is repeated at the first ``doStep`` with the inputs set for that step. So is
  it when an input of ``initial_inputs`` (those the initial state is built from) changed
  between ``exitInitializationMode`` and the first ``doStep``: a master of another tool that
  zeroed the orbit rate before initialisation still starts from the right state;
- ``doStep`` checks its communication point and step size (finite, from the start time on,
  at most 1000 of the model's sub-steps: ``fmus.phases.check_step``), hands the model the
  inputs set since the last step and calls ``step(t, h)``; a
  get after it computes the outputs it asks for (``outputs(names)``), once per step. Inputs
  set at a communication point act over the next step only (no direct feedthrough).

No exception leaves a callback: pythonfmu 0.7's C wrapper turns one into ``fmi2Fatal`` and
releases the Python instance, which later crashes the host. That includes the
KeyboardInterrupt a Python host's Ctrl-C handler raises inside our code (``access.CAUGHT``):
the call is logged as interrupted and returns fmi2Error, and a model whose construction was
interrupted is built again at the next call that needs it. Every failure is logged with
status error and its message instead, and our binary (``fmus/shim.c``) returns fmi2Error for
a call that logged one; a failed ``doStep`` leaves the instance in the ``error`` state, from
which ``fmi2SetFMUstate`` (a rollback) or ``fmi2Reset`` lead out.
"""
from __future__ import annotations

import ctypes
import importlib
import logging
import pkgutil
import sys
import weakref
from typing import Any, ClassVar

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability
from pythonfmu.enums import Fmi2Status

import components
from components import kernel_cache
from components.ports import Port, PortedComponent
from fmus import fmu_state, phases, state_format
from fmus.access import CAUGHT, VARIABLE_TYPES, VariableAccess

def _import_all_components() -> None:
    """Import every module of ``components`` now, while this FMU's copy of it exists.

    pythonfmu FMUs share one ``sys.modules``: the first FMU's bundled ``components`` is the one
    every later FMU gets, and fmpy deletes that FMU's folder when it is freed, after which a
    module not yet imported could no longer be found.
    """
    for module in pkgutil.walk_packages(components.__path__, "components."):
        importlib.import_module(module.name)


_import_all_components()


class _KernelLog(logging.Handler):
    """The kernel cache's messages (compiling for this CPU, a cached kernel dropped) in the
    log of the instance whose call they came in: a warning as fmi2Warning, the rest as fmi2OK
    (seen with debug logging); outside a call, a warning on stderr. Not passed on to the
    host's own logging (its handlers would print each kernel compiled)."""

    def __init__(self):
        super().__init__(logging.INFO)
        self.slave = lambda: None

    def emit(self, record: logging.LogRecord) -> None:
        slave, message = self.slave(), record.getMessage()
        if slave is not None:
            slave.log(f"{slave.instance_name}: {message}", Fmi2Status.warning
                      if record.levelno >= logging.WARNING else Fmi2Status.ok)
        elif record.levelno >= logging.WARNING:
            print(f"ssps-cosim: {message}", file=sys.stderr, flush=True)


_KERNEL_LOG = _KernelLog()
kernel_cache.log.addHandler(_KERNEL_LOG)
kernel_cache.log.setLevel(logging.INFO)
kernel_cache.log.propagate = False


def offset_wrapper_decref(namespace: dict) -> None:
    """Add one reference to an FMU script's module namespace; call it at the script's top level.

    At every ``fmi2Instantiate`` pythonfmu 0.7's C wrapper (``findClass``) re-executes the
    script in its module's namespace and then ``Py_DECREF``s that namespace, a borrowed
    reference: after a few instances the module dict is freed and the host segfaults (a
    second instance of the same FMU, or garbage collection later). The re-execution runs this
    call, so each stray decref is offset (the first import adds one spare reference).
    """
    ctypes.pythonapi.Py_IncRef(ctypes.py_object(namespace))


class ComponentSlave(VariableAccess, Fmi2Slave):
    """FMU of the ``PortedComponent`` subclass named by the class attribute ``component``.

    A script defines ``class Name(ComponentSlave): component = SomeComponent``; the FMU's model
    name is the class name. ``state_records``: the dataclasses in the component's state (for
    serialisation); ``initial_inputs``: see the module docstring.
    """

    component: ClassVar[type[PortedComponent]]
    state_records: ClassVar[tuple[type, ...]] = ()
    initial_inputs: ClassVar[tuple[str, ...]] = ()

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.description = (self.component.__doc__ or "").strip().splitlines()[0]
        self.values: dict[str, Any] = {p.name: p.start for p in self.component.PORTS}
        self.model: PortedComponent | None = None
        self.phase = phases.INSTANTIATED
        self.start_time = 0.0
        self.init_error: Exception | None = None   # why the last construction failed
        self._parameters_rejected = False          # ... and whether by the parameters
        self._built_from: tuple | None = None      # what the last construction was built from
        self._digest: str | None = None            # parameters_sha256 of the built model
        self._first_step = True
        self._output_names = frozenset(p.name for p in self.component.ports("output"))
        self._settable = tuple(p.name for p in self.component.PORTS if p.causality != "output")
        self._checked_model = None                 # the model whose output names were checked
        self._fresh: set[str] | None = None        # outputs current since the last step
        #                                            (None: all of them)
        self._pending: dict[str, Any] = {}         # inputs set since the model last took them
        for port in self.component.PORTS:
            self.register_variable(self._variable(port))
        self._index_variables()

    def _variable(self, port: Port):
        """The pythonfmu variable of one port, reading and writing ``self.values``."""
        name = port.name
        return VARIABLE_TYPES[port.type](
            name,
            causality=getattr(Fmi2Causality, port.causality),
            variability=getattr(Fmi2Variability, port.variability),
            description=f"{port.description} [{port.unit}]" if port.unit else port.description,
            start=port.start if port.causality != "output" else None,
            getter=lambda: self.values[name],
            setter=None if port.causality == "output" else
            lambda value: self.values.__setitem__(name, value),
        )

    def _values_of(self, causality: str) -> dict[str, Any]:
        return {p.name: self.values[p.name] for p in self.component.ports(causality)}

    def _fail(self, call: str, error: BaseException) -> None:
        if isinstance(error, KeyboardInterrupt):
            self.log(f"{self.instance_name}: {call} interrupted (the host's Ctrl-C or SIGTERM)",
                     Fmi2Status.error)
            return
        self.log(f"{self.instance_name}: {call} failed: {error}", Fmi2Status.error)

    # ------------------------------------------------------------ outputs

    def _cache_outputs(self) -> None:
        outputs = self.model.outputs()
        if self._checked_model is not self.model:     # the names depend on the parameters only
            if outputs.keys() != self._output_names:
                missing = sorted(self._output_names ^ set(outputs))
                raise RuntimeError(f"outputs do not match the FMU's port table (e.g. "
                                   f"{missing[0]!r}): build the FMU for these parameters")
            self._checked_model = self.model
        self.values.update(outputs)
        self._fresh = None

    def _refresh(self, names) -> None:
        """Compute the outputs among ``names`` that the model has not given since its last
        step. A failure is logged as an error and leaves the values as they were; with no
        model after a failed start (state ``error``) there are none: RuntimeError."""
        if self.model is None and self.phase == phases.ERROR:
            raise RuntimeError(f"{names[0]} has no value: the model could not start "
                               f"({self.init_error})")
        fresh = self._fresh
        if fresh is None or self.model is None:
            return
        _KERNEL_LOG.slave = weakref.ref(self)
        missing = [n for n in names if n not in fresh]
        if missing:
            try:
                self.values.update(self.model.outputs(missing))
            except CAUGHT as error:
                self._fail("outputs after doStep", error)
                return
            fresh.update(missing)

    # ------------------------------------------------------------ initialisation

    def setup_experiment(self, start_time: float, stop_time, tolerance) -> None:
        """Remember the start time ``t0`` [s] for ``initialize``."""
        try:
            phases.check("fmi2SetupExperiment", self.phase)
            self.start_time = float(start_time)
        except CAUGHT as error:
            self._fail("fmi2SetupExperiment", error)

    def enter_initialization_mode(self) -> None:
        """From now until ``exitInitializationMode`` a get computes the outputs (see the module)."""
        try:
            phases.check("fmi2EnterInitializationMode", self.phase)
            self.phase = phases.INITIALIZATION
        except CAUGHT as error:
            self._fail("fmi2EnterInitializationMode", error)

    def _build_key(self) -> tuple:
        """What a construction depends on: parameters, inputs and ``t0``."""
        return (self._values_of("parameter"), self._values_of("input"), self.start_time)

    def _construct(self) -> Exception | None:
        """Construct and initialise the component from the current values; the error or None.

        Records what it was built from. On failure the model is dropped, the outputs are reset
        to their start values and ``_parameters_rejected`` says whether the parameters alone
        were refused.
        """
        parameters = self._values_of("parameter")
        same_setup = (self.model is not None and self._built_from is not None
                      and self._built_from[0] == parameters
                      and self._built_from[2] == self.start_time)
        self._built_from = self._build_key()
        self._parameters_rejected = True
        _KERNEL_LOG.slave = weakref.ref(self)
        try:
            # only the inputs changed: initialise the same component again (it keeps what
            # does not depend on them, e.g. the Structure's equilibrium when only θ̈ changed)
            model = self.model if same_setup else self.component(**parameters)
            self._parameters_rejected = False
            self._pending.clear()
            model.set_inputs(**self._values_of("input"))
            model.initialize(self.start_time)
            self.model = model
            self._cache_outputs()
        except KeyboardInterrupt:
            self._built_from = None             # built again when next needed
            raise
        except Exception as error:
            self.model, self.init_error, self._digest = None, error, None
            self.values.update({p.name: p.start for p in self.component.ports("output")})
            self._fresh = None
            return error
        self.init_error = None
        self._digest = fmu_state.parameters_sha256(self.component.__name__, parameters)
        return None

    def _changed_since_construction(self) -> bool:
        return self._built_from is None or self._built_from != self._build_key()

    def _outputs_current(self) -> None:
        """In initialization mode, reconstruct if a parameter or input changed (errors silent)."""
        if self.phase == phases.INITIALIZATION and self._changed_since_construction():
            self._construct()

    def exit_initialization_mode(self) -> None:
        """Keep or (re)construct the component so the outputs are valid at ``t0``."""
        try:
            phases.check("fmi2ExitInitializationMode", self.phase)
            if self._changed_since_construction():
                self._construct()
            self.phase = phases.STEP_COMPLETE
            if self.init_error is None:
                return
            if self._parameters_rejected:
                self.phase = phases.ERROR
                self._fail("fmi2ExitInitializationMode", self.init_error)
            else:
                self.log(f"{self.instance_name}: fmi2ExitInitializationMode: the inputs set so "
                         f"far cannot start the model ({self.init_error}); it starts at the "
                         f"first fmi2DoStep from the inputs set for that step",
                         Fmi2Status.warning)
        except CAUGHT as error:
            self._fail("fmi2ExitInitializationMode", error)

    def _restart_changed(self, current_time: float) -> None:
        """At the first step: construct again at t0 when the inputs could not start the model
        or an ``initial_inputs`` value changed since (module docstring)."""
        self._first_step = False
        if self.model is not None:
            built = self._built_from[1]
            changed = [n for n in self.initial_inputs if built[n] != self.values[n]]
            if not changed:
                return
            self.log(f"{self.instance_name}: {changed[0]} changed from {built[changed[0]]!r} "
                     f"to {self.values[changed[0]]!r} between initialisation and the first "
                     f"doStep: the initial state is rebuilt at t0 = {self.start_time!r} s")
        if self._construct() is not None:
            raise RuntimeError(f"the component could not be initialised at t = "
                               f"{current_time!r} s ({self.init_error})")

    def do_step(self, current_time: float, step_size: float) -> bool:
        """Advance the component from ``current_time`` by ``step_size`` [s]; False on failure
        (logged: the binary returns fmi2Error)."""
        _KERNEL_LOG.slave = weakref.ref(self)
        try:
            phases.check("fmi2DoStep", self.phase)
            phases.check_step(current_time, step_size, self.start_time)
            if self._first_step:
                self._restart_changed(current_time)
            phases.check_substeps(step_size, self.model.max_substep)
            if self._pending:
                self.model.set_inputs(**self._pending)
                self._pending.clear()
            self.model.step(current_time, step_size)
            self._fresh = set()
        except CAUGHT as error:
            if self.phase == phases.STEP_COMPLETE:
                self.phase = phases.ERROR
            self._fail(f"doStep at t = {current_time!r} s", error)
            return False
        return True

    def terminate(self) -> None:
        try:
            phases.check("fmi2Terminate", self.phase)
            self.phase = phases.TERMINATED
        except CAUGHT as error:
            self._fail("fmi2Terminate", error)

    # ------------------------------------------------------------ FMU state

    def _get_fmu_state(self) -> dict:
        """The whole state (``fmus.fmu_state``); outputs are recomputed after a restore."""
        try:
            return {"component": self.component.__name__, "parameters_sha256": self._digest,
                    "model": None if self.model is None else self.model.get_state(),
                    "values": {name: self.values[name] for name in self._settable},
                    "pending": dict(self._pending)}
        except CAUGHT as error:
            self._fail("fmi2GetFMUstate", error)
            return {"invalid": f"the state could not be saved: {error}"}

    def _set_fmu_state(self, state: dict) -> None:
        try:
            phases.check("fmi2SetFMUstate", self.phase)
            fmu_state.check(state, self.component.__name__, self._digest,
                            self._values_of("parameter"))
            self.model.set_state(state["model"])
            self.values.update(state["values"])
            self._pending = dict(state["pending"])
            self._fresh = set()                          # outputs of the restored state
            if self.phase == phases.ERROR:
                self.phase = phases.STEP_COMPLETE
        except CAUGHT as error:
            self._fail("fmi2SetFMUstate", error)

    @staticmethod
    def _fmu_state_to_bytes(state: dict) -> bytes:
        try:
            return state_format.to_bytes(state)
        except CAUGHT as error:        # restores as a state that says why it cannot
            return state_format.to_bytes({"invalid": f"the state was not serialisable: {error}"})

    @classmethod
    def _fmu_state_from_bytes(cls, data: bytes) -> dict:
        try:
            return state_format.from_bytes(data, cls.state_records)
        except CAUGHT as error:
            return {"invalid": f"fmi2DeSerializeFMUstate: {error}"}
