"""fmi2Get* and fmi2Set* by value reference: the variable-access half of
``fmus.facade.ComponentSlave`` (a mixin; the facade holds the lifecycle).

A get answers from the facade's ``values``, computing the outputs it asks for once per step;
a set stores parameters and inputs, the inputs handed to the model at the next ``doStep``.
A reference that is not a variable of the call's type, a set of an output, or a set the FMI
state machine forbids (a fixed parameter after initialisation, anything after
``fmi2Terminate``) is logged as an error naming the variable and the value; nothing raises.
"""
from __future__ import annotations

import math

from pythonfmu import Integer, Real, String

from fmus import phases

VARIABLE_TYPES = {"Real": Real, "Integer": Integer, "String": String}
# what a callback catches: every error, and the KeyboardInterrupt of a Python host's Ctrl-C or
# SIGTERM handler, which runs inside our code when the host's main thread calls us — escaped,
# it took pythonfmu's fmi2Fatal path, which releases the instance and crashes the host later
CAUGHT = (Exception, KeyboardInterrupt)


class VariableAccess:
    """Gets and sets of a facade, which provides ``vars`` (pythonfmu's registered variables),
    ``values``, ``phase``, ``component``, ``_output_names``, ``_pending``, ``_fail``,
    ``_outputs_current`` and ``_refresh``."""

    def _index_variables(self) -> None:
        """Value reference -> name per type, and the settable ones: the fast paths."""
        self._names_of = {kind: {vr: v.name for vr, v in self.vars.items()
                                 if isinstance(v, VARIABLE_TYPES[kind])}
                          for kind in VARIABLE_TYPES}
        inputs = frozenset(p.name for p in self.component.ports("input"))
        self._settable_of = {kind: {vr: (name, name in inputs) for vr, name in names.items()
                                    if name not in self._output_names}
                             for kind, names in self._names_of.items()}
        self._reads: dict[tuple, tuple] = {}       # (kind, vrs) -> (names, output names)

    def _describe(self, vr: int) -> str:
        """``valueReference 3 (name, causality Type)`` of a value reference, known or not."""
        variable = self.vars.get(vr) if isinstance(vr, int) else None
        if variable is None:
            return f"valueReference {vr} (not a variable of this FMU)"
        port = self.component.port(variable.name)
        return f"valueReference {vr} ({variable.name}, {port.causality} {port.type})"

    def get_real(self, vrs):
        return self._get("Real", vrs, math.nan)

    def get_integer(self, vrs):
        return [int(value) for value in self._get("Integer", vrs, 0)]

    def get_string(self, vrs):
        return [str(value) for value in self._get("String", vrs, "")]

    def get_boolean(self, vrs):
        return self._get("Boolean", vrs, False)

    def _get(self, kind: str, vrs, default) -> list:
        """The values of ``vrs`` from ``self.values``, the outputs among them computed if not
        yet since the last step. Any failure (a reference that is not a variable of this type,
        an output of a model that could not start) is logged and answers ``default`` for every
        reference (NaN for a Real: never a plausible number)."""
        try:
            key = (kind, tuple(vrs))
            plan = self._reads.get(key)
            if plan is None:
                names = self._names_of.get(kind, {})
                bad = [vr for vr in vrs if vr not in names]
                if bad:
                    raise ValueError(f"{self._describe(bad[0])} is not a {kind} variable")
                wanted = tuple(names[vr] for vr in vrs)
                plan = self._reads[key] = (wanted, tuple(n for n in wanted
                                                         if n in self._output_names))
            wanted, outputs = plan
            self._outputs_current()
            if outputs:
                self._refresh(outputs)
            values = self.values
            return [values[name] for name in wanted]
        except CAUGHT as error:
            self._fail(f"fmi2Get{kind}", error)
            return [default] * len(vrs)

    def set_real(self, vrs, values):
        self._set("Real", vrs, values)

    def set_integer(self, vrs, values):
        self._set("Integer", vrs, values)

    def set_string(self, vrs, values):
        self._set("String", vrs, values)

    def set_boolean(self, vrs, values):
        self._set("Boolean", vrs, values)

    def _set(self, kind: str, vrs, values) -> None:
        """Store parameters and inputs; the model takes the inputs at the next ``doStep`` (or
        construction). A reference that is not a settable variable of this type, or a set
        the state machine forbids, is logged as an error and its value ignored."""
        try:
            settable, store, pending = self._settable_of.get(kind, {}), self.values, self._pending
            for vr, value in zip(vrs, values):
                target = settable.get(vr)
                if target is None:
                    self._fail(f"fmi2Set{kind}", ValueError(
                        f"{self._describe(vr)} cannot be set as a {kind} (value {value!r})"))
                    continue
                name, is_input = target
                if self.phase not in phases.ALLOWED["set input" if is_input else "set parameter"]:
                    self._refuse_set(kind, vr, value, is_input)
                    continue
                store[name] = value
                if is_input:
                    pending[name] = value
        except CAUGHT as error:
            self._fail(f"fmi2Set{kind}", error)

    def _refuse_set(self, kind: str, vr: int, value, is_input: bool) -> None:
        what = "an input" if is_input else "a fixed parameter"
        try:
            phases.check("set input" if is_input else "set parameter", self.phase)
        except phases.PhaseError as error:
            self._fail(f"fmi2Set{kind}", ValueError(
                f"{self._describe(vr)} is {what}: value {value!r} refused; {error}"))
