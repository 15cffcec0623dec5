"""AttitudeController component: the sampled PID law of ``law.py`` between the Euler angles
and the torque of an actuator on the bus (components/controller/README.md)."""
from __future__ import annotations

import math

import numpy as np

from ..linear import LinearModel
from ..ports import MAGNITUDE_LIMIT, NONNEGATIVE, POSITIVE, Port, PortedComponent, Range, pick
from .law import law_matrices, law_step, pid_gains

_AXES = ("roll", "pitch", "yaw")
_TORQUES = tuple(f"torque_{ax}" for ax in "xyz")
_ANGLES, _RATES = _AXES, tuple(f"{a}_rate" for a in _AXES)
_COMMANDS = tuple(f"{a}_command" for a in _AXES)
# the paper's rigid inertia (Table 1, StructureParams().rigid_inertia), as the Attitude's
_INERTIA = (12477936288088.643, 12731686288088.643, 3683750000000.0)
_NOTCHES = (1, 2)
# |t + h − sample instant| [s] relative to the period below which a step ends on the instant
_INSTANT_TOLERANCE = 1e-9


class AttitudeController(PortedComponent):
    """PID on each Euler angle with notch filters and saturation, sampled and held.

    A sample at t0 (``initialize``) and at every t0 + k T a step ends on (or first passes):
    the inputs then — by the co-simulation's convention the values at the step's end — give
    the torque, held until the next sample (zero-order hold). The torque acts on the bus,
    about the body axes (the Attitude's ``external_torque_*``).
    """

    PORTS = (
        *(Port(f"I{ax}{ax}", "parameter", "kg m2", f"Moment of inertia about {ax}_B the gains "
               "are designed for", value, range=POSITIVE) for ax, value in zip("xyz", _INERTIA)),
        Port("bandwidth", "parameter", "rad/s", "Closed-loop natural frequency omega_c of a "
             "rigid axis (the gains place its poles there)", 5.5e-3, range=POSITIVE),
        Port("damping", "parameter", "1", "Damping ratio zeta of those poles", 0.7,
             range=Range(0.0, 10.0, low_open=True)),
        Port("integral_ratio", "parameter", "1", "Integral pole at -r omega_c (0: PD)", 0.0,
             range=Range(0.0, 100.0)),
        *(Port(f"notch{k}_frequency", "parameter", "rad/s", f"Notch filter {k}'s frequency "
               "(0: none)", 0.0, range=NONNEGATIVE) for k in _NOTCHES),
        Port("notch_zero_damping", "parameter", "1", "Damping of the notches' zeros (0: no "
             "gain at the notch frequency)", 0.0, range=Range(0.0, 10.0)),
        Port("notch_pole_damping", "parameter", "1", "Damping of the notches' poles (the "
             "width)", 0.5, range=Range(0.0, 10.0, low_open=True)),
        Port("max_torque", "parameter", "N m", "Saturation of each axis's torque (default: "
             "none)", MAGNITUDE_LIMIT, range=POSITIVE),
        Port("sample_period", "parameter", "s", "Sample period T of the law (zero-order "
             "hold)", 10.0, range=Range(1e-3)),
        *(Port(a, "input", "rad", f"Measured {a} angle (3-2-1, B relative to O)", 0.0)
          for a in _ANGLES),
        *(Port(r, "input", "rad/s", f"Measured {r.replace('_', ' ')} (Euler-angle rate)", 0.0)
          for r in _RATES),
        *(Port(c, "input", "rad", f"Commanded {c.split('_')[0]} angle", 0.0) for c in _COMMANDS),
        *(Port(t, "output", "N m", f"Control torque about {t[-1]}_B, on the bus", 0.0)
          for t in _TORQUES),
        Port("saturated", "output", "1", "Axes whose torque is at max_torque", 0, "Integer"),
    )

    def __init__(self, **parameters):
        super().__init__(**parameters)
        p = self.parameters
        gains = [pid_gains(p[f"I{ax}{ax}"], p["bandwidth"], p["damping"],
                           p["integral_ratio"]) for ax in "xyz"]
        notches = [(p[f"notch{k}_frequency"], p["notch_zero_damping"],
                    p["notch_pole_damping"]) for k in _NOTCHES if p[f"notch{k}_frequency"]]
        self.gains = np.array(gains)            # (3, 3): per axis Kp, Kd, Ki
        self.law = law_matrices(gains, notches, p["sample_period"])
        self.state = self.torque = self.saturated = None
        self.samples = 0                        # samples taken since t0 (t0's included)
        self.t0 = 0.0

    def _static_attrs(self) -> set[str]:
        return super()._static_attrs() | {"gains", "law"}

    def _signals(self) -> np.ndarray:
        """(e [rad], θ̇ [rad/s]) of the inputs now."""
        i = self.inputs
        return np.array([i[a] - i[c] for a, c in zip(_ANGLES, _COMMANDS)]
                        + [i[r] for r in _RATES])

    def _sample(self) -> None:
        self.torque, self.state, self.saturated = law_step(
            self.law, self.state, self._signals(), self.parameters["max_torque"])
        self.samples += 1

    def initialize(self, t0: float = 0.0) -> None:
        self.state = np.zeros(self.law.A.shape[0])
        self.samples, self.t0, self.time = 0, float(t0), float(t0)
        self._sample()

    def step(self, t: float, h: float) -> None:
        if self.state is None:
            raise RuntimeError("AttitudeController: call initialize(t0) before step")
        period = self.parameters["sample_period"]
        if not (math.isfinite(h) and h > 0.0):
            raise ValueError(f"step size h = {h!r} s: must be finite and > 0")
        if h > period * (1.0 + _INSTANT_TOLERANCE):
            raise ValueError(f"step size h = {h!r} s: longer than the sample_period "
                             f"{period!r} s (one sample a step at most)")
        end = float(t) + float(h)
        if end >= self.t0 + self.samples * period - _INSTANT_TOLERANCE * period:
            self._sample()
        self.time = end

    def outputs(self, names=None) -> dict:
        if self.state is None:
            raise RuntimeError("AttitudeController: call initialize(t0) before outputs")
        out = dict(zip(_TORQUES, self.torque.tolist()))
        out["saturated"] = int(np.count_nonzero(self.saturated))
        return pick(out, names)

    def linear_model(self) -> LinearModel:
        """The law as it is, below saturation: discrete (period T), inputs the angles, rates
        and commands, outputs the torques (``law.LawMatrices``)."""
        law = self.law
        to_signals = np.hstack([np.eye(6), np.vstack([-np.eye(3), np.zeros((3, 3))])])
        inputs = _ANGLES + _RATES + _COMMANDS
        return LinearModel(law.A, law.B @ to_signals, law.C, law.D @ to_signals,
                           law.state_names, inputs, _TORQUES, law.period,
                           x0=self.state, u0=[self.inputs[n] for n in inputs],
                           y0=self.torque, dx0=law.A @ self.state + law.B @ self._signals()
                           - self.state)
