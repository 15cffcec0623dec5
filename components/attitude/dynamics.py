"""Nonlinear rigid-body attitude dynamics relative to the orbital frame O (docs/physics.md).

Integrated as a second-order ODE θ̈ = F(θ, θ̇, τ) in the 3-2-1 Euler angles θ of B relative to
O (``newmark_substeps``); the rigid-body state x = [roll, pitch, yaw, omega_BI_B] (angles [rad],
inertial angular velocity of B in B components [rad/s]) serves the Jacobi integral. O rotates at omega_OI_O = (0, −n, 0)
(y_O is minus the orbit normal), so omega_BO_B = omega_BI_B − [BO] (0, −n, 0). Euler's equation

    J omega_dot = −omega × J omega + tau_gg + tau_ext,    tau_gg = 3 n² c3 × (J c3),

with c3 = [BO] e_z the nadir direction in B; the orbit is circular (n constant).
"""
from __future__ import annotations

import math

import numpy as np

from ..frames import SINGULAR_COS_PITCH, body_rate_from_euler321_rates, dcm_BO
from ..kernel_cache import kernel
from ..newmark import BETA, GAMMA, correct, predict


def frame_rate_B(dcm: np.ndarray, orbit_rate: float) -> np.ndarray:
    """omega_OI_B = [BO] (0, −n, 0): the orbital frame's inertial rate in B [rad/s]."""
    return -orbit_rate * dcm[:, 1]


def state_from_euler_rates(euler, euler_rates, orbit_rate: float) -> np.ndarray:
    """State x [rad, rad/s] from Euler angles [rad] and Euler-angle rates [rad/s] relative to O."""
    euler = np.asarray(euler, dtype=float)
    omega = (body_rate_from_euler321_rates(euler, euler_rates)
             + frame_rate_B(dcm_BO(euler), orbit_rate))
    return np.concatenate((euler, omega))


@kernel
def euler_equation(wx: float, wy: float, wz: float, c3, inertia_diag, orbit_rate: float,
                   torque_B) -> tuple[float, float, float]:
    """ω̇_BI [rad/s²] from Euler's equation J ω̇ = 3n² c3 × J c3 + τ − ω × J ω, principal J.

    ω = (wx, wy, wz) [rad/s] inertial body rate, c3 nadir in B, ``inertia_diag`` [kg m²],
    τ [N m] in B. On scalars: it is the inner loop of both attitude integrators.
    """
    jx, jy, jz = inertia_diag
    g = 3.0 * orbit_rate * orbit_rate
    return ((g * (jz - jy) * c3[1] * c3[2] + torque_B[0] - (jz - jy) * wy * wz) / jx,
            (g * (jx - jz) * c3[2] * c3[0] + torque_B[1] - (jx - jz) * wz * wx) / jy,
            (g * (jy - jx) * c3[0] * c3[1] + torque_B[2] - (jy - jx) * wx * wy) / jz)


def euler_angle_accelerations(euler, euler_rates, inertia: np.ndarray, orbit_rate: float,
                              torque_B) -> np.ndarray:
    """θ̈ = F(θ, θ̇, τ) [rad/s²]: Euler's equation as a second-order ODE in 3-2-1 angles.

    ω_BO = E(θ) θ̇, ω_OI = −n c2, ω = ω_BO + ω_OI; J ω̇ = τ_gg + τ − ω × J ω;
    ω̇_BO = ω̇ + ω_BO × ω_OI (n constant); θ̈ = E⁻¹ (ω̇_BO − Ė θ̇). Principal axes (J diagonal).
    ValueError at the 3-2-1 singularity |cos pitch| < 1e-6.
    """
    acc = angle_accelerations(np.asarray(euler, dtype=float),
                              np.asarray(euler_rates, dtype=float), inertia[0, 0], inertia[1, 1],
                              inertia[2, 2], float(orbit_rate), np.asarray(torque_B, dtype=float))
    if np.isnan(acc[0]):
        raise ValueError(f"pitch = {euler[1]!r} rad: 3-2-1 Euler angles are singular at ±π/2")
    return acc


@kernel
def _orbital_frame_in_B(euler, euler_rates):
    """(c2, c3, ω_BO): columns 2 and 3 of [BO] = R1(roll) R2(pitch) R3(yaw) [1] and
    ω_BO = E(θ) θ̇ [rad/s] in B, on scalars."""
    roll, pitch, yaw = euler
    droll, dpitch, dyaw = euler_rates
    sr, cr, sp, cp = math.sin(roll), math.cos(roll), math.sin(pitch), math.cos(pitch)
    sy, cy = math.sin(yaw), math.cos(yaw)
    c2 = (cp * sy, cr * cy + sr * sp * sy, -sr * cy + cr * sp * sy)
    c3 = (-sp, sr * cp, cr * cp)
    return c2, c3, (droll - dyaw * sp, dpitch * cr + dyaw * sr * cp,
                    -dpitch * sr + dyaw * cr * cp)


