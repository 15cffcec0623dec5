"""Structure component: the tethered panel of Eq. (2) driven by the attitude motion.

Inputs are the Euler angles with their rates and accelerations, the orbit rate and δT (and,
with ``radiation_pressure = "on"``, the Sun's direction and the shadow factor); the output is
the generalised force of the panel on the angles (the coupling torque, with the radiation
pressure's torque), plus the tether state for recording. Each communication step is split into Newmark sub-steps of at most
``max_substep``; the inputs are ramped linearly from their previous to their new values, which
for one sub-step means enforcing the equation at the end of the step with the new inputs.

Solar radiation pressure (``radiation_pressure``) is explicit in the panel's state: the load
(``PanelRadiationPressure``) of the Sun at the step's end (its inputs, where the equation is
enforced) on the panel as it is at the step's start — its deformation and its attitude, which
turns ŝ into B — acts, held, over the step: on δ, and on the angles through the ``torque_*``
outputs, which add it to the coupling torque. The lag is in what moves slowly (the attitude
turns by θ̇ h ~ 1e-5 rad a step), not in the Sun (n h ~ 1e-3 rad a step).
"""
from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np

from components.frames import dcm_BO
from components.linear import LinearModel
from components.structure.equilibrium import solve_equilibrium
from components.structure.modes import natural_modes, rayleigh_beta
from components.newmark import BETA, GAMMA
from components.orbit import DEFAULT_ALTITUDE, CircularOrbit
from components.ports import (RESPONSE_UNIT, SUBSTEP, Port, PortedComponent, Range,
                              parameter_ports)
from components.structure.dynamics import PanelDynamics, PanelState
from components.structure.floating_frame import FloatingFrameModel
from components.structure.linear import panel_linear_model
from components.structure.step_data import OUTPUT_SCALARS
from components.structure.params import PARAMETERS, StructureParams
from components.structure.radiation_pressure import (ALUMINIUM_FACE, CELL_FACE,
                                                     PanelRadiationPressure,
                                                     RadiationPressureLoad, SurfaceOptics)

_AXES = ("roll", "pitch", "yaw")
_ANGLE_INPUTS = tuple(tuple(f"{a}{s}" for a in _AXES) for s in ("", "_rate", "_acceleration"))
# the attitude inputs in the order of θ (3, 3) transposed and flattened: per axis θ, θ̇, θ̈
_SIGNALS = tuple(f"{a}{s}" for a in _AXES for s in ("", "_rate", "_acceleration"))
# the inputs the outputs depend on besides the state: θ, θ̇ (energy) and δT (load)
_OUTPUT_INPUTS = _ANGLE_INPUTS[0] + _ANGLE_INPUTS[1] + ("temperature_difference",)
_RESPONSE = tuple(f"attitude_response[{i},{j}]" for i in range(3) for j in range(3))
_PREVIEWED = tuple(f"previewed_torque_{ax}" for ax in "xyz")
_SOLVED = tuple(f"solved_{name}" for name in _SIGNALS)
_TORQUES = tuple(f"torque_{ax}" for ax in "xyz")
_SUN = ("sun_x", "sun_y", "sun_z")
_RADIATION = tuple(f"radiation_{q}_{ax}" for q in ("force", "torque") for ax in "xyz")
RADIATION_PRESSURE = ("off", "on")
_FRACTION = Range(0.0, 1.0)


