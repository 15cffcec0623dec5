"""The energy balance of a run (summary.json's ``energy_balance``, docs/physics.md §5): the
change of the energy minus the work of the loads plus what the damping took. Average
acceleration's discrete balance is exact for the linear Eq. (2) with a fixed taut set, so the
residual measures the nonlinear attitude, the slack switching inside steps and the coupling."""
from pathlib import Path

import pytest

from orchestrator.results.records import simulation_summary
from orchestrator.scenario.file import load
from tests.runs import simulated

PAPER = Path(__file__).resolve().parents[2] / "scenarios" / "paper"


def balance(name: str, *sets: str) -> dict:
    run = simulated(load(PAPER / f"{name}.toml", ["simulation.orbits=1", *sets]),
                   progress=False)
    assert run.result.complete
    return simulation_summary(run)["energy_balance"]


def test_a_smooth_run_balances_work_against_dissipation():
    """Fig. 22 (pinned joints: every tether taut) under the Fig. 16 δT, one orbit,
    monolithic: ~1 kJ of thermal work in, ~1 kJ dissipated, and the residual is the attitude's
    nonlinearity only — measured 8e-9 of them; bound 1e-7."""
    b = balance("fig22_dynamics_leo_pinned_thermal", "simulation.solver=monolithic")
    assert b["work_J"] > 500.0 and b["dissipated_J"] > 500.0
    assert b["residual_rel"] < 1e-7, b


@pytest.mark.parametrize("solver", ["cosim", "monolithic"])
def test_slack_switching_leaves_a_residual_that_falls_with_the_step(solver):
    """Fig. 19b (most tethers slack, the taut set changing inside steps): a tether that goes
    slack between a step's ends takes its ½ k w² out of the balance, a time-discretisation
    error. 1.1e-3 of the 79 kJ of thermal work at 5 s steps, 3.0e-5 at 1.25 s: it falls faster
    than h² (16×). The co-simulation's is the monolithic solve's (the strong scheme solves the
    same equations): to 1e-6 of it."""
    coarse = balance("fig19b_dynamics_leo_thermal", f"simulation.solver={solver}")
    fine = balance("fig19b_dynamics_leo_thermal", "simulation.solver=monolithic",
                   "simulation.step=1.25")
    assert coarse["residual_rel"] < 5e-3 and fine["residual_rel"] < coarse["residual_rel"] / 16
    if solver == "cosim":
        mono = balance("fig19b_dynamics_leo_thermal", "simulation.solver=monolithic")
        assert coarse["max_residual_J"] == pytest.approx(mono["max_residual_J"], rel=1e-6)
