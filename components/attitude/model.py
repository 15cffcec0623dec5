"""Attitude component: rigid-body Euler angles relative to the orbital frame under a torque input."""
from __future__ import annotations

import functools
import math

import numpy as np

from ..orbit import DEFAULT_ALTITUDE, CircularOrbit
from ..ports import RESPONSE_UNIT, SUBSTEP, Port, PortedComponent, pick
from ..linear import LinearModel
from .dynamics import (CONVERGED, acceleration_jacobians, attitude_invariants,
                       euler_angle_accelerations, jacobi_integral, newmark_substeps,
                       raise_for_status, state_from_euler_rates, step_response, torque_power)

# default principal moments [kg m²]: the paper's system flat and aligned (Table 1: Ix = Ipx +
# μ_r l_v², Iy = Ipy + μ_r l_v², Iz = Ipx + Ipy, docs/physics.md); a scenario passes the inertia
# of its own structure
_IX, _IY, _IZ = 12477936288088.643, 12731686288088.643, 3683750000000.0
_LEO_RATE = CircularOrbit.from_altitude(DEFAULT_ALTITUDE).rate
# relative slack on the triangle inequality, so a flat lamina (Izz = Ixx + Iyy exactly in
# arithmetic) is not rejected for a rounding error
_TRIANGLE_SLACK = 1e-12
# |t - time| [s] relative to max(1, |t|) accepted as the same communication point
_TIME_TOLERANCE = 1e-9

_AXES = ("roll", "pitch", "yaw")
_TORQUES = tuple(f"torque_{ax}" for ax in "xyz")
_EXTERNAL_TORQUES = tuple(f"external_torque_{ax}" for ax in "xyz")


# the outputs of θ (3, 3) row-major: angles, rates, accelerations
_THETA_OUTPUTS = tuple(f"{a}{s}" for s in ("", "_rate", "_acceleration") for a in _AXES)
# the preview of the coming step, the interface of the strongly coupled scheme
_PREVIEW_THETA = tuple(f"preview.{name}" for name in _THETA_OUTPUTS)
_PREVIEW_TORQUE = tuple(f"preview.torque_{ax}" for ax in "xyz")
_PREVIEW_RESPONSE = tuple(f"preview.acceleration_per_torque[{i},{j}]"
                          for i in range(3) for j in range(3))
PREVIEW = frozenset(_PREVIEW_THETA + _PREVIEW_TORQUE + _PREVIEW_RESPONSE + ("preview.step",))
PREVIEW_PORTS = (
    Port("preview.step", "output", "s", "Length of the previewed step's sub-steps (the step is "
         "the last step's, before the first max_substep; one sub-step: the step)", 0.0),
    *(Port(name, "output", unit, f"{label} at the end of the coming step with the coupling "
           "torque held (the preview)", 0.0)
      for names, unit, label in ((_PREVIEW_THETA[:3], "rad", "Euler angle"),
                                 (_PREVIEW_THETA[3:6], "rad/s", "Euler-angle rate"),
                                 (_PREVIEW_THETA[6:], "rad/s2", "Euler-angle acceleration"))
      for name in names),
    *(Port(name, "output", "N m", f"Coupling torque about {ax}_B the preview holds", 0.0)
      for name, ax in zip(_PREVIEW_TORQUE, "xyz")),
    *(Port(name, "output", RESPONSE_UNIT, f"d {_AXES[k // 3]}_acceleration / d "
           f"torque_{'xyz'[k % 3]} at the end of the previewed step", 0.0)
      for k, name in enumerate(_PREVIEW_RESPONSE)),
)


