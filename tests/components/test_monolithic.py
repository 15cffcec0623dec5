"""The monolithic coupled solve against the modal analysis of the same Eq. (2)."""
import math

import numpy as np

from components.ports import Port, PortedComponent, pick
from components.structure.modes import natural_modes
from components.coupled.monolithic import MonolithicSolver
from components.attitude.model import Attitude
from components.environment.model import Environment
from components.structure.model import Structure
from orchestrator.scenario.registry import DEFAULT_CONNECTIONS as CONNECTIONS
from tests.conftest import LEO_RADIUS, orbit_rate

N_LEO = orbit_rate(LEO_RADIUS)


def test_free_pitch_oscillation_has_the_gyroscopic_modal_frequency(solved):
    """A small pitch rate excites the (panel-coupled) pitch mode; its period from zero
    crossings must equal the gyroscopic modal pitch frequency, corrected for Newmark's known
    period elongation Ω = (2/h) arctan(ωh/2) (without it the two differ by 8e-5). Measured 2e-8;
    linear zero-crossing interpolation of a sine sampled at ωh = 0.03 is good to ~1e-7 in the
    mean period: tolerance 1e-6."""
    h = 20.0
    system = MonolithicSolver({"Environment": Environment(thermal_profile="constant"),
                               "Attitude": Attitude(pitch_rate0=1e-3 * N_LEO, max_substep=h),
                               "Structure": Structure(max_substep=h, damping_ratio=0.0)},
                              [(c.source, c.target) for c in CONNECTIONS])
    system.initialize(0.0)
    pitch = [system.outputs()["Attitude"]["pitch"]]
    steps = 620
    for k in range(0, steps, 100):                 # in chunks, as a run does
        system.advance(k, h, min(100, steps - k))
        pitch += [system.recorded_outputs(j, {"Attitude": ["pitch"]})["Attitude"]["pitch"]
                  for j in range(system.recorded)]
    assert pitch[-1] == system.outputs()["Attitude"]["pitch"]
    t, y = h * np.arange(steps + 1), np.array(pitch)
    k = np.nonzero((y[:-1] > 0.0) & (y[1:] <= 0.0))[0]
    crossings = t[k] + y[k] * h / (y[k] - y[k + 1])
    measured = 2 * math.pi / np.mean(np.diff(crossings))

    model, eq = solved(LEO_RADIUS)
    omega = 2 * math.pi * next(m.frequency_Hz for m in natural_modes(model, eq, "gyroscopic", 6)
                               if m.label == "pitch")
    expected = 2.0 / h * math.atan(omega * h / 2.0)
    assert len(crossings) >= 3
    assert abs(measured / expected - 1.0) < 1e-6, f"{measured:.6e} vs {expected:.6e} rad/s"
    assert np.max(np.abs(y)) < 2e-3, "small-amplitude regime"


class RollFeedback(PortedComponent):
    """τ_x = g (φ_ref − φ) [N m]: a component that reads the core (the roll angle)."""

    PORTS = (Port("gain", "parameter", "N m", "g [N m/rad]", 0.0),
             Port("roll_ref", "parameter", "rad", "φ_ref", 0.0),
             Port("roll", "input", "rad", "φ", 0.0),
             Port("torque_x", "output", "N m", "τ_x", 0.0))

    def initialize(self, t0=0.0):
        self.time = t0

    def step(self, t, h):
        self.time = t + h

    def outputs(self, names=None):
        p = self.parameters
        return pick({"torque_x": p["gain"] * (p["roll_ref"] - self.inputs["roll"])}, names)


def test_a_component_reading_the_core_takes_part_in_the_monolithic_solve(solved):
    """A roll feedback τ = g (φ_ref − φ) on the Attitude's external torque, the angle read
    from the core at each step's start: at rest the loop holds K φ = g (φ_ref − φ), so from
    φ* = g φ_ref / (K + g), K = 1/(K⁻¹)_roll,roll the flexible system's roll stiffness, the
    system stays at φ*. 5e-6 of φ*: the linearisation's (2/3) φ² is 1e-6 of it; the one-step
    delay of the feedback does not act at rest."""
    model, eq = solved(LEO_RADIUS)
    unit = np.zeros(model.n_dofs)
    unit[0] = 1.0
    stiffness = 1.0 / model.stiffness(eq.taut).factorize()(unit)[0]
    gain, reference = stiffness, 2e-3          # the feedback doubles the roll stiffness
    start = gain * reference / (stiffness + gain)
    h = 5.0
    components = {"Environment": Environment(), "Feedback": RollFeedback(
        gain=gain, roll_ref=reference), "Attitude": Attitude(roll0=start, max_substep=h),
        "Structure": Structure(max_substep=h)}
    links = [(c.source, c.target) for c in CONNECTIONS] + [
        ("Attitude.roll", "Feedback.roll"), ("Feedback.torque_x", "Attitude.external_torque_x")]
    system = MonolithicSolver(components, links)
    assert system.reads_core, "the feedback reads the core: the solve goes step by step"
    system.initialize(0.0)
    system.advance(0, h, 200)
    rolls = [system.recorded_outputs(j, {"Attitude": ["roll"]})["Attitude"]["roll"]
             for j in range(system.recorded)]
    torques = [system.recorded_outputs(j, {"Feedback": ["torque_x"]})["Feedback"]["torque_x"]
               for j in range(system.recorded)]
    assert system.recorded == 200
    assert np.max(np.abs(np.array(rolls) - start)) < 5e-6 * start
    assert np.allclose(torques, gain * (reference - start), rtol=1e-5), \
        "the feedback's recorded torque holds the offset"
