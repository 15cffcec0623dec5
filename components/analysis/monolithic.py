"""The monolithic solve of the coupled system: Environment, Attitude and Structure components
coupled directly, one implicit Newmark step for the angles and the panel together.

Unknowns per step: θ̈ and δ̈ at its end. The panel rows are linear in θ̈,
    δ̈ = A₀ + B θ̈,  B = −S⁻¹ (M_δθ + γh G_δθ + βh² K_δθ),  S = M̃ + γh C + βh² K_δδ(taut),
so the coupling torque is affine in θ̈ and the attitude rows reduce to three nonlinear
equations θ̈ = F(θ(θ̈), θ̇(θ̈), τ(θ̈)), solved by Newton; the taut set is iterated around both
(``newmark_kernel.panel_step``), and the time loop is compiled too
(``newmark_kernel.coupled_steps``).
This is the fixed point that the iterative co-simulation converges to, which is what makes it
the reference for the FMU coupling (issue 4).
"""
from __future__ import annotations

import math

import numpy as np

from components.attitude.model import Attitude
from components.environment.model import Environment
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
        self.recorded = 0       # points the last ``advance`` reached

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
        """{component name: its outputs} now; with ``names``, {component: those outputs}."""
        components = {type(c).__name__: c
                      for c in (self.environment, self.attitude, self.structure)}
        if names is None:
            return {name: c.outputs() for name, c in components.items()}
        return {name: components[name].outputs(wanted) for name, wanted in names.items()}

    def advance(self, k0: int, h: float, n: int) -> None:
        """Advance all three from communication point ``k0`` (t = k0 h) by ``n`` steps of
        ``h`` [s], each in equal coupled sub-steps, in one compiled loop
        (``PanelDynamics.run_coupled``). The outputs at every point reached are kept for
        ``recorded_outputs``; a step that fails raises ValueError, after the steps before it."""
        self.recorded = 0
        env, att, st = self.environment, self.attitude, self.structure
        substeps = max(1, math.ceil(h / min(att.parameters["max_substep"], st.max_substep)
                                    - 1e-12))
        delta_T = [env.outputs()["temperature_difference"]]
        self._environment = []
        for j in range(n):                     # δT is prescribed: the Environment goes first
            env.step((k0 + j) * h, h)
            self._environment.append(env.outputs())
            delta_T.append(self._environment[-1]["temperature_difference"])
        state, theta, records, done, error = st.dynamics.run_coupled(
            st.state, h, substeps, att.theta, att.principal_moments, att.inputs["orbit_rate"],
            np.array(delta_T))
        self._records, self._unsettled = records, st.unsettled
        if done:
            env.time = (k0 + done) * h
            att.theta, st.state = theta, state
            st.unsettled += int(records[3][-1])
            # values computed here are finite by construction: write the inputs without the
            # port checks
            att.inputs.update(zip(_TORQUES, records[2][-1].tolist()))
            att.torque_start = records[2][-1].copy()
            st.inputs["temperature_difference"] = float(delta_T[done])
            st.inputs.update(zip(_SIGNALS, theta.T.ravel().tolist()))
            att.time = st.time = float((k0 + done) * h)
            st.previous_inputs = dict(st.inputs)
        self.recorded = done
        if error is not None:
            env.time = (k0 + done) * h
            raise error

    def recorded_outputs(self, j: int, names: dict[str, list[str]]) -> dict[str, dict]:
        """{component: the outputs ``names``} at the j-th point of the last ``advance``."""
        flat, thetas, torques, unsettled = self._records
        out = {}
        for name, wanted in names.items():
            if name == "Environment":
                out[name] = {key: self._environment[j][key] for key in wanted}
            elif name == "Attitude":
                out[name] = self.attitude.outputs_of(thetas[j], wanted)
            else:
                out[name] = self.structure.outputs_of(
                    flat[j].tolist(), self._unsettled + int(unsettled[j]), wanted)
        return out


def _attitude_signals(out: dict) -> dict:
    return {name: out[name] for name in _SIGNALS}


def _torques(out: dict) -> dict:
    return {f"torque_{ax}": out[f"torque_{ax}"] for ax in "xyz"}
