"""A toy thermal model for the sun scenarios' test: the paper's assumed δT profile (Fig. 16),
computed from the Sun it is given instead of from the orbit's true anomaly.

It has the Thermal component's ports, so it takes the Thermal's place in a sun scenario with
every connection unchanged. At β = 0 the Sun in O is ŝ = (−sin u, 0, −cos u), u = ν − ν_noon
(components/sun.py), so ν = ν_noon + atan2(−ŝ_x, −ŝ_z).
"""
from __future__ import annotations

import math

from components.environment.delta_T_profile import PaperProfile
from components.ports import Port, PortedComponent, pick

_AXES = ("roll", "pitch", "yaw")


class PaperThermal(PortedComponent):
    """δT [K] of the paper's profile at the true anomaly the Sun's direction gives (β = 0)."""

    PORTS = (
        Port("noon_true_anomaly", "parameter", "rad", "True anomaly of orbit noon",
             math.pi / 2.0),
        *(Port(f"sun_{axis}", "input", "1", f"Unit vector toward the Sun, {axis}_O component",
               -1.0 if axis == "z" else 0.0) for axis in "xyz"),
        Port("shadow_factor", "input", "1", "Unobscured fraction of the solar disc (unused)",
             1.0),
        *(Port(a, "input", "rad", f"{a} angle (unused)", 0.0) for a in _AXES),
        Port("orbit_radius", "input", "m", "Orbit radius (unused)", 6878.137e3),
        Port("orbit_rate", "input", "rad/s", "Orbital rate (unused)", 1e-3),
        Port("temperature_difference", "output", "K", "The paper's δT at the Sun's anomaly",
             0.0),
    )

    def initialize(self, t0: float = 0.0) -> None:
        self.time = float(t0)

    def step(self, t: float, h: float) -> None:
        self.time = float(t) + float(h)

    def outputs(self, names=None) -> dict[str, float]:
        u = math.atan2(-self.inputs["sun_x"], -self.inputs["sun_z"])
        nu = self.parameters["noon_true_anomaly"] + u
        return pick({"temperature_difference": float(PaperProfile()(nu))}, names)
