"""The attitude controller (components/controller/) against closed forms: the sampled PD loop of
a rigid axis (the double integrator under a zero-order hold), its continuous design as the
sample period shrinks, the law stepped in time, the notch, the saturation."""
from __future__ import annotations

import numpy as np
import pytest

from components.attitude.model import Attitude
from components.controller.law import law_matrices
from components.controller.model import AttitudeController
from orchestrator.run.linearize import system_model

AXES = ("roll", "pitch", "yaw")
MOMENTS = np.array([1.2e13, 1.3e13, 3.7e12])      # [kg m²]
INERTIA = dict(zip(("Ixx", "Iyy", "Izz"), MOMENTS))
LINKS = ([(f"Attitude.{a}{s}", f"Controller.{a}{s}") for a in AXES for s in ("", "_rate")]
         + [(f"Controller.torque_{ax}", f"Attitude.external_torque_{ax}") for ax in "xyz"])


def closed_loop(**law) -> tuple[np.ndarray, AttitudeController]:
    """The poles z of a free rigid body (orbit rate 0: three double integrators) under the
    controller ``law``, from the joined linear models."""
    attitude = Attitude(**INERTIA)
    attitude.set_inputs(orbit_rate=0.0)
    attitude.initialize(0.0)
    controller = AttitudeController(**INERTIA, **law)
    controller.initialize(0.0)
    model = system_model({"Controller": controller, "Attitude": attitude}, LINKS)
    return np.linalg.eigvals(model.A), controller


def test_a_rigid_axis_under_sampled_pd_has_the_closed_form_poles():
    """Per axis θ_{k+1} = θ_k + T ω_k + T²/(2J) u_k, ω_{k+1} = ω_k + T u_k / J with
    u_k = −Kp θ_k − Kd ω_k: the poles solve z² − (2 − a − b) z + (1 + a − b) = 0 with
    a = Kp T²/(2J), b = Kd T / J. The joined models (the plant's zero-order hold by the
    matrix exponential) give them to round-off: 1e-12."""
    period = 20.0
    poles, controller = closed_loop(bandwidth=0.01, damping=0.7, sample_period=period)
    expected = []
    for j, (kp, kd, _) in zip(MOMENTS, controller.gains):
        a, b = kp * period ** 2 / (2 * j), kd * period / j
        expected += list(np.roots([1.0, -(2.0 - a - b), 1.0 + a - b]))
    key = lambda z: (round(z.real, 9), round(z.imag, 9))
    assert np.allclose(sorted(poles, key=key), sorted(expected, key=key), rtol=0, atol=1e-12)


def test_the_continuous_design_is_the_short_period_limit():
    """The gains place a rigid axis's poles at (s² + 2ζω_c s + ω_c²)(s + rω_c): the sampled
    loop's s = ln z / T tends to them as T → 0, with the hold's delay T/2 moving them by
    O(ω_c T) = 1e-3 here: 3e-3 relative."""
    w, zeta, r = 0.01, 0.6, 0.5
    period = 1e-3 / w
    z, _ = closed_loop(bandwidth=w, damping=zeta, integral_ratio=r, sample_period=period)
    s = np.log(z) / period
    one_axis = np.roots(np.polymul([1.0, 2 * zeta * w, w * w], [1.0, r * w]))
    distance = np.abs(s[:, None] - one_axis[None, :])
    assert np.max(distance.min(axis=1)) < 3e-3 * w
    assert np.all(np.sum(distance < 3e-3 * w, axis=0) == 3), "each closed-form pole thrice"


def test_the_law_stepped_in_time_follows_the_closed_form():
    """The component sampled every T with four communication steps a sample: its torque,
    held between samples, is −K M^k x0 of the closed loop M = Φ − ΓK of the rigid axes
    (exact zero-order hold), to 1e-12 of its first value."""
    period, h = 20.0, 5.0
    controller = AttitudeController(**INERTIA, bandwidth=0.01, sample_period=period)
    theta, rate = np.array([1e-3, -2e-3, 5e-4]), np.zeros(3)
    controller.set_inputs(**dict(zip(AXES, theta.tolist())))
    controller.initialize(0.0)
    kp, kd = controller.gains[:, 0], controller.gains[:, 1]
    expected_theta, expected_rate = theta.copy(), rate.copy()
    for k in range(40):
        u = -kp * expected_theta - kd * expected_rate          # the sample at k T
        torque = np.array([controller.outputs()[f"torque_{ax}"] for ax in "xyz"])
        assert np.max(np.abs(torque - u)) <= 1e-12 * np.max(np.abs(kp * 1e-3))
        for _ in range(4):                                     # held over the period
            theta, rate = theta + h * rate + h * h / 2 * torque / MOMENTS, \
                rate + h * torque / MOMENTS
            controller.set_inputs(**dict(zip(AXES, theta.tolist())),
                                  **{f"{a}_rate": x for a, x in zip(AXES, rate.tolist())})
            controller.step(controller.time, h)
        expected_theta, expected_rate = (expected_theta + period * expected_rate
                                         + period ** 2 / 2 * u / MOMENTS,
                                         expected_rate + period * u / MOMENTS)


def test_the_sampled_notch_has_no_gain_at_its_frequency():
    """Tustin's rule prewarped at ω puts the notch's zeros on e^{±iωT}: the law's gain from
    the angle error at ω is 0 (to round-off, 1e-12 of Kp), at DC it is −Kp, and a notch
    with ζ_z = ζ_p passes every frequency (gain Kp)."""
    period, w = 10.0, 0.2
    gains = [(4.0, 100.0, 0.0)] * 3

    def gain(law, omega):
        z = np.exp(1j * omega * period)
        n = law.A.shape[0]
        h = law.C @ np.linalg.solve(z * np.eye(n) - law.A, law.B) + law.D
        return abs(h[0, 0])

    law = law_matrices(gains, [(w, 0.0, 0.5)], period)
    assert gain(law, w) < 1e-12 * 4.0
    assert abs(gain(law, 0.0) - 4.0) < 1e-12 * 4.0
    flat = law_matrices(gains, [(w, 0.5, 0.5)], period)
    assert abs(gain(flat, 0.13) - 4.0) < 1e-12 * 4.0


def test_the_torque_saturates_and_the_integral_stops_winding_up():
    """An error a hundred times what max_torque allows: every axis at ±max_torque, the
    ``saturated`` count 3, and the integral state the same after ten saturated samples."""
    controller = AttitudeController(**INERTIA, bandwidth=0.01, integral_ratio=0.3,
                                    max_torque=1e3, sample_period=10.0)
    controller.set_inputs(roll=0.1, pitch=-0.1, yaw=0.1)
    controller.initialize(0.0)
    integral = controller.state[list(controller.law.integrators)].copy()
    for k in range(10):
        controller.step(10.0 * k, 10.0)
    out = controller.outputs()
    assert [out[f"torque_{ax}"] for ax in "xyz"] == [-1e3, 1e3, -1e3]
    assert out["saturated"] == 3
    assert np.array_equal(controller.state[list(controller.law.integrators)], integral)


@pytest.mark.parametrize("parameters, step, message", [
    ({"notch1_frequency": 0.5, "sample_period": 10.0}, None, "Nyquist"),
    ({"sample_period": 10.0}, 20.0, "longer than the sample_period"),
    ({"bandwidth": 0.0}, None, "bandwidth = 0.0"),
])
def test_bad_settings_are_named(parameters, step, message):
    with pytest.raises(ValueError, match=message):
        controller = AttitudeController(**parameters)
        controller.initialize(0.0)
        controller.step(0.0, step)
