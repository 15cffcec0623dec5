"""The components' linear models (components/linear.py, docs/linearization.md) against truth:
the rigid gravity-gradient body's closed-form librations, finite differences of the panel's own
equations, and the coupled model's eigenvalues against the natural modes of Eq. (2)
(components/structure/modes.py), which the paper's frequencies check."""
from __future__ import annotations

import numpy as np
import pytest

from components.attitude.model import Attitude
from components.orbit import CircularOrbit
from components.structure.model import Structure
from components.structure.modes import natural_modes
from components.structure.equilibrium import solve_equilibrium
from orchestrator.run.linearize import system_model

N_LEO = CircularOrbit.from_altitude(500e3).rate
AXES = ("roll", "pitch", "yaw")
SIGNALS = tuple(f"{a}{s}" for a in AXES for s in ("", "_rate", "_acceleration"))


def attitude_at(orbit_rate: float, **parameters) -> Attitude:
    attitude = Attitude(**parameters)
    attitude.set_inputs(orbit_rate=orbit_rate)
    attitude.initialize(0.0)
    return attitude


def test_the_rigid_body_librates_at_the_closed_form_frequencies():
    """Pitch ω = n √(3 (Ix − Iz)/Iy) and the roll–yaw pair from (ω/n)⁴ − (1 + 3k1 + k1k3)
    (ω/n)² + 4 k1 k3 = 0 (docs/physics.md), undamped: the Attitude's central differences of
    its own equation are exact to round-off at the aligned state (every term is O(θ)), so
    1e-12 relative."""
    attitude = attitude_at(N_LEO)
    model = attitude.linear_model()
    ix, iy, iz = attitude.principal_moments
    k1, k3 = (iy - iz) / ix, (iy - ix) / iz
    roll_yaw = N_LEO * np.sqrt(np.roots([1.0, -(1.0 + 3.0 * k1 + k1 * k3), 4.0 * k1 * k3]))
    expected = np.sort(np.r_[N_LEO * np.sqrt(3.0 * (ix - iz) / iy), roll_yaw])
    poles = model.poles()
    assert np.max(np.abs(poles.real)) < 1e-12 * N_LEO
    assert np.max(np.abs(np.sort(poles.imag[poles.imag > 0]) / expected - 1.0)) < 1e-12


def test_the_rigid_body_takes_a_torque_through_its_inertia():
    """At the aligned state a torque about a body axis accelerates its Euler angle by τ / J,
    the coupling torque and the external one alike, and θ̈ feeds it through."""
    attitude = attitude_at(N_LEO)
    model = attitude.linear_model()
    inverse = np.diag(1.0 / attitude.principal_moments)
    for block in (model.B[3:, :3], model.B[3:, 3:], model.D[6:, :3], model.D[6:, 3:]):
        assert np.allclose(block, inverse, rtol=1e-12, atol=1e-12 / 1e12)
    assert model.inputs == tuple(f"torque_{ax}" for ax in "xyz") + tuple(
        f"external_torque_{ax}" for ax in "xyz")


@pytest.fixture(scope="module")
def structure():
    """A 6 × 5 panel at LEO (more than 64 DOFs: the modes take ARPACK's path) at its static
    equilibrium under δT = −0.3 K, every tether still taut."""
    s = Structure(nx=6, ny=5)
    s.set_inputs(orbit_rate=N_LEO, temperature_difference=-0.3)
    s.initialize(0.0)
    return s


def test_the_panel_columns_are_finite_differences_of_its_equations(structure):
    """B, C and D of the panel rows against central differences of the component's own
    functions: δ̈ = M̃⁻¹ (load − C δ̇ − K δ) (``PanelDynamics.acceleration``) and the outputs
    of a state (``PanelDynamics.outputs``: torque, w, tension). The rows are linear while no
    tether changes state, so the differences are exact but for round-off: 1e-7 of each row's
    largest entry (the probes perturb w by at most 1e-6 of its smallest |w|; a torque of
    ~1e9 N m from sums of ~1e12 N m terms leaves 1e-9 of them)."""
    dyn, state = structure.dynamics, structure.state
    model = structure.linear_model()
    n = state.d.size
    names = {k: i for i, k in enumerate(structure.outputs().keys())}
    wanted = [names[o] for o in model.outputs]

    def response(d, v, inputs):
        theta = [np.array([inputs[f"{a}{s}"] for a in AXES]) for s in ("", "_rate",
                                                                      "_acceleration")]
        load = dyn.external_load(inputs["temperature_difference"], *theta)
        a = dyn.acceleration(d, v, load)
        flat = dyn.outputs(type(state)(d, v, a), theta[0], theta[1],
                           inputs["temperature_difference"])
        return a, flat[wanted]

    base = dict(structure.inputs)
    probe = 1e-6 * np.min(np.abs(state.d[dyn.tether_dofs]))
    columns = {"B": [], "D": [], "A": [], "C": []}
    for name in model.inputs:
        step = 1e-3 if name == "temperature_difference" else 1e-9
        hi, lo = dict(base, **{name: base[name] + step}), dict(base, **{name: base[name] - step})
        (a1, y1), (a0, y0) = response(state.d, state.v, hi), response(state.d, state.v, lo)
        columns["B"].append((a1 - a0) / (2 * step))
        columns["D"].append((y1 - y0) / (2 * step))
    probed = list(dyn.tether_dofs[:3]) + [1, n - 1]
    for d_step, v_step in ((probe, 0.0), (0.0, probe)):
        for j in probed:
            e = np.zeros(n)
            e[j] = 1.0
            (a1, y1) = response(state.d + d_step * e, state.v + v_step * e, base)
            (a0, y0) = response(state.d - d_step * e, state.v - v_step * e, base)
            columns["A"].append((a1 - a0) / (2 * probe))
            columns["C"].append((y1 - y0) / (2 * probe))
    rows = probed + [n + j for j in probed]
    for key, linear in (("B", model.B[n:]), ("D", model.D), ("A", model.A[n:, rows]),
                        ("C", model.C[:, rows])):
        numeric = np.column_stack(columns[key])
        scale = np.max(np.abs(linear), axis=1, keepdims=True) + 1e-300
        assert np.max(np.abs(numeric - linear) / scale) < 1e-7, key