@kernel
def torque_power(euler, euler_rates, torque_B) -> float:
    """ω_BO · τ [W]: the rate at which a torque τ [N m] in B changes the Jacobi integral,
    ω_BO = E(θ) θ̇ the body's rate relative to O."""
    _, _, (bx, by, bz) = _orbital_frame_in_B(euler, euler_rates)
    return bx * torque_B[0] + by * torque_B[1] + bz * torque_B[2]


@kernel
def _jacobi(c2, c3, omega_bo, jx, jy, jz, orbit_rate) -> float:
    """E = ½ ω_BOᵀ J ω_BO + (3/2) n² c3ᵀ J c3 − ½ n² c2ᵀ J c2 [J], principal J."""
    n2 = orbit_rate * orbit_rate
    bx, by, bz = omega_bo
    return (0.5 * (jx * bx * bx + jy * by * by + jz * bz * bz)
            + 1.5 * n2 * (jx * c3[0] ** 2 + jy * c3[1] ** 2 + jz * c3[2] ** 2)
            - 0.5 * n2 * (jx * c2[0] ** 2 + jy * c2[1] ** 2 + jz * c2[2] ** 2))


@kernel
def attitude_invariants(euler, euler_rates, jx, jy, jz, orbit_rate) -> np.ndarray:
    """(Jacobi integral [J], J ω_BI (3) [N m s]) of the angles θ [rad] and rates θ̇ [rad/s]:
    the Attitude's energy and angular momentum outputs, compiled (they are read every step)."""
    c2, c3, omega_bo = _orbital_frame_in_B(euler, euler_rates)
    n = orbit_rate
    out = np.empty(4)
    out[0] = _jacobi(c2, c3, omega_bo, jx, jy, jz, n)
    out[1] = jx * (omega_bo[0] - n * c2[0])       # ω_BI = ω_BO + ω_OI, ω_OI = −n c2
    out[2] = jy * (omega_bo[1] - n * c2[1])
    out[3] = jz * (omega_bo[2] - n * c2[2])
    return out


@kernel
def angle_accelerations(euler, euler_rates, jx, jy, jz, orbit_rate, torque_B):
    """``euler_angle_accelerations`` compiled, on scalars (the inner loop of every attitude
    step); NaN at the 3-2-1 singularity."""
    roll, pitch, yaw = euler
    droll, dpitch, dyaw = euler_rates
    sr, cr, sp, cp = math.sin(roll), math.cos(roll), math.sin(pitch), math.cos(pitch)
    c2, c3, (bx, by, bz) = _orbital_frame_in_B(euler, euler_rates)
    n = orbit_rate
    ox, oy, oz = -n * c2[0], -n * c2[1], -n * c2[2]
    wx, wy, wz = bx + ox, by + oy, bz + oz
    dwx, dwy, dwz = euler_equation(wx, wy, wz, c3, (jx, jy, jz), n, torque_B)
    # ω̇_BO − Ė θ̇
    rx = dwx + (by * oz - bz * oy) + dyaw * cp * dpitch
    ry = (dwy + (bz * ox - bx * oz) + dpitch * sr * droll
          - dyaw * (cr * cp * droll - sr * sp * dpitch))
    rz = (dwz + (bx * oy - by * ox) + dpitch * cr * droll
          + dyaw * (sr * cp * droll + cr * sp * dpitch))
    if abs(cp) < SINGULAR_COS_PITCH:
        return np.full(3, np.nan)
    ddyaw = (ry * sr + rz * cr) / cp
    return np.array([rx + ddyaw * sp, ry * cr - rz * sr, ddyaw])


_FIXED_POINT_MAX = 100
_TOLERANCE = 1e-13            # relative change of θ̈ that ends an implicit iteration
_FLOOR = 1e-10                # below this, a change that stops shrinking is round-off


@kernel
def converged(change: float, last: float, scale: float) -> bool:
    """End of an implicit iteration on θ̈: the change is below 1e-13 of ``scale`` [rad/s²],
    or it no longer shrinks while below 1e-10 of it (the round-off floor of F)."""
    return change <= _TOLERANCE * scale or (change >= last and change <= _FLOOR * scale)


def raise_for_status(status: int, dt: float) -> None:
    """ValueError for an attitude step of sub-steps ``dt`` [s] that failed, naming why."""
    if status == SINGULAR:
        raise ValueError("attitude step reaches pitch = ±π/2, where 3-2-1 Euler angles are "
                         "singular")
    if status == DIVERGED:
        raise ValueError(f"attitude step dt = {dt!r} s too long: the implicit iteration does "
                         f"not converge (use a smaller max_substep)")


