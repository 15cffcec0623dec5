"""Tiny components for the master's tests: a time source, a probe, and a split two-mass oscillator.

The two oscillator halves work like our physics components: implicit Newmark (average
acceleration, γ = 1/2, β = 1/4) with the coupling input held over the step and the equation
enforced at its END. Mass 1 receives the displacement of mass 2 and returns the spring force;
mass 2 receives that force:

    m1 ẍ1 + k1 x1 = k_c (x2 − x1),      m2 ẍ2 + k2 x2 = k_c (x1 − x2).
"""
from __future__ import annotations

import numpy as np

from components.ports import Port, PortedComponent
from orchestrator.master.slaves import InProcessSlave

# a step time no test reaches [s] (port values must be finite)
NEVER = 1e30          # [s] the largest number a port takes (components.ports.MAGNITUDE_LIMIT)


class Source(PortedComponent):
    """Outputs y = c t² and ramp = speed t; fails (RuntimeError) on a step ending after fail_at."""

    PORTS = (
        Port("c", "parameter", "m/s2", "Coefficient of t²", 1.0),
        Port("speed", "parameter", "m/s", "Slope of the ramp", 1.0),
        Port("fail_at", "parameter", "s", "A step ending after this time fails", NEVER),
        Port("y", "output", "m", "c t²", 0.0),
        Port("ramp", "output", "m", "speed t", 0.0),
        Port("time", "output", "s", "Time reached", 0.0),
        Port("last_start", "output", "s", "Start time t of the last step", 0.0),
        Port("steps", "output", "1", "Steps done", 0, "Integer"),
    )

    def initialize(self, t0=0.0):
        self.time, self.last_start, self.steps = float(t0), float(t0), 0

    def step(self, t, h):
        if t + h > self.parameters["fail_at"]:
            raise RuntimeError(f"source refuses to pass t = {self.parameters['fail_at']} s")
        self.time, self.last_start, self.steps = t + h, t, self.steps + 1

    def outputs(self):
        p = self.parameters
        return {"y": p["c"] * self.time ** 2, "ramp": p["speed"] * self.time, "time": self.time,
                "last_start": self.last_start, "steps": self.steps}


class Probe(PortedComponent):
    """Outputs the input value it was stepped with (at initialisation: the input then)."""

    PORTS = (
        Port("u", "input", "m", "Probed value", 0.0),
        Port("seen", "output", "m", "Input held over the last step", 0.0),
    )

    def initialize(self, t0=0.0):
        self.time, self.seen = float(t0), self.inputs["u"]

    def step(self, t, h):
        self.time, self.seen = t + h, self.inputs["u"]

    def outputs(self):
        return {"seen": self.seen}


def newmark_step(M, K, f, x, v, a, h):
    """One average-acceleration Newmark step of M ẍ + K x = f, f held at the end of the step.

    Parameters
    ----------
    M, K : ndarray (n, n)
        Mass [kg] and stiffness [N/m].
    f : ndarray (n,)
        Load at the end of the step [N].
    x, v, a : ndarray (n,)
        Displacement [m], velocity [m/s], acceleration [m/s²] at the start.
    h : float
        Step [s].

    Returns
    -------
    x, v, a : ndarray (n,)
        At the end of the step.
    """
    predictor = x + h * v + 0.25 * h * h * a
    a_new = np.linalg.solve(M + 0.25 * h * h * K, f - K @ predictor)
    return (predictor + 0.25 * h * h * a_new, v + 0.5 * h * (a + a_new), a_new)


class _Mass(PortedComponent):
    """One mass on a spring to ground, Newmark-integrated; subclasses define the coupling."""

    def initialize(self, t0=0.0):
        p = self.parameters
        self.time = float(t0)
        self.x, self.v = np.array([p["x0"]]), np.array([p["v0"]])
        self.a = (self._force() - self._stiffness() @ self.x) / p["m"]

    def step(self, t, h):
        M = np.array([[self.parameters["m"]]])
        self.x, self.v, self.a = newmark_step(M, self._stiffness(), self._force(),
                                              self.x, self.v, self.a, h)
        self.time = t + h

    def _kinetic_and_ground(self):
        p = self.parameters
        return 0.5 * p["m"] * self.v[0] ** 2 + 0.5 * p["k"] * self.x[0] ** 2