@functools.cache
def port_table(nx: int = 15, ny: int = 14) -> tuple[Port, ...]:
    """Ports of a Structure on an nx × ny sub-panel grid (the w and tension fields depend on it)."""
    ports = parameter_ports(StructureParams, PARAMETERS) + [
        Port("max_substep", "parameter", "s", "Longest Newmark sub-step", 5.0, range=SUBSTEP),
        Port("radiation_pressure", "parameter", "", "Solar radiation pressure on the panel: "
             "'off' or 'on' (from the sun_* and shadow_factor inputs)", "off", "String",
             choices=RADIATION_PRESSURE),
        *(Port(f"{face}_{kind}_fraction", "parameter", "1", f"Fraction of the sunlight on the "
               f"{face} face ({where}) {what} (the rest is reflected diffusely)",
               getattr(optics, kind), range=_FRACTION)
          for face, where, optics in (("top", "cells, toward the bus", CELL_FACE),
                                      ("bottom", "toward +z_B", ALUMINIUM_FACE))
          for kind, what in (("absorbed", "absorbed"), ("specular", "reflected specularly"))),
        *(Port(a, "input", "rad", f"{a} angle (3-2-1, B relative to O)", 0.0) for a in _AXES),
        *(Port(f"{a}_rate", "input", "rad/s", f"{a} Euler-angle rate", 0.0) for a in _AXES),
        *(Port(f"{a}_acceleration", "input", "rad/s2", f"{a} Euler-angle acceleration", 0.0)
          for a in _AXES),
        Port("orbit_rate", "input", "rad/s", "Orbital rate n (fixed after initialisation)",
             CircularOrbit.from_altitude(DEFAULT_ALTITUDE).rate),
        Port("temperature_difference", "input", "K", "Panel delta_T = T_top - T_bottom", 0.0),
        *(Port(f"sun_{ax}", "input", "1", f"Unit vector toward the Sun, {ax}_O component "
               "(all 0: no Sun)", 0.0) for ax in "xyz"),
        Port("shadow_factor", "input", "1", "Unobscured fraction of the solar disc", 1.0,
             range=_FRACTION),
        *(Port(f"attitude_response[{i},{j}]", "input", RESPONSE_UNIT,
               f"d {_AXES[i]}_acceleration / d torque_{'xyz'[j]} of the attitude about the "
               "angle inputs: the step then solves the attitude's answer to its torque with "
               "the panel (all 0: the angle inputs are prescribed)", 0.0)
          for i in range(3) for j in range(3)),
        *(Port(f"previewed_torque_{ax}", "input", "N m", f"Coupling torque about {ax}_B the "
               "attitude's angle inputs were previewed with (with attitude_response)", 0.0)
          for ax in "xyz"),
        *(Port(f"torque_{ax}", "output", "N m",
               f"Coupling torque of the panel on the attitude about {ax}_B "
               "(generalised force on the Euler angles), radiation pressure included", 0.0)
          for ax in "xyz"),
        *(Port(f"radiation_force_{ax}", "output", "N", f"Solar radiation force on the panel "
               f"along {ax}_B, over the last step", 0.0) for ax in "xyz"),
        *(Port(f"radiation_torque_{ax}", "output", "N m", f"Solar radiation torque about the "
               f"mass centre, about {ax}_B, over the last step", 0.0)
          for ax in "xyz"),
        Port("max_tension", "output", "N", "Largest tether tension", 0.0),
        Port("slack_count", "output", "1", "Number of slack tethers", 0, "Integer"),
        Port("total_tether_force", "output", "N", "Sum of the vertical tether forces", 0.0),
        Port("unsettled_substeps", "output", "1", "Sub-steps whose taut set did not settle",
             0, "Integer"),
        Port("energy", "output", "J", "Panel part of the energy of Eq. (2) (deformation, "
             "its coupling with the angles, tidal and thermal work), 0 at the flat state", 0.0),
        *(Port(f"angular_momentum_{ax}", "output", "N m s",
               f"Relative angular momentum of the panel about {ax}_B", 0.0) for ax in "xyz"),
        Port("energy_dissipated", "output", "J", "Energy the structural damping has taken "
             "since t0", 0.0),
        Port("load_work", "output", "J", "Work the time-varying thermal load and the radiation "
             "pressure have put into the energy since t0 (with the damping's, the change of "
             "the system's energy)", 0.0),
        *(Port(f"solved_{a}{suffix}", "output", unit, f"{a} Euler-angle {what} at the "
               "step's end: the input, or with attitude_response the one the step solved", 0.0)
          for a in _AXES for suffix, unit, what in (("", "rad", "angle"),
                                                    ("_rate", "rad/s", "rate"),
                                                    ("_acceleration", "rad/s2", "acceleration"))),
    ]
    ports += [Port(f"x_node[{i}]", "output", "m", f"x of the tether nodes ({i}, j), from the "
                   "panel's centre", 0.0) for i in range(nx + 1)]
    ports += [Port(f"y_node[{j}]", "output", "m", f"y of the tether nodes (i, {j}), from the "
                   "panel's centre", 0.0) for j in range(ny + 1)]
    for i in range(nx + 1):
        for j in range(ny + 1):
            ports.append(Port(f"w[{i},{j}]", "output", "m",
                              f"Panel displacement toward the bus at tether node ({i},{j})", 0.0))
    for i in range(nx + 1):
        for j in range(ny + 1):
            ports.append(Port(f"tension[{i},{j}]", "output", "N",
                              f"Tension of the tether at node ({i},{j})", 0.0))
    return tuple(ports)