class Attitude(PortedComponent):
    """3-2-1 Euler angles of the rigid system relative to O, driven by gravity gradient and torque.

    The state is (θ, θ̇, θ̈) in 3-2-1 Euler angles, integrated by implicit Newmark (average
    acceleration, the panel's scheme) in equal sub-steps of at most ``max_substep``, the
    equation enforced at the end of each sub-step; over a step the torque goes linearly from
    the previous step's (at ``initialize``: the initial input) to the current input, as the
    Structure ramps its inputs — with one sub-step, the torque at the step's end. The
    ``*_acceleration`` outputs are the state's θ̈ (no direct feedthrough of the inputs).
    """

    PORTS = (
        Port("Ixx", "parameter", "kg m2", "Principal moment of inertia about x_B (roll)", _IX),
        Port("Iyy", "parameter", "kg m2", "Principal moment of inertia about y_B (pitch)", _IY),
        Port("Izz", "parameter", "kg m2", "Principal moment of inertia about z_B (yaw)", _IZ),
        *(Port(f"{a}0", "parameter", "rad", f"Initial {a} angle (3-2-1, B relative to O)", 0.0)
          for a in _AXES),
        *(Port(f"{a}_rate0", "parameter", "rad/s", f"Initial {a} Euler-angle rate", 0.0)
          for a in _AXES),
        Port("max_substep", "parameter", "s", "Longest Newmark sub-step (1 s: 3e-7 rad of phase "
             "error over 10 LEO orbits, docs/strong_coupling.md)", 1.0, range=SUBSTEP),
        *(Port(f"torque_{ax}", "input", "N m", f"Coupling torque about {ax}_B", 0.0)
          for ax in "xyz"),
        *(Port(f"external_torque_{ax}", "input", "N m", f"External torque about {ax}_B "
               "(disturbance or control), added to the coupling torque", 0.0)
          for ax in "xyz"),
        Port("orbit_rate", "input", "rad/s", "Orbital rate n (start: 500 km LEO)", _LEO_RATE),
        # the angles and rates at t0 are parameters; energy and momentum add the orbit rate
        *(Port(a, "output", "rad", f"{a} angle (3-2-1, B relative to O)", 0.0, depends_on=())
          for a in _AXES),
        *(Port(f"{a}_rate", "output", "rad/s", f"{a} Euler-angle rate", 0.0, depends_on=())
          for a in _AXES),
        Port("energy", "output", "J", "Jacobi integral of the rigid attitude relative to the "
             "aligned state at rest", 0.0, depends_on=("orbit_rate",)),
        Port("external_work", "output", "J", "Work of the external torque since t0 "
             "(trapezoid over each step of omega_BO . torque)", 0.0, depends_on=()),
        *(Port(f"angular_momentum_{ax}", "output", "N m s",
               f"Inertial angular momentum J omega_BI about {ax}_B", 0.0,
               depends_on=("orbit_rate",)) for ax in "xyz"),
        *(Port(f"{a}_acceleration", "output", "rad/s2",
               f"{a} Euler-angle second derivative (end of the last step)", 0.0)
          for a in _AXES),
        *PREVIEW_PORTS,
    )
    # the monolithic solve (``components.coupled``) steps these Newmark rows with the panel's
    coupling_role = "rigid_body"

    def __init__(self, **parameters):
        super().__init__(**parameters)
        p = self.parameters
        moments = (p["Ixx"], p["Iyy"], p["Izz"])
        _check_inertia(moments)
        self.inertia = np.diag(moments)
        self.principal_moments = np.array(moments, dtype=float)   # (Jx, Jy, Jz) [kg m²]
        self.theta = None      # (3, 3): rows θ [rad], θ̇ [rad/s], θ̈ [rad/s²]
        self.torque_start = None  # (3,) [N m]: the torque at the start of the next step
        self._preview = None   # (key, values) of the last ``preview``
        self.external_work = 0.0  # [J] since t0
        self.external_start = None  # (3,) [N m]: the external torque at the next step's start
        self._last_step = None    # [s]: the length of the last step

    def _static_attrs(self) -> set[str]:
        return super()._static_attrs() | {"inertia", "principal_moments"}

    def _cache_attrs(self) -> set[str]:
        return {"_preview"}          # keyed by the state and inputs it was computed from

    def initialize(self, t0: float = 0.0) -> None:
        p = self.parameters
        euler = [p[f"{a}0"] for a in _AXES]
        rates = [p[f"{a}_rate0"] for a in _AXES]
        acc = euler_angle_accelerations(np.array(euler, float), np.array(rates, float),
                                        self.inertia, self._orbit_rate(), self._torque())
        self.theta = np.array([euler, rates, acc], dtype=float)
        self.torque_start, self.external_start = self._torque(), self._external()
        self.time, self._last_step, self.external_work = float(t0), None, 0.0

    @property
    def x(self) -> np.ndarray:
        """Rigid-body state [roll, pitch, yaw, omega_BI_B] [rad, rad/s]."""
        self._check_initialized()
        return state_from_euler_rates(self.theta[0], self.theta[1], self._orbit_rate())

    def _check_step(self, t: float, h: float) -> None:
        """A step must start where the state is and have a finite h > 0 [s]."""
        self._check_initialized()
        if abs(t - self.time) > _TIME_TOLERANCE * max(1.0, abs(t)):
            raise ValueError(f"step from t = {t!r} s, but the state is at {self.time!r} s")
        if not (math.isfinite(h) and h > 0.0):
            raise ValueError(f"step size h = {h!r} s: must be finite and > 0")

    def step(self, t: float, h: float) -> None:
        self._check_step(t, h)
        substeps = max(1, math.ceil(h / self.parameters["max_substep"] - 1e-12))
        end = self._torque()
        jx, jy, jz = self.principal_moments.tolist()
        theta, rate, acc, status = newmark_substeps(
            self.theta[0], self.theta[1], self.theta[2], float(h), substeps, jx, jy, jz,
            self._orbit_rate(), self.torque_start, end)
        raise_for_status(status, h / substeps)
        new, external = np.array([theta, rate, acc]), self._external()
        self.external_work += self._work(self.theta, new, self.external_start, external, h)
        self.theta, self.torque_start, self.external_start = new, end, external
        self.time, self._last_step = float(t) + float(h), float(h)

    def outputs(self, names=None) -> dict[str, float]:
        self._check_initialized()
        if names is None:
            return self.outputs_of(self.theta) | self.preview()
        wanted = [n for n in names if n in PREVIEW]
        out = self.outputs_of(self.theta, [n for n in names if n not in PREVIEW])
        return out | pick(self.preview(), wanted) if wanted else out

    def preview(self) -> dict[str, float]:
        """The coming step — as long as the last one, or ``max_substep`` before the first —
        with the coupling torque held: its end
        θ, θ̇, θ̈ and their answer S = ∂θ̈/∂τ [rad/(s² N m)] to the torque at the end
        (``dynamics.step_response``). A solver coupling the attitude to the panel in one pass
        gives these to the Structure (``attitude_response``), which solves the attitude's
        correction with its taut set. Computed once per state and inputs."""
        h = self._last_step or self.parameters["max_substep"]
        key = (self.time, h, self.theta.tobytes(), self.torque_start.tobytes(),
               self._torque().tobytes(), self._orbit_rate())
        if self._preview is None or self._preview[0] != key:
            substeps = max(1, math.ceil(h / self.parameters["max_substep"] - 1e-12))
            (jx, jy, jz), n = self.principal_moments.tolist(), self._orbit_rate()
            theta, rate, acc, response, status = step_response(
                self.theta[0], self.theta[1], self.theta[2], h, substeps, jx, jy, jz, n,
                self.torque_start, self._torque())
            values = dict(zip(_PREVIEW_THETA, np.concatenate((theta, rate, acc)).tolist()))
            values["preview.step"] = h / substeps
            values |= {name: self.inputs[name[len("preview."):]] for name in _PREVIEW_TORQUE}
            values |= dict(zip(_PREVIEW_RESPONSE, response.ravel().tolist()))
            if status != CONVERGED:       # no preview: a prescribed attitude to the panel
                values |= dict.fromkeys(_PREVIEW_RESPONSE, 0.0)
            self._preview = (key, values)
        return self._preview[1]

    def outputs_of(self, theta: np.ndarray, names=None, external_work: float | None = None
                   ) -> dict[str, float]:
        """The outputs of the angles ``theta`` (3, 3): θ [rad], θ̇ [rad/s], θ̈ [rad/s²] at the
        current inputs, and of the external torque's work [J] (default: now's) (a solver that
        steps the angles itself records them so)."""
        euler, rates = theta[0], theta[1]
        out = dict(zip(_THETA_OUTPUTS, theta.ravel().tolist()))
        out["external_work"] = self.external_work if external_work is None else external_work
        n, (jx, jy, jz) = self._orbit_rate(), self.principal_moments.tolist()
        energy, *momentum = attitude_invariants(euler, rates, jx, jy, jz, n).tolist()
        out["energy"] = energy - _rest_energy(n, jx, jy, jz)
        out.update(zip(("angular_momentum_x", "angular_momentum_y", "angular_momentum_z"),
                       momentum))
        return pick(out, names)

    def linear_model(self) -> LinearModel:
        """θ̈ = F(θ, θ̇, τ) linearised about the current state and inputs (docs/linearization.md
        §2): states θ [rad], θ̇ [rad/s]; inputs the coupling and the external torque [N m]
        (both enter as τ); outputs θ, θ̇ and θ̈ [rad/s²], which the torque feeds through.
        The orbit rate is held."""
        self._check_initialized()
        jx, jy, jz = self.principal_moments.tolist()
        f_theta, f_rate, f_torque = acceleration_jacobians(
            self.theta[0], self.theta[1], jx, jy, jz, self._orbit_rate(), self._torque())
        zero, eye = np.zeros((3, 3)), np.eye(3)
        a = np.block([[zero, eye], [f_theta, f_rate]])
        b = np.block([[zero, zero], [f_torque, f_torque]])
        c = np.block([[eye, zero], [zero, eye], [f_theta, f_rate]])
        d = np.block([[zero, zero], [zero, zero], [f_torque, f_torque]])
        states = _THETA_OUTPUTS[:6]
        inputs = _TORQUES + _EXTERNAL_TORQUES
        return LinearModel(a, b, c, d, states, inputs, _THETA_OUTPUTS,
                           x0=self.theta[:2].ravel(), u0=[self.inputs[n] for n in inputs],
                           y0=self.theta.ravel(), dx0=self.theta[1:].ravel())

    def _external(self) -> np.ndarray:
        """The external torque input now [N m]."""
        return np.array([self.inputs[name] for name in _EXTERNAL_TORQUES])

    @staticmethod
    def _work(before: np.ndarray, after: np.ndarray, start, end, h: float) -> float:
        """½ h (ω_BO·τ at the start + at the end) [J]: the trapezoid of the external torque's
        power over a step of ``h`` [s] between the states ``before`` and ``after`` (3, 3),
        the torque going from ``start`` to ``end`` [N m]."""
        return 0.5 * h * (torque_power(before[0], before[1], start)
                          + torque_power(after[0], after[1], end))

    def _torque(self) -> np.ndarray:
        """The torque on the body now [N m]: the coupling torque plus the external one."""
        inputs = self.inputs
        return (np.array([inputs[name] for name in _TORQUES])
                + np.array([inputs[name] for name in _EXTERNAL_TORQUES]))

    @property
    def orbit_rate(self) -> float:
        """The orbital rate n [rad/s] the rows are written in."""
        return self._orbit_rate()

    @property
    def max_substep(self) -> float:
        """The longest Newmark sub-step [s]."""
        return self.parameters["max_substep"]

    def coupled_state(self) -> np.ndarray:
        """θ (3, 3): θ [rad], θ̇ [rad/s], θ̈ [rad/s²] now (a copy), for a solver that steps
        these rows together with the panel's."""
        self._check_initialized()
        return self.theta.copy()

    def end_coupled_steps(self, t: float, theta: np.ndarray, coupling_torque,
                          external_work: float) -> None:
        """Take the state θ (3, 3) a coupled solver reached at ``t`` [s] with the coupling
        torque [N m] at its end and the external torque's work since t0 [J]
        (``external_work_of``), as if ``step`` had got there."""
        self.theta = np.asarray(theta, float)
        self.inputs.update(zip(_TORQUES, np.asarray(coupling_torque, float).tolist()))
        self.torque_start, self.external_start = self._torque(), self._external()
        self.external_work, self.time = float(external_work), float(t)

    def external_work_of(self, thetas: np.ndarray, external: np.ndarray, h: float
                         ) -> np.ndarray:
        """The external torque's work since t0 [J] at the end of each of the steps of ``h``
        [s] a coupled solver took from now to the states ``thetas`` (k, 3, 3), the external
        torque ``external`` (k + 1, 3) [N m] at their ends (the first: now)."""
        work, before, out = self.external_work, self.theta, np.empty(len(thetas))
        for j, after in enumerate(thetas):
            work += self._work(before, after, external[j], external[j + 1], h)
            out[j], before = work, after
        return out

    def _orbit_rate(self) -> float:
        n = self.inputs["orbit_rate"]
        if n < 0.0:
            raise ValueError(f"orbit_rate = {n!r} rad/s: must be >= 0")
        return n

    def _check_initialized(self) -> None:
        if self.theta is None:
            raise RuntimeError("Attitude: call initialize(t0) before step or outputs")


@functools.lru_cache(maxsize=8)
def _rest_energy(orbit_rate: float, jx: float, jy: float, jz: float) -> float:
    """Jacobi integral [J] of the aligned state at rest, the zero of the ``energy`` output."""
    rest = state_from_euler_rates(np.zeros(3), np.zeros(3), orbit_rate)
    return jacobi_integral(rest, np.diag([jx, jy, jz]), orbit_rate)


def _check_inertia(moments: tuple[float, float, float]) -> None:
    """Raise ValueError unless the principal moments [kg m²] can belong to a rigid body."""
    names = ("Ixx", "Iyy", "Izz")
    for name, value in zip(names, moments):
        if value <= 0.0:
            raise ValueError(f"{name} = {value!r} kg m2: must be > 0")
    total = sum(moments)
    for name, value in zip(names, moments):
        others = total - value
        if value > others * (1.0 + _TRIANGLE_SLACK):
            raise ValueError(f"{name} = {value!r} kg m2 exceeds the sum of the other two "
                             f"moments ({others!r} kg m2): no rigid body has these inertias")
