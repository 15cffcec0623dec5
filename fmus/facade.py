"""Generic pythonfmu facade: one ``Fmi2Slave`` around any ``PortedComponent``.

The FMU variables are generated from the component's ``PORTS`` table, so the FMU holds no
physics and no variable list of its own. Lifecycle, as FMI 2 co-simulation sees it:

- before ``exitInitializationMode`` the importer sets parameters and inputs (stored);
- a get (``getReal``/``getInteger``/``getString``) in initialization mode answers outputs that
  reflect the parameters and inputs set so far, as FMI 2 requires (libcosim reads them there to
  propagate initial values along its connections): the component is constructed, given the
  inputs and ``initialize(t0)``-ed on the first such get and again only when a parameter or
  input changed since the last construction (a Structure construction costs 0.2–0.5 s). A
  construction that fails there is silent: the outputs keep their start values;
- ``exitInitializationMode`` keeps the component built from the current values, or constructs
  it (as above) if none was or something changed since, so every output is valid at ``t0``
  [s], and logs the error of a failed construction;
- ``doStep`` hands the model the inputs set since the last step and calls ``step(t, h)``; a
  get after it computes the outputs it asks for (``outputs(names)``), once per step: a
  master reading 5 of the Structure's 486 outputs pays for those 5.

A ``ValueError`` or ``RuntimeError`` of the component (non-finite input, non-physical
parameter, …) is logged with status ``fmi2Error`` and its message, and no Python exception
ever leaves a callback: pythonfmu 0.7's C wrapper turns one into ``fmi2Fatal`` and releases
the Python instance (its references are released again in ``fmi2FreeInstance``). The
only failure status it offers is ``do_step`` returning ``False`` → ``fmi2Discard``. So a failed
``exitInitializationMode`` logs the error and returns OK, and every later ``doStep`` returns
``fmi2Discard`` repeating that message; a failed ``doStep`` returns ``fmi2Discard`` and the
instance stays usable (e.g. for a rollback with ``fmi2SetFMUstate``).
"""
from __future__ import annotations

import ctypes
import importlib
import pickle
import pkgutil
from typing import Any, ClassVar

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String
from pythonfmu.enums import Fmi2Status

import components
from components.ports import Port, PortedComponent

_VARIABLE_TYPES = {"Real": Real, "Integer": Integer, "String": String}


def _import_all_components() -> None:
    """Import every module of ``components`` now, while this FMU's copy of it exists.

    pythonfmu FMUs share one ``sys.modules``: the first FMU's bundled ``components`` is the one
    every later FMU gets, and fmpy deletes that FMU's folder when it is freed, after which a
    module not yet imported could no longer be found.
    """
    for module in pkgutil.walk_packages(components.__path__, "components."):
        importlib.import_module(module.name)


_import_all_components()


def offset_wrapper_decref(namespace: dict) -> None:
    """Add one reference to an FMU script's module namespace; call it at the script's top level.

    At every ``fmi2Instantiate`` pythonfmu 0.7's C wrapper (``findClass``) re-executes the
    script in its module's namespace and then ``Py_DECREF``s that namespace, a borrowed
    reference: after a few instances the module dict is freed and the host segfaults (a
    second instance of the same FMU, or garbage collection later). The re-execution runs this
    call, so each stray decref is offset (the first import adds one spare reference).
    """
    ctypes.pythonapi.Py_IncRef(ctypes.py_object(namespace))