class Structure(PortedComponent):
    """Panel FEM + tethers under prescribed attitude motion, Newmark-integrated."""

    PORTS = port_table()
    port_parameters = ("nx", "ny")        # the fields' ports are named by the tether nodes
    port_table = staticmethod(port_table)
    # the monolithic solve (``components.coupled``) steps these rows with the attitude's
    coupling_role = "panel"

    def __init__(self, **parameters):
        super().__init__(**parameters)
        p = dict(self.parameters)
        self.max_substep = p.pop("max_substep")       # >= 1 ms: its port's range
        self.radiates = p.pop("radiation_pressure") == "on"
        self.optics = tuple(_optics(face, p.pop(f"{face}_absorbed_fraction"),
                                    p.pop(f"{face}_specular_fraction"))
                            for face in ("top", "bottom"))
        self.params = StructureParams(**p)
        self.radiation_model: PanelRadiationPressure | None = None
        self.radiation: RadiationPressureLoad | None = None   # over the last step (its start)
        self.dynamics: PanelDynamics | None = None
        self.static_key: tuple | None = None        # (n, θ, δT) of the equilibrium below
        self.equilibrium_d: np.ndarray | None = None
        self.state: PanelState | None = None
        self.previous_inputs: dict | None = None
        self.unsettled = 0
        self.dissipated = self.load_work = 0.0      # [J] since t0 (``energy_increments``)
        self._outputs_of: tuple | None = None       # (state, inputs, flat outputs) last computed
        self._nodes: dict[str, float] | None = None

    def _static_attrs(self) -> set[str]:
        return super()._static_attrs() | {"params", "dynamics", "max_substep", "static_key",
                                          "equilibrium_d", "radiates", "optics",
                                          "radiation_model"}

    def _cache_attrs(self) -> set[str]:
        return {"_outputs_of",          # keyed by the state object, which set_state replaces
                "_nodes"}               # of the parameters only

    def _angles(self, inputs: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(θ [rad], θ̇ [rad/s], θ̈ [rad/s²]) of ``inputs``."""
        return tuple(np.array([inputs[name] for name in names]) for names in _ANGLE_INPUTS)

    def _load(self, inputs: dict) -> np.ndarray:
        return self.dynamics.external_load(inputs["temperature_difference"],
                                           *self._angles(inputs))

    def initialize(self, t0: float = 0.0) -> None:
        """Build Eq. (2) at the input orbit rate; start at the static equilibrium (Table 2).

        Called again with the same orbit rate, angles and δT (a master iterating the inputs
        at t0), it keeps the model and the equilibrium and recomputes only δ̈(t0).
        """
        theta = self._angles(self.inputs)[0]
        key = (self.inputs["orbit_rate"], tuple(theta), self.inputs["temperature_difference"])
        if self.dynamics is None or key != self.static_key:
            model = FloatingFrameModel(self.params, self.inputs["orbit_rate"])
            eq = solve_equilibrium(model, self.inputs["temperature_difference"],
                                   attitude=theta)
            beta = rayleigh_beta(natural_modes(model, eq, "undamped", count=12),
                                 self.params.damping_ratio)
            self.dynamics, self.static_key = PanelDynamics(model, beta), key
            self.equilibrium_d = eq.x[3:].copy()
            if self.radiates:
                self.radiation_model = PanelRadiationPressure(model, *self.optics)
        d = self.equilibrium_d.copy()
        v = np.zeros_like(d)
        self.previous_inputs = dict(self.inputs)
        self.radiation = self.radiation_over_step(d, self.inputs)
        self.state = PanelState(d, v, self.dynamics.acceleration(
            d, v, self._with_radiation(self._load(self.inputs))))
        self.unsettled = 0
        self.dissipated = self.load_work = 0.0
        self.time = float(t0)

    def step(self, t: float, h: float) -> None:
        if self.dynamics is None:
            raise RuntimeError("Structure: call initialize(t0) before step")
        if not (math.isfinite(h) and h > 0.0):
            raise ValueError(f"step size h = {h!r} s: must be finite and > 0")
        n_model = self.dynamics.model.n
        if abs(self.inputs["orbit_rate"] - n_model) > 1e-12 * n_model:
            raise ValueError(f"orbit_rate = {self.inputs['orbit_rate']!r} rad/s changed after "
                             f"initialisation ({n_model!r} rad/s): the orbit is circular")
        substeps = max(1, math.ceil(h / self.max_substep - 1e-12))
        dt = h / substeps
        old, new = self.previous_inputs, self.inputs
        start = self.state
        self.radiation = self.radiation_over_step(start.d, new)
        delta_T = old["temperature_difference"]
        for k in range(1, substeps):
            s = k / substeps
            ramp = {name: (1.0 - s) * old[name] + s * new[name] for name in new}
            before = self.state
            self.state, settled = self.dynamics.step(self.state, dt,
                                                     self._with_radiation(self._load(ramp)))
            self.unsettled += not settled
            self._account(before, delta_T, ramp["temperature_difference"])
            delta_T = ramp["temperature_difference"]
        # the last sub-step ends at the new inputs: its outputs come with it
        response = np.array([new[name] for name in _RESPONSE]).reshape(3, 3)
        if substeps > 1 and np.any(response != 0.0):
            raise ValueError(f"attitude_response with {substeps} sub-steps of a {h!r} s step: "
                             "the attitude's answer is over the whole step (max_substep >= h)")
        before = self.state
        # the attitude answers its whole torque, the radiation's with the coupling's
        previewed = np.array([new[name] for name in _PREVIEWED]) - self._radiation_torque()
        self.state, settled, flat, delta = self.dynamics.step_with_outputs(
            self.state, dt, new["temperature_difference"], *self._angles(new),
            self._with_radiation(np.zeros_like(start.d)), response, previewed)
        self.unsettled += not settled
        self._account(before, delta_T, new["temperature_difference"])
        if np.any(delta != 0.0):          # the attitude the step solved becomes the inputs
            theta = np.array([new[name] for name in _SIGNALS]).reshape(3, 3).T
            theta += np.outer((BETA * h * h, GAMMA * h, 1.0), delta)
            new.update(zip(_SIGNALS, theta.T.ravel().tolist()))
        if self.radiation is not None:
            self.load_work += self.radiation.work(start.d, self.state.d, self._angles(old)[:2],
                                                  self._angles(new)[:2], h)
        inputs = tuple(new[name] for name in _OUTPUT_INPUTS)
        self._outputs_of = (self.state, inputs, flat.tolist())
        self.previous_inputs = dict(new)
        self.time = float(t) + float(h)

    def _account(self, before: PanelState, delta_T0: float, delta_T1: float) -> None:
        """Add the last step's dissipation and load work (``energy_increments``)."""
        dissipated, work = self.dynamics.energy_increments(before, self.state, delta_T0,
                                                           delta_T1)
        self.dissipated += dissipated
        self.load_work += work

    def radiation_over_step(self, d: np.ndarray, end: dict) -> RadiationPressureLoad | None:
        """The radiation pressure's load over a step from the panel displaced by ``d``
        [m, rad]: the Sun of the step's end (``end``'s ``sun_*`` [1] in O and
        ``shadow_factor`` [1]) seen from the attitude of its start (``previous_inputs``),
        or None when ``radiation_pressure`` is off."""
        if not self.radiates:
            return None
        inputs = self.previous_inputs
        sun = np.array([end[name] for name in _SUN])
        norm = float(np.linalg.norm(sun))
        if norm == 0.0:
            sun_B = sun                    # no Sun: no light on either face
        elif abs(norm - 1.0) > 1e-6:
            raise ValueError(f"sun_x, sun_y, sun_z = {sun.tolist()!r}: not a unit vector "
                             f"(|s| = {norm!r}) nor 0")
        else:
            sun_B = dcm_BO(self._angles(inputs)[0]) @ (sun / norm)
        return self.radiation_model.load(d, sun_B, end["shadow_factor"])

    def _with_radiation(self, load: np.ndarray) -> np.ndarray:
        """``load`` [N, N m] on δ plus the radiation pressure's over the step (if on)."""
        return load if self.radiation is None else load + self.radiation.panel_load

    def _radiation_torque(self) -> np.ndarray:
        """The radiation pressure's torque over the step [N m] (0 when off)."""
        return np.zeros(3) if self.radiation is None else self.radiation.torque

    def coupled_state(self) -> PanelState:
        """The panel state now, for a solver that steps these rows together with the
        attitude's (``dynamics`` holds their step data)."""
        if self.dynamics is None:
            raise RuntimeError("Structure: call initialize(t0) before a coupled step")
        return self.state

    def end_coupled_steps(self, t: float, state: PanelState, delta_T: float,
                          theta: np.ndarray, unsettled: int, dissipated: float,
                          load_work: float, radiation: RadiationPressureLoad | None = None,
                          held: dict | None = None) -> None:
        """Take the ``state`` a coupled solver reached at ``t`` [s] with the end-of-step
        inputs δT [K] and θ (3, 3) [rad, rad/s, rad/s²], ``unsettled`` more sub-steps whose
        taut set did not settle, the dissipation and load work [J] since t0, the
        ``radiation`` over the last step and the end-of-step values of the other inputs the
        solver ``held`` ({input: value}), as if ``step`` had got there."""
        self.state, self.radiation = state, radiation
        self.inputs.update(held or {})
        self.unsettled += int(unsettled)
        self.dissipated, self.load_work = float(dissipated), float(load_work)
        self.inputs["temperature_difference"] = float(delta_T)
        self.inputs.update(zip(_SIGNALS, np.asarray(theta, float).T.ravel().tolist()))
        self.previous_inputs = dict(self.inputs)
        self.time = float(t)

    def linear_model(self) -> LinearModel:
        """The panel rows linearised about the current state with its taut set held
        (``structure.linear``; after ``initialize``: the static equilibrium's), the operating
        point the state, the inputs and the outputs now."""
        if self.dynamics is None:
            raise RuntimeError("Structure: call initialize(t0) before linear_model")
        if self.radiates:
            raise ValueError("Structure: radiation_pressure = 'on': the radiation pressure's "
                             "load is not linearised")
        model = panel_linear_model(self.dynamics, self.dynamics.taut(self.state.d))
        values = self.outputs(model.outputs)
        return dataclasses.replace(model, x0=np.concatenate([self.state.d, self.state.v]),
                                   u0=[self.inputs[name] for name in model.inputs],
                                   y0=[values[name] for name in model.outputs],
                                   dx0=np.concatenate([self.state.v, self.state.a]))

    def outputs(self, names=None) -> dict:
        if self.dynamics is None:
            raise RuntimeError("Structure: call initialize(t0) before outputs")
        solved = [self.inputs[name] for name in _SIGNALS]
        return self.outputs_of(self._flat_outputs(), self.unsettled, names, solved,
                               (self.dissipated, self.load_work), self.radiation)

    def outputs_of(self, values: list[float], unsettled: int, names=None,
                   solved=(0.0,) * 9, energies=(0.0, 0.0),
                   radiation: RadiationPressureLoad | None = None) -> dict:
        """The outputs of the flat ``values`` of ``PanelDynamics.outputs``, the count of
        sub-steps that did not settle, the attitude the step ended with, ``solved``: per
        axis θ [rad], θ̇ [rad/s], θ̈ [rad/s²], ``energies``: the dissipation and the load
        work since t0 [J], and the ``radiation`` over the last step (a solver that steps the
        panel itself records them so)."""
        shape = self.dynamics.model.tethers.stiffness.shape
        extra = {"unsettled_substeps": int(unsettled), **dict(zip(_SOLVED, solved)),
                 "energy_dissipated": float(energies[0]), "load_work": float(energies[1])}
        if radiation is not None:
            index = self._output_index(shape)
            coupling = [values[index[name]] for name in _TORQUES]
            extra |= dict(zip(_TORQUES, (coupling + radiation.torque).tolist()))
            extra |= dict(zip(_RADIATION, np.concatenate((radiation.force,
                                                           radiation.torque)).tolist()))
        else:
            extra |= dict.fromkeys(_RADIATION, 0.0)
        nodes = self._node_outputs()
        if names is None:
            out = dict(zip(self._output_names(shape), values)) | extra | nodes
        else:                   # a few of 486: no dictionary of them all
            index = self._output_index(shape)
            out = {name: extra[name] if name in extra else
                   nodes[name] if name in nodes else values[index[name]] for name in names}
        if "slack_count" in out:
            out["slack_count"] = int(out["slack_count"])
        return out

    def _node_outputs(self) -> dict[str, float]:
        """``x_node[i]``, ``y_node[j]`` [m]: where the fields ``w[i,j]``, ``tension[i,j]``
        are, from the panel's centre (constant over a run)."""
        if self._nodes is None:
            x, y = self.dynamics.model.params.node_coordinates()
            self._nodes = ({f"x_node[{i}]": float(v) for i, v in enumerate(x)}
                           | {f"y_node[{j}]": float(v) for j, v in enumerate(y)})
        return self._nodes

    def _flat_outputs(self) -> list[float]:
        """``PanelDynamics.outputs`` of the current state and inputs, computed once for them
        (a master reads the outputs in several calls per step)."""
        inputs = tuple(self.inputs[name] for name in _OUTPUT_INPUTS)
        last = self._outputs_of
        if last is None or last[0] is not self.state or last[1] != inputs:
            theta, theta_dot = np.array(inputs[:3]), np.array(inputs[3:6])
            values = self.dynamics.outputs(self.state, theta, theta_dot, inputs[6]).tolist()
            last = self._outputs_of = (self.state, inputs, values)
        return last[2]

    @classmethod
    @functools.cache
    def _output_index(cls, shape: tuple[int, int]) -> dict[str, int]:
        """Each output's position in ``PanelDynamics.outputs``."""
        return {name: i for i, name in enumerate(cls._output_names(shape))}

    @staticmethod
    @functools.cache
    def _output_names(shape: tuple[int, int]) -> tuple[str, ...]:
        """Output names in the order of ``PanelDynamics.outputs`` (``OUTPUT_SCALARS``, then
        the w and tension fields row-major over the tether nodes)."""
        return OUTPUT_SCALARS + tuple(f"{q}[{i},{j}]" for q in ("w", "tension")
                                      for i in range(shape[0]) for j in range(shape[1]))


def _optics(face: str, absorbed: float, specular: float) -> SurfaceOptics:
    """The ``face``'s optics of its absorbed and specular fractions [1] (each in [0, 1], by
    their ports' ranges), the rest diffuse; ValueError naming both if they exceed 1."""
    if absorbed + specular > 1.0:
        raise ValueError(f"{face}_absorbed_fraction + {face}_specular_fraction = "
                         f"{absorbed!r} + {specular!r}: must be <= 1 (the rest is diffuse)")
    return SurfaceOptics(absorbed, specular, 1.0 - absorbed - specular)
