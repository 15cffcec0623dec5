"""Convergence of the algorithms on the split two-mass oscillator (see ``oscillator.py``).

Reference: the exact motion (DOP853, rtol 1e-12) and the monolithic Newmark solve of the same
2-DOF system with the same step. Figures measured when this was written (t_end = 10 s,
h = 0.02 … 0.0025 s): zoh Jacobi order 1.05 (max error 0.097 … 0.011 m), linear Jacobi order
2.00 (2.1e-3 … 3.3e-5 m), linear Gauss-Seidel 2.01, iterative Gauss-Seidel (≤ 4 passes) =
monolithic Newmark to 1e-14 m with its energy conserved to 1.6e-14.
"""
import functools

import numpy as np
import pytest
from oscillator import MassOne, MassTwo, monolithic_newmark, oscillator_matrices, \
    oscillator_parameters
from scipy.integrate import solve_ivp

from orchestrator.master.algorithms import GaussSeidel, IterativeGaussSeidel, Jacobi
from orchestrator.master.execution import Master
from orchestrator.master.observers import Recorder, SumMonitor
from orchestrator.master.slaves import InProcessSlave
from orchestrator.master.system import Connection, System

T_END = 10.0                                    # s, about 1.5 periods of the slow mode
STEPS = (0.02, 0.01, 0.005, 0.0025)             # s
ORDER = ["mass2", "mass1"]                      # mass 2's t0 outputs need no input


def oscillator_system():
    slaves = {name: InProcessSlave(kind, name)
              for name, kind in (("mass2", MassTwo), ("mass1", MassOne))}
    connections = [Connection("mass2.x", "mass1.x_other"),
                   Connection("mass1.force_on_other", "mass2.force")]
    return System(slaves, connections, oscillator_parameters())


def cosimulate(algorithm, h):
    """(result, displacements (n + 1, 2) [m], total-energy monitor) of one run to T_END."""
    energy = SumMonitor("energy", ["mass1.energy", "mass2.energy"])
    recorder = Recorder(["mass1.x", "mass2.x"])
    result = Master(oscillator_system(), algorithm, h, observers=[recorder, energy]).run(T_END)
    assert result.complete
    _, x = recorder.as_arrays()
    return result, np.column_stack([x["mass1.x"], x["mass2.x"]]), energy


@functools.cache
def exact(h):
    """Exact displacements (n + 1, 2) [m] on the grid of step ``h`` [s]."""
    M, K, x0, v0 = oscillator_matrices()
    A = np.linalg.solve(M, K)
    times = np.arange(round(T_END / h) + 1) * h
    solution = solve_ivp(lambda t, y: np.concatenate([y[2:], -A @ y[:2]]), (0.0, T_END),
                         np.concatenate([x0, v0]), method="DOP853", rtol=1e-12, atol=1e-12,
                         t_eval=times)
    return solution.y[:2].T


def observed_order(algorithm_factory):
    errors = [np.max(np.abs(cosimulate(algorithm_factory(), h)[1] - exact(h))) for h in STEPS]
    return np.polyfit(np.log(STEPS), np.log(errors), 1)[0], errors


def test_reference_newmark_is_second_order():
    errors = [np.max(np.abs(monolithic_newmark(h, round(T_END / h))[0] - exact(h)))
              for h in STEPS]
    order = np.polyfit(np.log(STEPS), np.log(errors), 1)[0]
    assert order == pytest.approx(2.0, abs=0.1), f"monolithic Newmark order {order:.2f}"


def test_zero_order_hold_jacobi_is_first_order():
    order, errors = observed_order(lambda: Jacobi("zoh"))
    assert order == pytest.approx(1.0, abs=0.3), f"order {order:.2f}, errors {errors}"


def test_linear_extrapolation_jacobi_is_second_order():
    order, errors = observed_order(lambda: Jacobi("linear"))
    assert order == pytest.approx(2.0, abs=0.3), f"order {order:.2f}, errors {errors}"


def test_linear_extrapolation_gauss_seidel_is_second_order():
    order, errors = observed_order(lambda: GaussSeidel(ORDER, "linear"))
    assert order == pytest.approx(2.0, abs=0.3), f"order {order:.2f}, errors {errors}"


def test_iterative_scheme_is_the_monolithic_newmark_and_conserves_energy():
    h = 0.01
    result, x, energy = cosimulate(IterativeGaussSeidel(ORDER, tolerance=1e-13,
                                                        max_iterations=20), h)
    reference, reference_energy = monolithic_newmark(h, round(T_END / h))
    difference = np.max(np.abs(x - reference))
    assert difference < 1e-9, f"max |x − x_monolithic| = {difference:.2e} m"
    assert result.max_interface_residual < 1e-12
    assert result.iterations.max() < 20, "converged within the iteration limit"
    drift = energy.relative_drift()
    assert drift < 1e-5, f"relative energy drift {drift:.2e}"
    np.testing.assert_allclose(energy.arrays()["energy"], reference_energy, rtol=1e-12,
                               err_msg="the components' energies add up to the 2-DOF energy")


def test_zero_order_hold_energy_error_is_what_iteration_removes():
    """Zoh Jacobi drifts in energy by ≳ 1e-2 at h = 0.01 s; the iterative scheme does not."""
    drift = cosimulate(Jacobi("zoh"), 0.01)[2].relative_drift()
    assert drift > 1e-2, f"zoh energy drift {drift:.2e}"
