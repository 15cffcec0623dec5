"""Running scenarios in tests, through the one run plan (``orchestrator.run.plan``)."""
from pathlib import Path

from orchestrator.results.records import Simulation
from orchestrator.run.folder import run_into
from orchestrator.run.plan import from_scenario
from orchestrator.scenario.file import Scenario


def simulated(scenario: Scenario, progress: bool = False) -> Simulation:
    """The simulation of ``scenario`` — a sweep's point too — (its system loaded once, run,
    closed)."""
    with from_scenario(scenario, "simulate") as plan:
        return plan.simulate(progress)


def run_scenario(scenario: Scenario, folder: Path) -> dict:
    """``scenario`` run into ``folder`` by the folder protocol; its summary."""
    with from_scenario(scenario) as plan:
        return run_into(plan, folder)
