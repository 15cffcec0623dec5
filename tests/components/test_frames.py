"""3-2-1 Euler kinematics of B relative to O (components/frames.py)."""
import numpy as np
import pytest

from components.frames import (body_rate_from_euler321_rates, dcm_BO,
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


def test_singularity_is_rejected_with_a_clear_message():
    with pytest.raises(ValueError, match="singularity"):
        euler321_rates_from_body_rate([0.1, np.pi / 2, 0.2], [1e-3, 0.0, 0.0])
