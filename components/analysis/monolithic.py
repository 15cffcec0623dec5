"""The monolithic solve of the coupled system: Environment, Attitude and Structure components
coupled directly, one implicit Newmark step for the angles and the panel together.

Unknowns per step: θ̈ and δ̈ at its end. The panel rows are linear in θ̈,
    δ̈ = A₀ + B θ̈,  B = −S⁻¹ (M_δθ + γh G_δθ + βh² K_δθ),  S = M̃ + γh C + βh² K_δδ(taut),
so the coupling torque is affine in θ̈ and the attitude rows reduce to three nonlinear
equations θ̈ = F(θ(θ̈), θ̇(θ̈), τ(θ̈)), solved by Newton; the taut set is iterated around both.
This is the fixed point that the iterative co-simulation converges to, which is what makes it
the reference for the FMU coupling (issue 4).
"""
from __future__ import annotations

import math
from collections import OrderedDict

import numpy as np

from components.attitude.dynamics import converged, euler_angle_accelerations
from components.attitude.model import Attitude
from components.environment.model import Environment
from components.newmark import BETA, GAMMA, correct, predict
from components.structure.dynamics import PanelState
from components.structure.model import Structure

_AXES = ("roll", "pitch", "yaw")
_NEWTON_MAX = 50
_CACHE_SIZE = 256
_INIT_PASSES = 100


class MonolithicSSPS:
    """The three components, stepped as one system; outputs keyed ``"Component.port"``."""

    def __init__(self, environment: Environment, attitude: Attitude, structure: Structure):
        self.environment, self.attitude, self.structure = environment, attitude, structure
        self._responses: OrderedDict[bytes, np.ndarray] = OrderedDict()   # key -> B

    def initialize(self, t0: float = 0.0) -> None:
        """Consistent values at t0: Environment, then Attitude and Structure re-initialised in
        turn until the torque and the attitude accelerations stop changing (the added-mass
        loop; each pass contracts it by the panel's share of the rotary inertia, ~0.15)."""
        env, att, st = self.environment, self.attitude, self.structure
        env.initialize(t0)
        e = env.outputs()
        att.set_inputs(orbit_rate=e["orbit_rate"])
        st.set_inputs(orbit_rate=e["orbit_rate"], temperature_difference=e["temperature_difference"])
        torque = None
        for _ in range(_INIT_PASSES):
            att.initialize(t0)
            st.set_inputs(**_attitude_signals(att.outputs()))
            st.initialize(t0)
            new = _torques(st.outputs())
            if new == torque:
                break
            torque = new
            att.set_inputs(**torque)

    def outputs(self) -> dict[str, dict]:
        """{component name: its outputs}."""
        return {type(c).__name__: c.outputs()
                for c in (self.environment, self.attitude, self.structure)}

    def step(self, t: float, h: float) -> None:
        """Advance all three from ``t`` to ``t + h`` [s] in equal coupled sub-steps."""
        env, att, st = self.environment, self.attitude, self.structure
        substeps = max(1, math.ceil(h / min(att.parameters["max_substep"], st.max_substep)
                                    - 1e-12))
        dT0 = env.outputs()["temperature_difference"]
        env.step(t, h)
        dT1 = env.outputs()["temperature_difference"]
        dt = h / substeps
        for k in range(1, substeps + 1):
            self._substep(dt, dT0 + (dT1 - dT0) * k / substeps)
        att.time = st.time = float(t) + float(h)
        st.previous_inputs = dict(st.inputs)

    def _substep(self, h: float, delta_T: float) -> None:
        att, st = self.attitude, self.structure
        dyn, state = st.dynamics, st.state
        n = att.inputs["orbit_rate"]
        theta_p, rate_p = predict(*att.theta, h)
        d_p, v_p = predict(state.d, state.v, state.a, h)
        coupling = dyn.mass_coupling + GAMMA * h * dyn.gyro_coupling \
            + BETA * h * h * dyn.stiff_coupling        # (N, 3)
        solved = {}

        def couple(solve, rhs, key):
            a0 = solve(rhs - dyn.gyro_coupling @ rate_p - dyn.stiff_coupling @ theta_p)
            b = self._response(key, lambda: -solve(coupling))

            def panel_torque(a_theta):
                a = a0 + b @ a_theta
                return dyn.coupling_torque(PanelState(*correct(d_p, v_p, a, h), a))

            # the torque is affine in θ̈: τ(θ̈) = τ₀ + T θ̈, three evaluations fix it
            tau0 = panel_torque(np.zeros(3))
            t_matrix = np.column_stack([panel_torque(e) - tau0 for e in np.eye(3)])

            def torque(a_theta):
                return tau0 + t_matrix @ a_theta

            solved["a_theta"] = a_theta = self._attitude_acceleration(
                theta_p, rate_p, h, torque, att.inertia, n, att.theta[2])
            solved["torque"] = torque(a_theta)
            return a0 + b @ a_theta

        st.state, settled = dyn.step(state, h, dyn.external_load(delta_T, *np.zeros((3, 3))),
                                     couple=couple)
        st.unsettled += not settled
        theta, rate = correct(theta_p, rate_p, solved["a_theta"], h)
        att.theta = np.array([theta, rate, solved["a_theta"]])
        # values computed here are finite by construction: write the inputs without the port
        # checks, which would cost as much as the rest of the step
        att.inputs.update({f"torque_{ax}": float(v) for ax, v in zip("xyz", solved["torque"])})
        st.inputs["temperature_difference"] = float(delta_T)
        st.inputs.update({f"{a}{suffix}": float(att.theta[row, i]) for i, a in enumerate(_AXES)
                          for row, suffix in enumerate(("", "_rate", "_acceleration"))})

    def _response(self, key: bytes, compute) -> np.ndarray:
        """B = −S⁻¹ (M_δθ + γh G_δθ + βh² K_δθ) of a (taut set, h), cached like S itself."""
        if key in self._responses:
            self._responses.move_to_end(key)
        else:
            self._responses[key] = compute()
            if len(self._responses) > _CACHE_SIZE:
                self._responses.popitem(last=False)
        return self._responses[key]

    @staticmethod
    def _attitude_acceleration(theta_p, rate_p, h, torque, inertia, n, start) -> np.ndarray:
        """Newton on R(a) = a − F(θ̃ + βh²a, θ̇̃ + γh a, τ(a)) from the last θ̈, with a
        finite-difference Jacobian (R is affine but for F's weak nonlinearity)."""
        def residual(a):
            return a - euler_angle_accelerations(*correct(theta_p, rate_p, a, h), inertia, n,
                                                 torque(a))

        a = np.array(start, dtype=float)
        r = residual(a)
        scale = max(np.max(np.abs(a)), np.max(np.abs(r)), n * n * 1e-9)
        jac = np.empty((3, 3))
        for i in range(3):
            step = np.zeros(3)
            step[i] = 1e-6 * scale
            jac[:, i] = (residual(a + step) - r) / step[i]
        last = np.inf
        for _ in range(_NEWTON_MAX):
            delta = np.linalg.solve(jac, r)
            a = a - delta
            r = residual(a)
            change = np.max(np.abs(delta))
            if converged(change, last, max(scale, np.max(np.abs(a)))):
                return a
            last = change
        raise ValueError(f"monolithic step h = {h!r} s: the attitude rows do not converge")


def _attitude_signals(out: dict) -> dict:
    return {f"{a}{s}": out[f"{a}{s}"] for a in _AXES for s in ("", "_rate", "_acceleration")}


def _torques(out: dict) -> dict:
    return {f"torque_{ax}": out[f"torque_{ax}"] for ax in "xyz"}
