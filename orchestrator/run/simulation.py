"""A simulation of a system: its slaves loaded once (the FMUs, or in-process slaves for the
monolithic solve), the observers that record it, and the run — the master with the settings'
algorithm, or the monolithic solve of the same components — into a ``Simulation``.

Recorded: every scalar output of every slave at every step (not the elements of arrays,
``w[i,j]``, nor structured ones, ``preview.roll``: an algorithm's interface), the sums of the
``energy``, work, dissipation and ``angular_momentum_*`` outputs, and the fields ``w[i,j]``,
``tension[i,j]`` of a slave that has them every ``fields_every`` steps.
"""
from __future__ import annotations

import sys
from pathlib import Path
from typing import Any, Callable

from components.coupled.monolithic import check_monolithic
from orchestrator.engine.progress import Progress
from orchestrator.master.execution import Master
from orchestrator.master.monolithic_execution import run_monolithic
from orchestrator.master.observers import (Fields, Observer, Recorder, SumMonitor, field_shape,
                                           node_names)
from orchestrator.master.schemes import algorithm_for
from orchestrator.master.settings import RunSettings
from orchestrator.master.slaves import InProcessSlave, Slave, SlaveError
from orchestrator.master.system import System, SystemStructureError
from orchestrator.results.records import Simulation
from orchestrator.run.fmus import fmu_paths
from orchestrator.safety.archive import ArchiveError
from orchestrator.safety.errors import BadInput, MachineFailure, of_the_machine
from orchestrator.safety.interrupts import stop_requested
from orchestrator.scenario.structure import SystemStructure

# the sums recorded: {name: the outputs of every slave it adds}
SUMS = {"energy": ("energy",), "work": ("load_work", "external_work"),
        "dissipated": ("energy_dissipated",),
        **{f"angular_momentum_{ax}": (f"angular_momentum_{ax}",) for ax in "xyz"}}


def open_system(structure: SystemStructure, solver: str, fmu_dir: Path,
                where: Callable[[str], str]) -> System:
    """The system of ``structure``, loaded once: an FMU slave per element (ours built into
    ``fmu_dir`` when missing or old, ``load_slaves``), or — solver ``monolithic`` — an
    in-process slave per registered component (ports only: the run constructs the
    components); its connections checked against the slaves' ports (``checked_system``)."""
    if solver == "monolithic":
        return _in_process(structure, where)
    return checked_system(load_slaves(structure, fmu_dir, where), structure, where)


def load_slaves(structure: SystemStructure, fmu_dir: Path,
                where: Callable[[str], str]) -> dict[str, Slave]:
    """An FMU slave per element, each FMU instantiated once. BadInput, prefixed by
    ``where(element)``, for an element that cannot be loaded (not an FMU, a wrong binary,
    FMI 1 or 3, no co-simulation …); nothing stays loaded then."""
    _check_port_tables(structure, where)
    paths = fmu_paths(structure, fmu_dir)
    slaves: dict[str, Slave] = {}
    try:
        for name in structure.elements:
            slaves[name] = _fmu_slave(paths[name], name, where)
    except BaseException:
        terminate(slaves)
        raise
    return slaves


def _check_port_tables(structure: SystemStructure, where: Callable[[str], str]) -> None:
    """Our FMUs are built with each component's ``PORTS``: a component whose outputs are named
    by parameters (the Structure's fields by its mesh's nodes) runs through its FMU only with
    their start values; BadInput naming the keys otherwise (the monolithic solve, whose
    in-process slaves take the port table of their parameters, runs any)."""
    for name, element in structure.elements.items():
        entry = element.entry
        if (entry is None or element.fmu is not None           # an FMU given: its own ports
                or entry.component.ports_for(element.parameters) is entry.component.PORTS):
            continue
        component = entry.component
        keys = {spec.param: key for key, spec in entry.keys.items() if spec.param}
        given = ", ".join(f"{keys.get(n, f'system.parameters.{name}.{n}')} = "
                          f"{element.parameters[n]!r}" for n in component.port_parameters)
        built = ", ".join(f"{n} = {component.port(n).start!r}" for n in component.port_parameters)
        raise BadInput(f"{where(name)}{given}: the {name} FMU names its outputs for {built} "
                       f"(its fields per tether node), and an FMU's variables are fixed when "
                       f"it is built (FMI 2.0): run this system with simulation.solver = "
                       f"'monolithic', which takes any, or give an FMU built for it "
                       f"(simulation.{name.lower()}_fmu)")


def checked_system(slaves: dict[str, Slave], structure: SystemStructure,
                   where: Callable[[str], str]) -> System:
    """The system of loaded ``slaves`` with the structure's connections and parameters,
    checked (units, causality, types, one source per input): BadInput prefixed by
    ``where('')`` otherwise, and the slaves terminated."""
    system = System(slaves, list(structure.connections), structure.parameters)
    try:
        system.check()
    except SystemStructureError as exc:
        terminate(slaves)
        raise BadInput(f"{where('')}{exc}") from None
    return system


