"""A toy component with known growth, for the ensemble's test: it outputs, at every time t,
the closed-form motion of three decoupled systems of amplitude a started with the rate r₀
(its parameter, the one an ensemble nudges), under the names of the Euler angles so that the
ensemble reads them before the Attitude's (the first slave with each output):

- roll = a cos ωt + r₀ sin(ωt)/ω — a linear oscillator: rates differing by Δr give the
  spread Δr |sin ωt|/ω, the same every period: no growth;
- pitch = a cos ωt + r₀ sinh(λt)/λ — a saddle ẍ = λ²x beside an oscillation: the spread
  Δr sinh(λt)/λ grows at the rate λ;
- yaw = a cos ωt — no rate at all: no spread.
"""
from __future__ import annotations

import math

from components.ports import Port, PortedComponent, pick

_NAMES = ("roll", "pitch", "yaw")


class GrowthSource(PortedComponent):
    """The three motions above [rad] at the time reached."""

    PORTS = (
        Port("rate0", "parameter", "rad/s", "Initial rate r₀", 0.0),
        Port("frequency", "parameter", "rad/s", "Oscillator frequency ω", 1e-3),
        Port("growth", "parameter", "1/s", "Saddle rate λ", 1e-4),
        Port("amplitude", "parameter", "rad", "Amplitude a of the oscillations", 1e-2),
        *(Port(name, "output", "rad", f"The toy's {name} motion", 0.0) for name in _NAMES),
    )

    def initialize(self, t0: float = 0.0) -> None:
        self.time = float(t0)

    def step(self, t: float, h: float) -> None:
        self.time = float(t) + float(h)

    def outputs(self, names=None) -> dict[str, float]:
        p, t = self.parameters, self.time
        omega, lam, r = p["frequency"], p["growth"], p["rate0"]
        base = p["amplitude"] * math.cos(omega * t)
        return pick({"roll": base + r * math.sin(omega * t) / omega,
                     "pitch": base + r * math.sinh(lam * t) / lam, "yaw": base}, names)
