"""Nonlinear rigid-body attitude dynamics relative to the orbital frame O (PHYSICS.md).

State x = [roll, pitch, yaw, omega_BI_B]: the 3-2-1 Euler angles of B relative to O [rad] and the
inertial angular velocity of B in B components [rad/s]. O rotates at omega_OI_O = (0, −n, 0)
(y_O is minus the orbit normal), so omega_BO_B = omega_BI_B − [BO] (0, −n, 0). Euler's equation

    J omega_dot = −omega × J omega + tau_gg + tau_ext,    tau_gg = 3 n² c3 × (J c3),

with c3 = [BO] e_z the nadir direction in B; the orbit is circular (n constant).
"""
from __future__ import annotations

import math

import numpy as np

from ..frames import (body_rate_from_euler321_rates, dcm_BO, euler321_accelerations,
                      euler321_rates_from_body_rate)


def gravity_gradient_torque(inertia: np.ndarray, c3: np.ndarray, orbit_rate: float) -> np.ndarray:
    """Gravity-gradient torque tau_gg = 3 n² c3 × (J c3) in B [N m].

    Parameters
    ----------
    inertia : ndarray, shape (3, 3)
        Inertia tensor J about the mass centre, B components [kg m²].
    c3 : ndarray, shape (3,)
        Unit vector to nadir in B [1].
    orbit_rate : float
        Orbital rate n [rad/s].
    """
    return 3.0 * orbit_rate ** 2 * np.cross(c3, inertia @ c3)


def frame_rate_B(dcm: np.ndarray, orbit_rate: float) -> np.ndarray:
    """omega_OI_B = [BO] (0, −n, 0): the orbital frame's inertial rate in B [rad/s]."""
    return -orbit_rate * dcm[:, 1]


def attitude_derivatives(x: np.ndarray, inertia: np.ndarray, orbit_rate: float,
                         torque_B: np.ndarray) -> np.ndarray:
    """dx/dt of the state x = [roll, pitch, yaw, omega_BI_B].

    Parameters
    ----------
    x : ndarray, shape (6,)
        Euler angles [rad] and omega_BI_B [rad/s].
    inertia : ndarray, shape (3, 3)
        J in B [kg m²].
    orbit_rate : float
        n [rad/s].
    torque_B : ndarray, shape (3,)
        External torque about the mass centre in B [N m].

    Returns
    -------
    ndarray, shape (6,)
        Euler-angle rates [rad/s] and omega_dot_BI_B [rad/s²].
    """
    euler, omega = x[:3], x[3:]
    dcm = dcm_BO(euler)
    omega_BO = omega - frame_rate_B(dcm, orbit_rate)
    torque = (gravity_gradient_torque(inertia, dcm[:, 2], orbit_rate) + torque_B
              - np.cross(omega, inertia @ omega))
    return np.concatenate((euler321_rates_from_body_rate(euler, omega_BO),
                           np.linalg.solve(inertia, torque)))


def euler_accelerations(x: np.ndarray, inertia: np.ndarray, orbit_rate: float,
                        torque_B: np.ndarray) -> np.ndarray:
    """Second derivatives of (roll, pitch, yaw) [rad/s²] at state x under ``torque_B`` [N m].

    With d[BO]/dt = −[omega_BO ×][BO] and n constant, omega_dot_BO_B = omega_dot_BI_B +
    omega_BO_B × omega_OI_B; ``frames.euler321_accelerations`` turns that into Euler terms.
    """
    euler, omega = x[:3], x[3:]
    dcm = dcm_BO(euler)
    omega_OI = frame_rate_B(dcm, orbit_rate)
    omega_BO = omega - omega_OI
    dx = attitude_derivatives(x, inertia, orbit_rate, torque_B)
    return euler321_accelerations(euler, dx[:3], dx[3:] + np.cross(omega_BO, omega_OI))


def state_from_euler_rates(euler, euler_rates, orbit_rate: float) -> np.ndarray:
    """State x [rad, rad/s] from Euler angles [rad] and Euler-angle rates [rad/s] relative to O."""
    euler = np.asarray(euler, dtype=float)
    omega = (body_rate_from_euler321_rates(euler, euler_rates)
             + frame_rate_B(dcm_BO(euler), orbit_rate))
    return np.concatenate((euler, omega))


def rk4_step(x: np.ndarray, dt: float, inertia: np.ndarray, orbit_rate: float,
             torque_B: np.ndarray) -> np.ndarray:
    """One classical fourth-order Runge–Kutta step of length ``dt`` [s] with constant inputs."""
    k1 = attitude_derivatives(x, inertia, orbit_rate, torque_B)
    k2 = attitude_derivatives(x + 0.5 * dt * k1, inertia, orbit_rate, torque_B)
    k3 = attitude_derivatives(x + 0.5 * dt * k2, inertia, orbit_rate, torque_B)
    k4 = attitude_derivatives(x + dt * k3, inertia, orbit_rate, torque_B)
    return x + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def propagate(x: np.ndarray, duration: float, max_substep: float, inertia: np.ndarray,
              orbit_rate: float, torque_B: np.ndarray) -> np.ndarray:
    """Advance x over ``duration`` [s] in ceil(duration / max_substep) equal RK4 substeps.

    The substep count depends only on the arguments, so equal inputs give bitwise equal results.
    """
    substeps = max(1, math.ceil(duration / max_substep))
    dt = duration / substeps
    for _ in range(substeps):
        x = rk4_step(x, dt, inertia, orbit_rate, torque_B)
    return x


def jacobi_integral(x: np.ndarray, inertia: np.ndarray, orbit_rate: float) -> float:
    """E = ½ omega_BOᵀ J omega_BO + (3/2) n² c3ᵀ J c3 − ½ n² c2ᵀ J c2 [J].

    Conserved by the torque-free motion in the uniformly rotating orbital frame; c2 = [BO] e_y.
    """
    dcm = dcm_BO(x[:3])
    omega_BO = x[3:] - frame_rate_B(dcm, orbit_rate)
    c2, c3 = dcm[:, 1], dcm[:, 2]
    n2 = orbit_rate ** 2
    return float(0.5 * omega_BO @ inertia @ omega_BO + 1.5 * n2 * c3 @ inertia @ c3
                 - 0.5 * n2 * c2 @ inertia @ c2)
