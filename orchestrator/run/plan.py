"""The run plan: everything one run needs, made once — from a scenario file
(``from_scenario``) or from an SSP archive (``orchestrator.ssp.load``) — and handed to the
folder protocol (``run.folder.run_into``).

A plan names its run and kind, holds the summary's first entries (where it came from, its
inputs), the scenario (what the statics and sweeps read), and for a simulation the system
structure described once, the run settings and the system loaded once (each FMU instantiated
once per run). ``close`` releases what it holds (the slaves, an archive's extraction folder).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from orchestrator.engine.progress import phase
from orchestrator.master.settings import RunSettings
from orchestrator.master.system import System
from orchestrator.results.records import Simulation
from orchestrator.run import simulation
from orchestrator.run.fmus import fmu_paths
from orchestrator.safety.errors import BadInput
from orchestrator.safety.interrupts import closing
from orchestrator.scenario.file import Scenario
from orchestrator.scenario.structure import SystemStructure, check


@dataclass
class RunPlan:
    """One run. ``name``: its results folder's default name and its progress label; ``kind``:
    equilibrium, modes, sweep or simulate; ``title``: the figures'; ``head``: the first
    entries of its summary.json; ``scenario``: the scenario file's (None for an SSP archive);
    ``structure``, ``settings`` and ``system``: a simulation's; ``closers``: what else
    ``close`` releases."""

    name: str
    kind: str
    title: str
    head: dict[str, Any]
    scenario: Scenario | None = None
    structure: SystemStructure | None = None
    settings: RunSettings | None = None
    system: System | None = None
    closers: list[Callable[[], None]] = field(default_factory=list)

    @property
    def parallel(self) -> bool:
        """Its points (a sweep's) or members (an ensemble's) may run in parallel."""
        return self.kind == "sweep" or (self.scenario is not None and self.kind == "simulate"
                                        and self.scenario.values["ensemble.members"] > 1)

    @property
    def tasks(self) -> int | None:
        """How many of its runs go to the engine at once, when known: an ensemble's members
        beside member 0 (which runs in this process)."""
        if self.parallel and self.kind == "simulate":
            return self.scenario.values["ensemble.members"] - 1
        return None

    def simulate(self, progress: bool = True, label: str | None = None,
                 recorded: tuple[str, ...] | None = None) -> Simulation:
        """Run the plan's system once (the slaves are terminated at the end), with a progress
        bar named ``label`` (default: the plan's name) unless not ``progress``, recording
        every output or only those ``recorded`` (``simulation.observers_for``)."""
        system, self.system = self.system, None
        return simulation.simulate(system, self.settings,
                                   lambda: simulation.components(self.structure),
                                   (label or self.name) if progress else None, recorded)

    def close(self) -> None:
        """Terminate the slaves not yet run and release the rest, once."""
        system, closers, self.system, self.closers = self.system, self.closers, None, []
        try:
            if system is not None:
                simulation.terminate(system.slaves)
        finally:
            for close in closers:
                close()

    def __enter__(self) -> "RunPlan":
        return self

    def __exit__(self, *exc_info) -> None:
        closing(self.close)


def settings_of(scenario: Scenario) -> RunSettings:
    """The run settings of a validated simulate scenario (or sweep point)."""
    v = scenario.values
    return RunSettings(
        v["simulation.algorithm"], v["simulation.extrapolation"], v["simulation.tolerance"],
        v["simulation.max_iterations"], v["simulation.step"], scenario.simulation_steps(),
        v["simulation.solver"], v["simulation.fields_every"], scenario.physics().orbit.period)


def from_scenario(scenario: Scenario, kind: str | None = None) -> RunPlan:
    """The plan of a validated scenario, as its own kind or as ``kind`` (a sweep's point is
    a ``"simulate"``). A simulation's system is loaded here, before anything is written
    (BadInput when an FMU cannot be loaded or a connection does not fit); a sweep of
    simulations builds our FMUs here, once, and its points load them where they run."""
    kind = kind or scenario.kind
    physics = scenario.physics()
    head = {"scenario": {"name": scenario.name, "kind": scenario.kind,
                         "description": scenario.description, "file": str(scenario.path)},
            "inputs": {k: v for k, v in sorted(scenario.values.items())
                       if not k.startswith("scenario.")},
            "orbit": {"radius_m": physics.orbit.radius, "rate_rad_s": physics.orbit.rate}}
    plan = RunPlan(scenario.name, kind, scenario.description, head, scenario)
    fmu_dir = Path(scenario.values.get("simulation.fmu_dir", "."))
    label = scenario.name if kind == scenario.kind else None      # a sweep's point: silent
    if kind == "simulate":
        plan.structure, plan.settings = scenario.structure(), settings_of(scenario)
        with phase(label, "building and loading the FMUs"):
            plan.system = simulation.open_system(plan.structure, plan.settings.solver,
                                                 fmu_dir, where_in(scenario))
    elif kind == "sweep" and scenario.dynamic and scenario.values["simulation.solver"] == "cosim":
        with phase(label, "building the FMUs"):
            _prepare_points(scenario, fmu_dir)
    return plan


def _prepare_points(sweep: Scenario, fmu_dir: Path) -> None:
    """Before a sweep of simulations: our FMUs built once, here (not by every worker at
    once), and the connections of the FMU files given checked against their model
    descriptions (BadInput naming the problem); the points load the FMUs where they run."""
    from orchestrator.master.fmu_slave import NotAnFMU, model_ports   # fmpy: an FMU file

    structure = sweep.sweep_points()[0][1].structure()
    fmu_paths(structure, fmu_dir)
    given = {}
    for name, element in structure.elements.items():
        if element.fmu is not None:
            try:
                given[name] = model_ports(element.fmu)
            except NotAnFMU as exc:
                raise BadInput(f"{where_in(sweep)(name)}{element.fmu}: {exc}") from None
            except Exception as exc:      # not a zip …
                raise BadInput(f"{where_in(sweep)(name)}{element.fmu} is not a usable FMU "
                               f"({type(exc).__name__}: {exc})") from None
    check(structure, f"{sweep.path}: ", given)


def where_in(scenario: Scenario) -> Callable[[str], str]:
    """The prefix of a message about an element of the scenario's system ('' for the
    system as a whole)."""
    return lambda element: (f"{scenario.path}: component {element!r}: " if element
                            else f"{scenario.path}: ")