class ComponentSlave(Fmi2Slave):
    """FMU of the ``PortedComponent`` subclass named by the class attribute ``component``.

    A script defines ``class Name(ComponentSlave): component = SomeComponent``; the FMU's model
    name is the class name.
    """

    component: ClassVar[type[PortedComponent]]

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.description = (self.component.__doc__ or "").strip().splitlines()[0]
        self.values: dict[str, Any] = {p.name: p.start for p in self.component.PORTS}
        self.model: PortedComponent | None = None
        self.start_time = 0.0
        self.init_error: Exception | None = None   # why the last construction failed
        self.initializing = False                  # between enter/exitInitializationMode
        self._built_from: tuple | None = None      # what the last construction was built from
        self._output_names = frozenset(p.name for p in self.component.ports("output"))
        self._string_outputs = [p.name for p in self.component.ports("output")
                                if p.type == "String"]
        self._settable = tuple(p.name for p in self.component.PORTS if p.causality != "output")
        self._checked_model = None                 # the model whose output names were checked
        self._fresh: set[str] | None = None        # outputs current since the last step
        #                                            (None: all of them)
        for port in self.component.PORTS:
            self.register_variable(self._variable(port))
        # value reference -> name, per type: the fast paths of the gets and sets
        self._names_of = {kind: {vr: v.name for vr, v in self.vars.items()
                                 if isinstance(v, _VARIABLE_TYPES[kind])}
                          for kind in ("Real", "Integer")}
        inputs = frozenset(p.name for p in self.component.ports("input"))
        self._settable_of = {kind: {vr: (name, name in inputs) for vr, name in names.items()
                                    if name not in self._output_names}
                             for kind, names in self._names_of.items()}
        self._pending: dict[str, Any] = {}         # inputs set since the model last took them
        self._reads: dict[tuple, tuple] = {}       # (kind, vrs) -> (names, output names)

    def _variable(self, port: Port):
        """The pythonfmu variable of one port, reading and writing ``self.values``."""
        name = port.name
        return _VARIABLE_TYPES[port.type](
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

    def _fail(self, call: str, error: Exception) -> None:
        self.log(f"{self.instance_name}: {call} failed: {error}", Fmi2Status.error)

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
        step. A failure is logged as an error (the importer sees it with the get's status
        messages) and leaves the values as they were: no exception leaves a callback."""
        fresh = self._fresh
        if fresh is None:
            return
        missing = [n for n in names if n not in fresh]
        if missing:
            try:
                self.values.update(self.model.outputs(missing))
            except (ValueError, RuntimeError) as error:
                self._fail("outputs after doStep", error)
                return
            fresh.update(missing)

    def setup_experiment(self, start_time: float, stop_time, tolerance) -> None:
        """Remember the start time ``t0`` [s] for ``initialize``."""
        self.start_time = float(start_time)

    def enter_initialization_mode(self) -> None:
        """From now until ``exitInitializationMode`` a get computes the outputs (see the module)."""
        self.initializing = True

    def _build_key(self) -> tuple:
        """What a construction depends on: parameters, inputs and ``t0``."""
        return (self._values_of("parameter"), self._values_of("input"), self.start_time)

    def _construct(self) -> Exception | None:
        """Construct and initialise the component from the current values; the error or None.

        Records what it was built from (see ``_outputs_current``). On failure the model is
        dropped and the outputs are reset to their start values.
        """
        same_setup = (self.model is not None and self._built_from is not None
                      and self._built_from[0] == self._values_of("parameter")
                      and self._built_from[2] == self.start_time)
        self._built_from = self._build_key()
        try:
            # only the inputs changed: initialise the same component again (it keeps what
            # does not depend on them, e.g. the Structure's equilibrium when only θ̈ changed)
            model = self.model if same_setup else self.component(**self._values_of("parameter"))
            self._pending.clear()
            model.set_inputs(**self._values_of("input"))
            model.initialize(self.start_time)
            self.model = model
            self._cache_outputs()
        except (ValueError, RuntimeError) as error:
            self.model, self.init_error = None, error
            self.values.update({p.name: p.start for p in self.component.ports("output")})
            self._fresh = None
            return error
        self.init_error = None
        return None

    def _changed_since_construction(self) -> bool:
        return self._built_from is None or self._built_from != self._build_key()

    def _outputs_current(self) -> None:
        """In initialization mode, reconstruct if a parameter or input changed (errors silent)."""
        if self.initializing and self._changed_since_construction():
            self._construct()

    def get_real(self, vrs):
        self._outputs_current()
        return self._get("Real", vrs)

    def get_integer(self, vrs):
        self._outputs_current()
        return [int(value) for value in self._get("Integer", vrs)]

    def _get(self, kind: str, vrs) -> list:
        """The values of ``vrs`` from ``self.values``, the outputs among them computed if
        not yet since the last step. A reference that is not a variable of this type is an
        error (logged; the call answers zeros)."""
        key = (kind, tuple(vrs))
        plan = self._reads.get(key)
        if plan is None:
            names = self._names_of[kind]
            bad = [vr for vr in vrs if vr not in names]
            if bad:
                self._fail(f"get{kind}", ValueError(f"valueReference {bad[0]} is not a "
                                                    f"variable of type {kind}"))
                return [0] * len(key[1])
            wanted = tuple(names[vr] for vr in vrs)
            plan = self._reads[key] = (wanted, tuple(n for n in wanted
                                                     if n in self._output_names))
        wanted, outputs = plan
        if outputs:
            self._refresh(outputs)
        values = self.values
        return [values[name] for name in wanted]

    def set_real(self, vrs, values):
        self._set("Real", vrs, values)

    def set_integer(self, vrs, values):
        self._set("Integer", vrs, values)

    def _set(self, kind: str, vrs, values) -> None:
        """Store parameters and inputs; the model takes the inputs at the next ``doStep`` (or
        construction). A reference that is not a settable variable of this type is an error
        (logged; the value is ignored)."""
        settable, store, pending = self._settable_of[kind], self.values, self._pending
        for vr, value in zip(vrs, values):
            target = settable.get(vr)
            if target is None:
                self._fail(f"set{kind}", ValueError(f"valueReference {vr} is not a settable "
                                                    f"variable of type {kind}"))
                continue
            name, is_input = target
            store[name] = value
            if is_input:
                pending[name] = value

    def get_string(self, vrs):
        self._outputs_current()
        self._refresh(self._string_outputs)
        return super().get_string(vrs)

    def exit_initialization_mode(self) -> None:
        """Keep or (re)construct the component so the outputs are valid at ``t0``."""
        self.initializing = False
        if self._changed_since_construction():
            self._construct()
        if self.init_error is not None:
            self._fail("exitInitializationMode", self.init_error)

    def do_step(self, current_time: float, step_size: float) -> bool:
        """Advance the component from ``current_time`` by ``step_size`` [s]; False on failure."""
        try:
            if self.model is None:
                raise RuntimeError(f"the component was not initialised ({self.init_error})")
            if self._pending:
                self.model.set_inputs(**self._pending)
                self._pending.clear()
            self.model.step(current_time, step_size)
            self._fresh = set()
        except (ValueError, RuntimeError) as error:
            self._fail(f"doStep at t = {current_time!r} s", error)
            return False
        return True

    def _get_fmu_state(self) -> dict:
        """The whole state: the component's evolving state, the values of the parameters
        and inputs, and the inputs set since the last step, which the model has not taken
        yet (the outputs follow from the state, recomputed on demand after a restore)."""
        model_state = None if self.model is None else self.model.get_state()
        return {"model": model_state,
                "values": {name: self.values[name] for name in self._settable},
                "pending": dict(self._pending)}

    def _set_fmu_state(self, state: dict) -> None:
        if state["model"] is not None:
            self.model.set_state(state["model"])
        self.values.update(state["values"])
        self._pending = dict(state["pending"])
        self._fresh = None if self.model is None else set()   # outputs of the restored state

    @staticmethod
    def _fmu_state_to_bytes(state: dict) -> bytes:
        return pickle.dumps(state, protocol=pickle.HIGHEST_PROTOCOL)

    @staticmethod
    def _fmu_state_from_bytes(state: bytes) -> dict:
        return pickle.loads(state)
