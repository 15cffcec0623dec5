"""3-2-1 Euler kinematics of B relative to O (components/frames.py)."""
import numpy as np
import pytest

from components.frames import (body_rate_from_euler321_rates, dcm_BO, euler321_accelerations,
                               euler321_rates_from_body_rate)

RNG = np.random.default_rng(20070401)
# angles well inside the 3-2-1 chart: |pitch| <= 1.4 rad keeps 1 / cos(pitch) <= 6
ANGLES = RNG.uniform([-np.pi, -1.4, -np.pi], [np.pi, 1.4, np.pi], size=(50, 3))


def test_dcm_is_a_proper_rotation():
    for euler in ANGLES:
        dcm = dcm_BO(euler)
        # three rotations of unit-norm rows: a few ulps of rounding, 1e-14 is ~50 ulps
        assert np.allclose(dcm @ dcm.T, np.eye(3), rtol=0, atol=1e-14), \
            f"[BO] not orthonormal at {euler}"
        assert abs(np.linalg.det(dcm) - 1.0) < 1e-14, f"det [BO] != +1 at {euler}"


def test_euler_rates_round_trip_through_body_rate():
    for euler in ANGLES:
        rates = RNG.normal(size=3) * 1e-3
        back = euler321_rates_from_body_rate(euler, body_rate_from_euler321_rates(euler, rates))
        # the inverse amplifies rounding by at most 1/cos(pitch) <= 6: 1e-14 of the rates is ample
        assert np.allclose(back, rates, rtol=0, atol=1e-14 * np.abs(rates).max()), \
            f"rates -> omega_BO_B -> rates differs at {euler}: {back} vs {rates}"


def test_small_angle_dcm_is_identity_minus_cross_matrix():
    eps = np.array([3e-5, -7e-5, 5e-5])
    cross = np.array([[0.0, -eps[2], eps[1]], [eps[2], 0.0, -eps[0]], [-eps[1], eps[0], 0.0]])
    error = np.abs(dcm_BO(eps) - (np.eye(3) - cross)).max()
    # the neglected terms are second order: each entry is bounded by |eps|^2
    assert error <= eps @ eps, f"[BO] - (I - [eps x]) = {error:.3e} exceeds |eps|^2"
    assert np.abs(dcm_BO(eps) - np.eye(3)).max() > 10 * error, \
        "the first-order term must dominate the residual (sign of [eps x])"


def test_euler_accelerations_match_the_derivative_of_the_body_rate():
    # analytic trajectory e(t); omega_dot_BO_B by a central difference of B(e(t)) e_dot(t)
    def euler(t):
        return np.array([0.3 * np.sin(t), 0.5 * np.cos(0.7 * t), 0.2 * t ** 2])

    def euler_rate(t):
        return np.array([0.3 * np.cos(t), -0.35 * np.sin(0.7 * t), 0.4 * t])

    def euler_acceleration(t):
        return np.array([-0.3 * np.sin(t), -0.245 * np.cos(0.7 * t), 0.4])

    t, dt = 0.8, 1e-5
    omega_dot = (body_rate_from_euler321_rates(euler(t + dt), euler_rate(t + dt))
                 - body_rate_from_euler321_rates(euler(t - dt), euler_rate(t - dt))) / (2 * dt)
    got = euler321_accelerations(euler(t), euler_rate(t), omega_dot)
    # central difference: truncation ~dt^2 = 1e-10, rounding ~eps/dt = 1e-11
    assert np.allclose(got, euler_acceleration(t), rtol=0, atol=1e-9), \
        f"Euler accelerations {got} vs analytic {euler_acceleration(t)}"


def test_singularity_is_rejected_with_a_clear_message():
    with pytest.raises(ValueError, match="singularity"):
        euler321_rates_from_body_rate([0.1, np.pi / 2, 0.2], [1e-3, 0.0, 0.0])
