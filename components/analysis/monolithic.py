"""The monolithic solve of the coupled system: Environment, Attitude and Structure components
coupled directly, one implicit Newmark step for the angles and the panel together.

Unknowns per step: θ̈ and δ̈ at its end. The panel rows are linear in θ̈,
    δ̈ = A₀ + B θ̈,  B = −S⁻¹ (M_δθ + γh G_δθ + βh² K_δθ),  S = M̃ + γh C + βh² K_δδ(taut),
so the coupling torque is affine in θ̈ and the attitude rows reduce to three nonlinear
equations θ̈ = F(θ(θ̈), θ̇(θ̈), τ(θ̈)), solved by Newton; the taut set is iterated around both
(``PanelDynamics.step_coupled``, compiled in ``components.structure.newmark_kernel``).
This is the fixed point that the iterative co-simulation converges to, which is what makes it
the reference for the FMU coupling (issue 4).
"""
from __future__ import annotations

import math

import numpy as np

from components.attitude.model import Attitude
from components.environment.model import Environment
from components.newmark import correct, predict
from components.structure.model import Structure

_AXES = ("roll", "pitch", "yaw")
_TORQUES = tuple(f"torque_{ax}" for ax in "xyz")
# the Structure's attitude inputs in the order of att.theta.T.ravel(): per axis θ, θ̇, θ̈
_SIGNALS = tuple(f"{a}{s}" for a in _AXES for s in ("", "_rate", "_acceleration"))
_INIT_PASSES = 100


class MonolithicSSPS:
    """The three components, stepped as one system; outputs keyed ``"Component.port"``."""

    def __init__(self, environment: Environment, attitude: Attitude, structure: Structure):
        self.environment, self.attitude, self.structure = environment, attitude, structure

    def initialize(self, t0: float = 0.0) -> None:
        """Consistent values at t0: Environment, then Attitude and Structure re-initialised in
        turn until the torque and the attitude accelerations stop changing (the added-mass
        loop; each pass contracts it by the panel's share of the rotary inertia, ~0.15)."""
        env, att, st = self.environment, self.attitude, self.structure
        env.initialize(t0)
        e = env.outputs()
        att.set_inputs(orbit_rate=e["orbit_rate"])
        st.set_inputs(orbit_rate=e["orbit_rate"],
                      temperature_difference=e["temperature_difference"])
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

    def outputs(self, names: dict[str, list[str]] | None = None) -> dict[str, dict]:
        """{component name: its outputs}; with ``names``, {component: those outputs} only."""
        components = {type(c).__name__: c
                      for c in (self.environment, self.attitude, self.structure)}
        if names is None:
            return {name: c.outputs() for name, c in components.items()}
        return {name: components[name].outputs(wanted) for name, wanted in names.items()}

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
        dyn = st.dynamics
        theta_p, rate_p = predict(*att.theta, h)
        st.state, settled, a_theta, torque = dyn.step_coupled(
            st.state, h, dyn.load(delta_T), theta_p, rate_p, att.principal_moments,
            att.inputs["orbit_rate"], att.theta[2])
        st.unsettled += not settled
        theta, rate = correct(theta_p, rate_p, a_theta, h)
        att.theta = np.array([theta, rate, a_theta])
        # values computed here are finite by construction: write the inputs without the port
        # checks, which would cost as much as the rest of the step
        att.inputs.update(zip(_TORQUES, torque.tolist()))
        st.inputs["temperature_difference"] = float(delta_T)
        st.inputs.update(zip(_SIGNALS, att.theta.T.ravel().tolist()))


def _attitude_signals(out: dict) -> dict:
    return {name: out[name] for name in _SIGNALS}


def _torques(out: dict) -> dict:
    return {f"torque_{ax}": out[f"torque_{ax}"] for ax in "xyz"}
