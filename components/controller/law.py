"""The sampled attitude control law: PID on each Euler angle, notch filters, saturation
(components/controller/README.md).

Per axis, with the error e = θ − θ_cmd [rad] and the measured rate θ̇ [rad/s] sampled every T:

    u_k = −Kp e_k − Kd θ̇_k − Ki s_k,   s_{k+1} = s_k + T e_k        (s: the error's integral)

then each notch N(s) = (s² + 2ζ_z ω s + ω²) / (s² + 2ζ_p ω s + ω²) in series, discretised by
Tustin's rule prewarped at ω (so that the sampled notch is exactly zero-gain, ζ_z = 0, at ω),
and the torque clipped to ±u_max. The gains place the closed-loop poles of a rigid axis of
inertia J: (s² + 2ζ ω_c s + ω_c²)(s + r ω_c) = s³ + (Kd s² + Kp s + Ki) / J, i.e.

    Kd = J (2ζ + r) ω_c,   Kp = J (1 + 2ζr) ω_c²,   Ki = J r ω_c³     (r = 0: PD)

— ω_c is the stated bandwidth. The law is one discrete state space (``LawMatrices``): the
component steps it and the linear model is it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def pid_gains(inertia: float, bandwidth: float, damping: float,
              integral_ratio: float) -> tuple[float, float, float]:
    """(Kp [N m/rad], Kd [N m s/rad], Ki [N m/(rad s)]) of a rigid axis of ``inertia`` [kg m²]
    at the ``bandwidth`` ω_c [rad/s], ``damping`` ζ and integral pole r ω_c (module docstring)."""
    w, z, r = bandwidth, damping, integral_ratio
    return inertia * (1.0 + 2.0 * z * r) * w * w, inertia * (2.0 * z + r) * w, \
        inertia * r * w ** 3


def notch(frequency: float, zero_damping: float, pole_damping: float, period: float):
    """The notch at ``frequency`` ω [rad/s] (module docstring) sampled every ``period`` T [s]:
    (A, B, C, D) of Tustin's rule s = K (z − 1)/(z + 1), K = 2/T, applied to the notch at the
    prewarped w = K tan(ωT/2), which puts the sampled notch's zeros exactly at e^{±iωT}; the
    biquad (b0 z² + b1 z + b2)/(z² + a1 z + a2) in controllable form. Written out, not taken
    from scipy.signal, which no component imports (components/linear.py says why).
    ValueError at or above the Nyquist frequency."""
    if frequency * period >= math.pi:
        raise ValueError(f"notch frequency {frequency!r} rad/s: at or above the Nyquist "
                         f"frequency pi / sample_period = {math.pi / period!r} rad/s")
    k = 2.0 / period
    w = k * math.tan(frequency * period / 2.0)

    def quadratic(zeta):          # K²(z − 1)² + 2ζwK(z² − 1) + w²(z + 1)², by powers of z
        return np.array([k * k + 2 * zeta * w * k + w * w, 2 * (w * w - k * k),
                         k * k - 2 * zeta * w * k + w * w])

    den = quadratic(pole_damping)
    b0, b1, b2 = quadratic(zero_damping) / den[0]
    a1, a2 = den[1:] / den[0]
    return (np.array([[-a1, -a2], [1.0, 0.0]]), np.array([[1.0], [0.0]]),
            np.array([[b1 - b0 * a1, b2 - b0 * a2]]), np.array([[b0]]))


def series(first: tuple, second: tuple) -> tuple:
    """(A, B, C, D) of ``second`` fed by ``first`` (discrete systems, first's states first)."""
    a1, b1, c1, d1 = first
    a2, b2, c2, d2 = second
    n1, n2 = a1.shape[0], a2.shape[0]
    a = np.block([[a1, np.zeros((n1, n2))], [b2 @ c1, a2]])
    return a, np.vstack([b1, b2 @ d1]), np.hstack([d2 @ c1, c2]), d2 @ d1


@dataclass(frozen=True)
class LawMatrices:
    """The three axes' law as one discrete system, period ``period`` [s]: inputs
    (e_roll, e_pitch, e_yaw [rad], θ̇_roll, θ̇_pitch, θ̇_yaw [rad/s]), outputs the unsaturated
    torques about x, y, z [N m]; ``integrators``: per axis the index of its integral state
    (−1: none), frozen while that axis saturates (anti-windup)."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    period: float
    integrators: tuple[int, int, int]
    state_names: tuple[str, ...]


def axis_law(gains: tuple[float, float, float], notches: list[tuple[float, float, float]],
             period: float) -> tuple[tuple, list[str]]:
    """One axis: the PID of ``gains`` (Kp, Kd, Ki) then the ``notches`` (ω [rad/s], ζ_z, ζ_p);
    ((A, B, C, D) with inputs (e, θ̇), its state names; the integral, if any, first)."""
    kp, kd, ki = gains
    if ki:
        law = (np.eye(1), np.array([[period, 0.0]]), np.array([[-ki]]),
               np.array([[-kp, -kd]]))
        names = ["integral"]
    else:
        law = (np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((1, 0)), np.array([[-kp, -kd]]))
        names = []
    for k, (w, zeta_z, zeta_p) in enumerate(notches, 1):
        law = series(law, notch(w, zeta_z, zeta_p, period))
        names += [f"notch{k}[0]", f"notch{k}[1]"]
    return law, names


def law_matrices(axis_gains: list[tuple[float, float, float]],
                 notches: list[tuple[float, float, float]], period: float) -> LawMatrices:
    """The three axes (roll, pitch, yaw: x, y, z) of ``axis_law``, block by block."""
    laws, names, integrators, offset = [], [], [], 0
    for axis, gains in zip(("roll", "pitch", "yaw"), axis_gains):
        law, own = axis_law(gains, notches, period)
        laws.append(law)
        names += [f"{axis}.{n}" for n in own]
        integrators.append(offset if gains[2] else -1)
        offset += len(own)
    n = offset
    a, b, c, d = np.zeros((n, n)), np.zeros((n, 6)), np.zeros((3, n)), np.zeros((3, 6))
    i = 0
    for k, (ak, bk, ck, dk) in enumerate(laws):
        m = ak.shape[0]
        a[i:i + m, i:i + m] = ak
        b[i:i + m, [k, k + 3]] = bk
        c[k, i:i + m] = ck[0]
        d[k, [k, k + 3]] = dk[0]
        i += m
    return LawMatrices(a, b, c, d, float(period), tuple(integrators), tuple(names))


def law_step(law: LawMatrices, state: np.ndarray, signals: np.ndarray, max_torque: float
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One sample: (torque clipped to ±``max_torque`` [N m], the next state, which axes
    saturate) of the law in ``state`` given the ``signals`` (e (3) [rad], θ̇ (3) [rad/s])."""
    torque = law.C @ state + law.D @ signals
    saturated = np.abs(torque) > max_torque
    following = law.A @ state + law.B @ signals
    for axis, index in enumerate(law.integrators):
        if index >= 0 and saturated[axis]:
            following[index] = state[index]
    return np.clip(torque, -max_torque, max_torque), following, saturated