class MassOne(_Mass):
    """Mass 1 and the coupling spring; input x2, outputs x1, the spring force on mass 2, energy."""

    PORTS = (
        Port("m", "parameter", "kg", "Mass", 1.0),
        Port("k", "parameter", "N/m", "Spring to ground", 1.0),
        Port("k_c", "parameter", "N/m", "Coupling spring", 1.0),
        Port("x0", "parameter", "m", "Initial displacement", 0.0),
        Port("v0", "parameter", "m/s", "Initial velocity", 0.0),
        Port("x_other", "input", "m", "Displacement of mass 2", 0.0),
        Port("x", "output", "m", "Displacement", 0.0),
        Port("force_on_other", "output", "N", "Coupling force on mass 2, k_c (x1 − x2)", 0.0),
        Port("energy", "output", "J", "Kinetic + both springs' energy", 0.0),
    )

    def _stiffness(self):
        return np.array([[self.parameters["k"] + self.parameters["k_c"]]])

    def _force(self):
        return np.array([self.parameters["k_c"] * self.inputs["x_other"]])

    def outputs(self):
        stretch = self.x[0] - self.inputs["x_other"]
        return {"x": self.x[0], "force_on_other": self.parameters["k_c"] * stretch,
                "energy": self._kinetic_and_ground() + 0.5 * self.parameters["k_c"] * stretch ** 2}


class MassTwo(_Mass):
    """Mass 2; input the coupling force, outputs x2 and its energy (kinetic + ground spring)."""

    PORTS = (
        Port("m", "parameter", "kg", "Mass", 2.0),
        Port("k", "parameter", "N/m", "Spring to ground", 1.0),
        Port("x0", "parameter", "m", "Initial displacement", 0.0),
        Port("v0", "parameter", "m/s", "Initial velocity", 0.0),
        Port("force", "input", "N", "Coupling force", 0.0),
        Port("x", "output", "m", "Displacement", 0.0),
        Port("energy", "output", "J", "Kinetic + ground spring energy", 0.0),
    )

    def _stiffness(self):
        return np.array([[self.parameters["k"]]])

    def _force(self):
        return np.array([self.inputs["force"]])

    def outputs(self):
        return {"x": self.x[0], "energy": self._kinetic_and_ground()}


# the test case: both masses start at the same displacement, so the spring force at t = 0 is
# zero (its start value) and initialising mass 2 first is consistent
OSCILLATOR = {"m1": 1.0, "m2": 2.0, "k1": 1.0, "k2": 3.0, "k_c": 2.0,
              "x0": 0.5, "v1": 1.0, "v2": -0.5}


def oscillator_parameters(p=OSCILLATOR):
    """{slave: {parameter: value}} of the split oscillator."""
    return {"mass2": {"m": p["m2"], "k": p["k2"], "x0": p["x0"], "v0": p["v2"]},
            "mass1": {"m": p["m1"], "k": p["k1"], "k_c": p["k_c"], "x0": p["x0"],
                      "v0": p["v1"]}}


def oscillator_matrices(p=OSCILLATOR):
    """M [kg], K [N/m], x0 [m], v0 [m/s] of the monolithic 2-DOF oscillator."""
    M = np.diag([p["m1"], p["m2"]])
    K = np.array([[p["k1"] + p["k_c"], -p["k_c"]], [-p["k_c"], p["k2"] + p["k_c"]]])
    return M, K, np.array([p["x0"], p["x0"]]), np.array([p["v1"], p["v2"]])


def monolithic_newmark(h, steps, p=OSCILLATOR):
    """Displacements (steps + 1, 2) [m] and total energy (steps + 1,) [J] of the 2-DOF Newmark."""
    M, K, x, v = oscillator_matrices(p)
    a = np.linalg.solve(M, -K @ x)
    xs, energies = [x], [0.5 * v @ M @ v + 0.5 * x @ K @ x]
    for _ in range(steps):
        x, v, a = newmark_step(M, K, np.zeros(2), x, v, a, h)
        xs.append(x)
        energies.append(0.5 * v @ M @ v + 0.5 * x @ K @ x)
    return np.array(xs), np.array(energies)


class SpySlave(InProcessSlave):
    """An in-process slave that appends (slave, call, time) to a shared ``events`` list."""

    def __init__(self, component_class, name, events):
        super().__init__(component_class, name)
        self.events = events

    def enter_initialization(self, t0):
        self.events.append((self.name, "initialize", t0))
        super().enter_initialization(t0)

    def do_step(self, t, h):
        self.events.append((self.name, "do_step", t))
        super().do_step(t, h)

    def restore_state(self, token):
        self.events.append((self.name, "restore_state", None))
        super().restore_state(token)