# status of a compiled attitude iteration
CONVERGED, SINGULAR, DIVERGED = 0, 1, 2


@kernel
def _newmark_step(euler, rates, accelerations, dt, jx, jy, jz, orbit_rate, torque_B):
    """One implicit Newmark step of ``dt`` [s]: θ̈ at the end of the step satisfies
    θ̈ = F(θ, θ̇, τ) there, with τ [N m] the torque at the step's end; (θ, θ̇, θ̈, status).

    Solved by fixed-point iteration on θ̈, which contracts by about γ n dt + β (ω dt)² (≈ 3e-3
    at 5 s); it ends when the change is below 1e-13 of θ̈, or has stopped shrinking at the
    round-off floor; a step too long to contract is DIVERGED, the 3-2-1 singularity SINGULAR.
    """
    theta_p, rate_p = predict(euler, rates, accelerations, dt)
    a = accelerations.copy()
    scale = np.max(np.abs(a)) + orbit_rate ** 2 * 1e-12
    last = np.inf
    for _ in range(_FIXED_POINT_MAX):
        theta, rate = correct(theta_p, rate_p, a, dt)
        a_new = angle_accelerations(theta, rate, jx, jy, jz, orbit_rate, torque_B)
        if np.isnan(a_new[0]):
            return theta, rate, a, SINGULAR
        change = np.max(np.abs(a_new - a))
        a = a_new
        scale = max(scale, np.max(np.abs(a)))
        if converged(change, last, scale):
            theta, rate = correct(theta_p, rate_p, a, dt)
            return theta, rate, a, CONVERGED
        last = change
    return theta_p, rate_p, a, DIVERGED


def jacobi_integral(x: np.ndarray, inertia: np.ndarray, orbit_rate: float) -> float:
    """E = ½ omega_BOᵀ J omega_BO + (3/2) n² c3ᵀ J c3 − ½ n² c2ᵀ J c2 [J] of the state x.

    Conserved by the torque-free motion in the uniformly rotating orbital frame; c2 = [BO] e_y.
    Principal axes: ValueError if ``inertia`` [kg m²] is not diagonal.
    """
    inertia = np.asarray(inertia, dtype=float)
    if np.any(inertia != np.diag(np.diag(inertia))):
        raise ValueError("jacobi_integral: the inertia must be principal (diagonal)")
    dcm = dcm_BO(x[:3])
    omega_BO = x[3:] - frame_rate_B(dcm, orbit_rate)
    return float(_jacobi(dcm[:, 1].copy(), dcm[:, 2].copy(), omega_BO, *np.diag(inertia),
                         orbit_rate))


_NEWTON_MAX = 50


@kernel
def coupled_attitude_acceleration(theta_p, rate_p, h, tau0, t_matrix, jx, jy, jz, n, start):
    """θ̈ [rad/s²] at the end of a Newmark step of ``h`` [s] under a torque affine in it,
    τ = τ₀ + T θ̈ [N m] (the panel's, in the monolithic solve): Newton on
    R(a) = a − F(θ̃ + βh²a, θ̇̃ + γh a, τ₀ + T a) from the last θ̈ ``start``, with a
    finite-difference Jacobian (R is affine but for F's weak nonlinearity); (θ̈, status)."""
    a = start.copy()
    theta, rate = correct(theta_p, rate_p, a, h)
    f = angle_accelerations(theta, rate, jx, jy, jz, n, tau0 + t_matrix @ a)
    if np.isnan(f[0]):
        return a, SINGULAR
    r = a - f
    scale = max(np.max(np.abs(a)), np.max(np.abs(r)), n * n * 1e-9)
    jac = np.empty((3, 3))
    for i in range(3):
        a_i = a.copy()
        a_i[i] += 1e-6 * scale
        theta, rate = correct(theta_p, rate_p, a_i, h)
        r_i = a_i - angle_accelerations(theta, rate, jx, jy, jz, n, tau0 + t_matrix @ a_i)
        jac[:, i] = (r_i - r) / (a_i[i] - a[i])
    last = np.inf
    for _ in range(_NEWTON_MAX):
        delta = np.linalg.solve(jac, r)
        a = a - delta
        theta, rate = correct(theta_p, rate_p, a, h)
        f = angle_accelerations(theta, rate, jx, jy, jz, n, tau0 + t_matrix @ a)
        if np.isnan(f[0]):
            return a, SINGULAR
        r = a - f
        change = np.max(np.abs(delta))
        if converged(change, last, max(scale, np.max(np.abs(a)))):
            return a, CONVERGED
        last = change
    return a, DIVERGED