def coupled(structure_parameters: dict, delta_T: float = 0.0):
    """The Attitude and the Structure at LEO, initialised as one system, joined."""
    structure = Structure(**structure_parameters)
    attitude = attitude_at(N_LEO, **dict(zip(("Ixx", "Iyy", "Izz"),
                                             structure.params.rigid_inertia)))
    structure.set_inputs(orbit_rate=N_LEO, temperature_difference=delta_T,
                         **attitude.outputs(SIGNALS))
    structure.initialize(0.0)
    links = ([(f"Attitude.{s}", f"Structure.{s}") for s in SIGNALS]
             + [(f"Structure.torque_{ax}", f"Attitude.torque_{ax}") for ax in "xyz"])
    return system_model({"Attitude": attitude, "Structure": structure}, links), structure


def test_the_coupled_model_has_the_gyroscopic_frequencies():
    """A of the Attitude and the panel joined (the added-mass loop closed) has the gyroscopic
    natural frequencies of Eq. (2) (modes.py: ARPACK shift-invert on M, G, K), undamped
    (damping_ratio 0): the issue's bound, 1e-9 relative, for the 12 lowest."""
    model, structure = coupled({"nx": 6, "ny": 5, "damping_ratio": 0.0}, delta_T=-0.3)
    frame = structure.dynamics.model
    modes = natural_modes(frame, solve_equilibrium(frame, -0.3), "gyroscopic", 12)
    poles = model.poles()
    ours = np.sort(poles.imag[poles.imag > 0])[:12] / (2 * np.pi)
    theirs = np.array([m.frequency_Hz for m in modes])
    assert np.max(np.abs(poles.real)) < 1e-12 * np.max(np.abs(poles))
    assert np.max(np.abs(ours / theirs - 1.0)) < 1e-9
    assert model.inputs == ("Attitude.external_torque_x", "Attitude.external_torque_y",
                            "Attitude.external_torque_z", "Structure.temperature_difference")


@pytest.mark.slow
def test_the_paper_model_has_the_gyroscopic_frequencies():
    """The same on the paper's 15 × 14 panel at LEO (1446 states): 1e-9 (measured 1e-13)."""
    model, structure = coupled({"damping_ratio": 0.0})
    frame = structure.dynamics.model
    modes = natural_modes(frame, solve_equilibrium(frame, 0.0), "gyroscopic", 12)
    poles = np.linalg.eigvals(model.A)
    ours = np.sort(poles.imag[poles.imag > 0])[:12] / (2 * np.pi)
    theirs = np.array([m.frequency_Hz for m in modes])
    assert np.max(np.abs(ours / theirs - 1.0)) < 1e-9


def test_the_panel_damping_damps_the_first_bending_mode_at_its_ratio():
    """C = β (K_p + K_t), β = 2ζ1/ω1, while K = K_p + K_t − 3n² M̃: a pure panel mode of
    frequency ω1 (φᵀM̃φ = 1) has φᵀ(K_p + K_t)φ = ω1² + 3n², so its pole's damping ratio is
    −Re s/|s| = ζ1 (1 + 3n²/ω1²) (1.3 % above ζ1 on this small panel) — to the mode's small
    attitude share and the gyroscopic coupling, which the undamped ω1 leaves out: 1e-3
    (measured 6e-4)."""
    model, structure = coupled({"nx": 6, "ny": 5}, delta_T=-0.3)
    poles = model.poles()
    poles = poles[poles.imag > 0]
    first_bending = poles[np.argsort(poles.imag)][3]
    frame = structure.dynamics.model
    mode = [m for m in natural_modes(frame, solve_equilibrium(frame, -0.3), "undamped", 6)
            if m.label == "bending"][0]
    omega1 = 2 * np.pi * mode.frequency_Hz
    expected = structure.params.damping_ratio * (1.0 + 3.0 * N_LEO ** 2 / omega1 ** 2)
    assert abs(-first_bending.real / abs(first_bending) / expected - 1.0) < 1e-3