def terminate(slaves: dict[str, Slave]) -> None:
    """Terminate every slave (a slave terminated already is left alone)."""
    for slave in slaves.values():
        slave.terminate()


def _fmu_slave(path: Path, name: str, where: Callable[[str], str]) -> Slave:
    from orchestrator.master.fmu_slave import FMUSlave, NotAnFMU   # fmpy: only to load one

    try:
        return FMUSlave(path, name)
    except MachineFailure:
        raise
    except NotAnFMU as exc:
        raise BadInput(f"{where(name)}{path}: {exc}") from None
    except (SlaveError, ArchiveError) as exc:
        raise BadInput(f"{where(name)}{exc}") from None
    except Exception as exc:             # fmpy: not a zip, no modelDescription.xml, …
        if stop_requested():             # Ctrl-C while it loads (the first compiles)
            raise KeyboardInterrupt from None
        if of_the_machine(exc):          # no room to extract it: the machine, not the FMU
            raise MachineFailure(f"{where(name)}{path} cannot be loaded ({exc})") from None
        raise BadInput(f"{where(name)}{path} is not a usable FMU "
                       f"({type(exc).__name__}: {exc})") from None


def _in_process(structure: SystemStructure, where: Callable[[str], str]) -> System:
    foreign = [n for n, e in structure.elements.items() if e.entry is None]
    if foreign:
        raise BadInput(f"{where(foreign[0])}simulation.solver = 'monolithic': it is an FMU "
                       "file, not a registered component")
    try:
        check_monolithic({n: e.entry.component for n, e in structure.elements.items()},
                         [(c.source, c.target) for c in structure.connections])
    except ValueError as exc:
        raise BadInput(f"{where('')}simulation.solver = 'monolithic': {exc}") from None
    slaves = {n: InProcessSlave(e.entry.component, n, e.parameters)
              for n, e in structure.elements.items()}
    return System(slaves, list(structure.connections), structure.parameters)


def components(structure: SystemStructure) -> dict[str, Any]:
    """{name: component constructed with its parameters}: the monolithic solve's."""
    return {n: e.entry.component(**e.parameters) for n, e in structure.elements.items()}


def observers_for(system: System, fields_every: int,
                  recorded: tuple[str, ...] | None = None) -> list[Observer]:
    """The recorder of every scalar output, the energy and momentum sums, and the fields; with
    ``recorded``, the recorder of only those outputs of the slaves that have them (an
    ensemble's other members: their Euler angles)."""
    if recorded is not None:
        return [Recorder([f"{name}.{output}" for name, slave in system.slaves.items()
                          for output in recorded if output in slave.ports()
                          and slave.ports()[output].causality == "output"])]
    scalars = [f"{name}.{port.name}" for name, slave in system.slaves.items()
               for port in slave.ports().values()
               if port.causality == "output" and not set("[.") & set(port.name)]
    observers: list[Observer] = [Recorder(scalars)]
    for total, outputs in SUMS.items():
        terms = [s for s in scalars if s.partition(".")[2] in outputs]
        if terms:
            observers.append(SumMonitor(total, terms))
    for name, slave in system.slaves.items():
        ports = slave.ports()
        shape = field_shape(ports)
        if shape is not None:
            nodes = all(n in ports and ports[n].causality == "output" for n in node_names(shape))
            observers.append(Fields(name, shape, fields_every, nodes))
            break
    return observers


def simulate(system: System, settings: RunSettings,
             components: Callable[[], dict] | None = None, label: str | None = None,
             recorded: tuple[str, ...] | None = None) -> Simulation:
    """Run ``system`` with ``settings``: through its slaves with the master, or — solver
    ``monolithic`` — the components ``components()`` constructs ({name: component}) coupled
    directly. ``label``: show a progress bar under that name; ``recorded``: record only these
    outputs (``observers_for``). The slaves are terminated at the end."""
    observers = observers_for(system, settings.fields_every, recorded)
    bar = Progress(label, settings.period) if label else None
    on_step = bar.update if bar else None
    try:
        if settings.solver == "monolithic":
            result = run_monolithic(system, components, settings.step, settings.t_end,
                                    observers, on_step)
        else:
            algorithm = algorithm_for(settings.algorithm, list(system.slaves),
                                      settings.extrapolation, settings.tolerance,
                                      settings.max_iterations)
            algorithm.check(system)
            before = algorithm.note
            if before:                         # a fallback: say so before the run
                print(f"ssps: {before}", file=sys.stderr)
            result = Master(system, algorithm, settings.step, 0.0, observers).run(
                settings.t_end, on_step)
            if result.note and result.note != before:    # found during the run
                print(f"ssps: {result.note}", file=sys.stderr)
    finally:
        if bar:
            bar.close()
    fields = next((o.fields() for o in observers if isinstance(o, Fields)), None)
    return Simulation(result, fields, settings)
