"""``kind = "simulate"``: the 10-orbit dynamics of a scenario's system, through its FMUs or
monolithically.

The system is the scenario's (``orchestrator.scenario.structure``: the default three components and
what its ``[system]`` table changes); the co-simulation runs its FMUs with the chosen master
algorithm, the monolithic solve couples the same components directly (no FMI) and is the
reference the co-simulation is checked against. Both go through the one run assembly
(``orchestrator.run.assembly``). Ctrl-C or a slave failure stops the run; what was computed is kept
and ``complete`` says whether it finished.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

from components.coupled.monolithic import check_monolithic
from orchestrator.run import assembly
from orchestrator.scenario import registry
from orchestrator.scenario.structure import SystemDescription, describe
from orchestrator.scenario.file import Scenario, ScenarioError
from orchestrator.master.slaves import FMUSlave, InProcessSlave, SlaveError
from orchestrator.master.system import System, SystemStructureError


def settings(scenario: Scenario) -> assembly.RunSettings:
    """The run settings of a validated simulate scenario."""
    v = scenario.values
    return assembly.RunSettings(
        v["simulation.algorithm"], v["simulation.extrapolation"], v["simulation.tolerance"],
        v["simulation.max_iterations"], v["simulation.step"], scenario.simulation_steps(),
        v["simulation.solver"], v["simulation.fields_every"], scenario.physics().orbit.period)


def fmu_paths(description: SystemDescription, fmu_dir: Path) -> dict[str, Path]:
    """The FMU of every element: its own file, or ours built (when missing or older than the
    sources) into ``fmu_dir``."""
    return {name: element.fmu if element.fmu is not None else registry.build(element.entry,
                                                                               fmu_dir)
            for name, element in description.elements.items()}


def system(scenario: Scenario, solver: str,
           description: SystemDescription | None = None) -> System:
    """The scenario's system of FMU slaves (cosim) or in-process slaves (monolithic: ports
    only; the run constructs the components)."""
    description = description or describe(scenario)
    if solver == "monolithic":
        foreign = [n for n, e in description.elements.items() if e.entry is None]
        if foreign:
            raise ScenarioError(f"{scenario.path}: simulation.solver = 'monolithic': "
                                f"{foreign[0]!r} is an FMU file, not a registered component")
        try:
            check_monolithic({n: e.entry.component for n, e in description.elements.items()},
                             [(c.source, c.target) for c in description.connections])
        except ValueError as exc:
            raise ScenarioError(f"{scenario.path}: simulation.solver = 'monolithic': {exc}") \
                from None
        slaves = {n: InProcessSlave(e.entry.component, n)
                  for n, e in description.elements.items()}
    else:
        paths = fmu_paths(description, Path(scenario.values["simulation.fmu_dir"]))
        slaves = {}
        try:
            for n in description.elements:
                slaves[n] = FMUSlave(paths[n], n)
        except BaseException:
            for slave in slaves.values():
                slave.terminate()
            raise
    return System(slaves, list(description.connections), description.parameters)


def components(description: SystemDescription) -> dict[str, Any]:
    """{name: component constructed with its parameters}: the monolithic solve's."""
    return {n: e.entry.component(**e.parameters) for n, e in description.elements.items()}


def preflight(scenario: Scenario) -> None:
    """Before anything is written: the system is consistent, the FMUs load and every
    connection's ends exist with matching units and types (ScenarioError naming the
    problem)."""
    if scenario.kind != "simulate" and scenario.values.get("sweep.analysis") != "simulate":
        return
    built = None
    try:
        built = system(scenario, scenario.values["simulation.solver"])
        built.check()
    except (SystemStructureError, SlaveError) as exc:
        raise ScenarioError(f"{scenario.path}: {exc}") from None
    finally:
        for slave in (built.slaves.values() if built else ()):
            slave.terminate()


def simulate(scenario: Scenario, progress: bool = True) -> assembly.Run:
    """Run the scenario's dynamics with its solver and algorithm."""
    s = settings(scenario)
    description = describe(scenario)
    built = system(scenario, s.solver, description)
    return assembly.run(built, s, lambda: components(description),
                        scenario.name if progress else None)


def summary(scenario: Scenario, run: assembly.Run) -> dict[str, Any]:
    """The ``simulate`` entry of summary.json (a public interface, see README)."""
    return assembly.summary(run)


def write(scenario: Scenario, run: assembly.Run, out_dir: Path) -> None:
    """timeseries.csv, fields.npz and the figures of a run."""
    assembly.write(run, out_dir, scenario.description,
                   scenario.physics().params.node_coordinates())
