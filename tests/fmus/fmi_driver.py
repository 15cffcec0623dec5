"""A low-level FMI 2.0 driver of one FMU instance, for the FMU tests (imported by name, so it is
not a conftest: two conftest modules share the module name ``conftest``)."""
from __future__ import annotations

import weakref
from ctypes import byref
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi1 import calloc, free
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2ValueReference,
)
from fmpy.logging import addLoggerProxy

_DRIVERS: "weakref.WeakValueDictionary[str, Driver]" = weakref.WeakValueDictionary()
REPO = Path(__file__).resolve().parents[2]
# the start of a script run with ``python -I -c`` as a Python host without this project: the
# venv lives inside the repository and holds an editable install of the project, so keep its
# site-packages (numpy, scipy, fmpy) but drop the repository itself and the editable finder
FOREIGN_HOST = f"""
import importlib.util, os, sys
repo, venv = {str(REPO)!r}, os.path.join({str(REPO)!r}, '.venv')
sys.path[:] = [p for p in sys.path
               if p and (not p.startswith(repo) or p.startswith(venv + os.sep))]
sys.meta_path[:] = [f for f in sys.meta_path if '__editable__' not in str(f)]
assert importlib.util.find_spec('components') is None, 'the project is importable'
"""


class Driver:
    """One FMU instance through fmpy's ``FMU2Slave``, addressed by variable name."""

    def __init__(self, path, instance_name="instance"):
        self.md = read_model_description(str(path))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.log: list[str] = []
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=extract(str(path)),
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName=instance_name)
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = fmi2CallbackLoggerTYPE(self._log)
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(byref(self.callbacks))
        _DRIVERS[instance_name] = self
        self.fmu.instantiate(loggingOn=True, callbacks=self.callbacks)
        self.step_count = 0
        self.t0 = 0.0

    def _log(self, component, instance_name, status, category, message):
        # fmpy's logger proxy keeps the last registered callback for every instance: route
        # by the instance name the message carries
        target = _DRIVERS.get(instance_name.decode(errors="replace"), self)
        target.log.append(message.decode(errors="replace"))

    def set(self, **values):
        for name, value in values.items():
            v = self.vars[name]
            if v.type == "String":
                self.fmu.setString([v.valueReference], [value.encode()])
            elif v.type == "Integer":
                self.fmu.setInteger([v.valueReference], [int(value)])
            else:
                self.fmu.setReal([v.valueReference], [float(value)])

    def get(self, *names):
        out = []
        for name in names:
            v = self.vars[name]
            getter = self.fmu.getInteger if v.type == "Integer" else self.fmu.getReal
            out.append(getter([v.valueReference])[0])
        return out

    def start(self, **parameters):
        self.fmu.setupExperiment(startTime=self.t0)
        self.fmu.enterInitializationMode()
        self.set(**parameters)
        self.fmu.exitInitializationMode()
        return self

    def raw(self, function, *args) -> int:
        """The status of the FMI call ``function(component, *args)``, unchecked by fmpy."""
        return getattr(self.fmu.dll, function)(self.fmu.component, *args)

    def refs(self, *names):
        """(fmi2ValueReference array, count) of variables by name."""
        vrs = [self.vars[n].valueReference for n in names]
        return (fmi2ValueReference * len(vrs))(*vrs), len(vrs)

    def step(self, h):
        """One communication step of ``h`` [s] from t0 + n h (a step counter, no sums)."""
        self.fmu.doStep(currentCommunicationPoint=self.t0 + self.step_count * h,
                        communicationStepSize=h)
        self.step_count += 1

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()