@kernel
def newmark_substeps(euler, rates, accelerations, h, substeps, jx, jy, jz, orbit_rate,
                     torque_start, torque_end):
    """A step of ``h`` [s] in ``substeps`` equal Newmark sub-steps, the torque [N m] linear
    from ``torque_start`` to ``torque_end`` over it (as ``Attitude.step`` takes it);
    (θ, θ̇, θ̈, status)."""
    theta, rate, acc, status = euler, rates, accelerations, CONVERGED
    for k in range(1, substeps + 1):
        torque = torque_start + (torque_end - torque_start) * (k / substeps)
        theta, rate, acc, status = _newmark_step(theta, rate, acc, h / substeps, jx, jy, jz,
                                                 orbit_rate, torque)
        if status != CONVERGED:
            break
    return theta, rate, acc, status


_RESPONSE_PROBE = 1e-9     # [rad/s²]: the change of θ̈ a probe torque makes
_ANGLE_PROBE = 1e-7        # [rad]: central differences of F in θ (angles ~1e-2 rad)
_RATE_PROBE = 1e-9         # [rad/s]: and in θ̇ (rates ~1e-6 rad/s)


@kernel
def acceleration_jacobians(euler, rates, jx, jy, jz, orbit_rate, torque):
    """(∂F/∂θ, ∂F/∂θ̇, ∂F/∂τ) of θ̈ = F(θ, θ̇, τ) by central differences: F is affine in
    τ, and smooth in θ and θ̇ at the probes above (round-off ~1e-11 of each Jacobian)."""
    out = np.zeros((3, 3, 3))
    for k in range(3):
        for j in range(3):
            lo_e, hi_e, lo_r, hi_r = euler.copy(), euler.copy(), rates.copy(), rates.copy()
            lo_t, hi_t = torque.copy(), torque.copy()
            if k == 0:
                step = _ANGLE_PROBE
                lo_e[j] -= step
                hi_e[j] += step
            elif k == 1:
                step = _RATE_PROBE
                lo_r[j] -= step
                hi_r[j] += step
            else:
                step = (jx, jy, jz)[j] * _RESPONSE_PROBE
                lo_t[j] -= step
                hi_t[j] += step
            out[k, :, j] = (angle_accelerations(hi_e, hi_r, jx, jy, jz, orbit_rate, hi_t)
                            - angle_accelerations(lo_e, lo_r, jx, jy, jz, orbit_rate, lo_t)
                            ) / (2.0 * step)
    return out


@kernel
def step_response(euler, rates, accelerations, h, substeps, jx, jy, jz, orbit_rate,
                  torque_start, torque_end):
    """The end of a step of ``h`` [s] (``newmark_substeps``) with the torque held at
    ``torque_end``, and S = ∂θ̈_end/∂τ_end [rad/(s² N m)], its answer to a change of that
    torque: (θ, θ̇, θ̈, S, status).

    One sub-step: the Newmark residual R = a − F(θ̃ + βh²a, θ̇̃ + γha, τ) gives
    S = (I − βh² F_θ − γh F_v)⁻¹ F_τ at the end state. Several: S by central differences
    of the whole step, with probes of J × 1e-9 N m (a change of θ̈ of 1e-9 rad/s², against
    the fixed point's 1e-13 relative tolerance: S to about 1e-11)."""
    theta, rate, acc, status = newmark_substeps(euler, rates, accelerations, h, substeps, jx,
                                                jy, jz, orbit_rate, torque_start, torque_end)
    response = np.zeros((3, 3))
    if status != CONVERGED:
        return theta, rate, acc, response, status
    if substeps == 1:
        f_theta, f_rate, f_torque = acceleration_jacobians(theta, rate, jx, jy, jz,
                                                            orbit_rate, torque_end)
        system = np.eye(3) - BETA * h * h * f_theta - GAMMA * h * f_rate
        return theta, rate, acc, np.linalg.solve(system, f_torque), status
    moments = (jx, jy, jz)
    for j in range(3):
        probe = moments[j] * _RESPONSE_PROBE
        plus, minus = torque_end.copy(), torque_end.copy()
        plus[j] += probe
        minus[j] -= probe
        a_plus = newmark_substeps(euler, rates, accelerations, h, substeps, jx, jy, jz,
                                  orbit_rate, torque_start, plus)
        a_minus = newmark_substeps(euler, rates, accelerations, h, substeps, jx, jy, jz,
                                   orbit_rate, torque_start, minus)
        status = max(a_plus[3], a_minus[3])
        response[:, j] = (a_plus[2] - a_minus[2]) / (2.0 * probe)
    return theta, rate, acc, response, status
