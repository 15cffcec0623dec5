"""Environment component: circular orbit, panel temperature difference and the Sun, from time."""
from __future__ import annotations

import math

from ..orbit import DEFAULT_ALTITUDE, EARTH_RADIUS, EARTH_SPHERE_OF_INFLUENCE, CircularOrbit
from ..ports import Port, PortedComponent, Range, pick
from ..sun import SHADOW_MODELS, SunGeometry, shadow_factor
from .delta_T_profile import thermal_profile

_BUILT_IN_PROFILES = ("constant", "paper")
# δT across the panel [K]: at most 1000 K either way (the aluminium skins melt at 933 K); the
# amplitude at most 200 (the paper profile's 5 K peak then reaches that bound).
DELTA_T = Range(-1000.0, 1000.0)
AMPLITUDE = Range(0.0, 200.0)
SUN_GEOMETRIES = {"beta": ("beta_angle", "noon_true_anomaly"),
                  "ecliptic": ("sun_ecliptic_longitude", "orbit_inclination", "orbit_raan")}
_SUN_OUTPUTS = frozenset({"sun_x", "sun_y", "sun_z", "shadow_factor"})


class Environment(PortedComponent):
    """Orbit (true anomaly, rate, radius), δT(true anomaly) and the Sun at the component's time.

    Every output is a function of the time alone (t0 after ``initialize``, t + h after
    ``step(t, h)``), never accumulated over steps. The orbit, the δT profile and the Sun's
    geometry (``components.sun``) are built, and the parameters checked, on construction.
    The default ``noon_true_anomaly`` = π/2 puts orbit noon where the paper's assumed δT
    profile 4.5 sin ν − 0.5 (1 − cos ν) K peaks (ν ≈ 96°) and midnight near its minimum.
    """

    PORTS = (
        Port("altitude", "parameter", "m", "Circular orbit altitude above the Earth radius "
             "(GEO: GEO_RADIUS - EARTH_RADIUS)", DEFAULT_ALTITUDE,
             range=Range(0.0, EARTH_SPHERE_OF_INFLUENCE - EARTH_RADIUS, low_open=True)),
        Port("thermal_profile", "parameter", "", "Temperature-difference profile: 'constant' "
             "(delta_T_constant), 'paper' (Fig. 16) or the path of a CSV table (true anomaly "
             "[rad], delta_T [K])", "constant", type="String"),
        Port("thermal_amplitude", "parameter", "1", "Scale factor of the delta_T profile "
             "(Fig. 17's normalised amplitude)", 1.0, range=AMPLITUDE),
        Port("delta_T_constant", "parameter", "K", "delta_T of the 'constant' profile", 0.0,
             range=DELTA_T),
        Port("true_anomaly0", "parameter", "rad", "True anomaly at t = 0", 0.0),
        Port("sun_geometry", "parameter", "", "How the Sun is placed: 'beta' (beta_angle, "
             "noon_true_anomaly) or 'ecliptic' (sun_ecliptic_longitude, orbit_inclination, "
             "orbit_raan; the true anomaly is then the argument of latitude)", "beta",
             type="String", choices=tuple(SUN_GEOMETRIES)),
        Port("beta_angle", "parameter", "rad", "Sun elevation above the orbit plane, toward "
             "the orbit normal, in [-pi/2, pi/2]", 0.0,
             range=Range(-math.pi / 2.0, math.pi / 2.0)),
        Port("noon_true_anomaly", "parameter", "rad", "True anomaly of orbit noon (the Sun's "
             "projection on the orbit plane at the zenith)", math.pi / 2.0),
        Port("sun_ecliptic_longitude", "parameter", "rad", "Sun's ecliptic longitude "
             "(0 at the March equinox)", 0.0),
        Port("orbit_inclination", "parameter", "rad", "Orbit inclination to the equator, "
             "in [0, pi]", 0.0, range=Range(0.0, math.pi)),
        Port("orbit_raan", "parameter", "rad", "Right ascension of the ascending node", 0.0),
        Port("shadow_model", "parameter", "", "Earth shadow: 'cylindrical' or 'conical' "
             "(with penumbra)", "cylindrical", type="String", choices=SHADOW_MODELS),
        Port("true_anomaly", "output", "rad", "True anomaly nu0 + n t (not wrapped)", 0.0),
        Port("orbit_rate", "output", "rad/s", "Orbital rate n = sqrt(mu / R^3)", 0.0),
        Port("orbit_radius", "output", "m", "Orbit radius R", 0.0),
        Port("temperature_difference", "output", "K",
             "Panel delta_T = T_top - T_bottom (top faces the bus)", 0.0),
        *(Port(f"sun_{axis}", "output", "1", f"Unit vector toward the Sun, {axis}_O component",
               0.0) for axis in "xyz"),
        Port("shadow_factor", "output", "1", "Unobscured fraction of the solar disc, in [0, 1]",
             1.0),
    )

    def __init__(self, **parameters):
        super().__init__(**parameters)
        p = self.parameters
        self.orbit = CircularOrbit.from_altitude(p["altitude"], p["true_anomaly0"])
        kind = p["thermal_profile"]
        table = None if kind in _BUILT_IN_PROFILES else kind
        self.profile = thermal_profile("table" if table else kind, p["thermal_amplitude"],
                                       p["delta_T_constant"], table)
        self.sun = _sun_geometry(p)

    def _static_attrs(self) -> set[str]:
        return super()._static_attrs() | {"orbit", "profile", "sun"}

    def initialize(self, t0: float = 0.0) -> None:
        self.time = float(t0)

    def step(self, t: float, h: float) -> None:
        if not (math.isfinite(h) and h > 0.0):
            raise ValueError(f"step size h = {h!r} s: must be finite and > 0")
        # from the caller's step counter, so no rounding accumulates over steps
        self.time = float(t) + float(h)

    def outputs(self, names=None) -> dict[str, float]:
        nu = self.orbit.true_anomaly(self.time)
        out = {
            "true_anomaly": nu,
            "orbit_rate": self.orbit.rate,
            "orbit_radius": self.orbit.radius,
            "temperature_difference": float(self.profile(nu)),
        }
        if names is None or not _SUN_OUTPUTS.isdisjoint(names):
            sun = self.sun.sun_vector_O(nu)
            out.update(sun_x=sun[0], sun_y=sun[1], sun_z=sun[2],
                       shadow_factor=shadow_factor(sun, self.orbit.radius,
                                                   self.parameters["shadow_model"]))
        return pick(out, names)


def _sun_geometry(parameters: dict) -> SunGeometry:
    """The Sun's geometry of ``parameters['sun_geometry']``; a parameter of the other geometry
    set away from its default raises ValueError (it would be silently ignored)."""
    kind = parameters["sun_geometry"]
    for other, names in SUN_GEOMETRIES.items():
        for name in names if other != kind else ():
            default = Environment.port(name).start
            if parameters[name] != default:
                raise ValueError(f"{name} = {parameters[name]!r}: not used with sun_geometry "
                                 f"= {kind!r} (leave it at {default!r} or set sun_geometry "
                                 f"= {other!r})")
    if kind == "beta":
        return SunGeometry(parameters["beta_angle"], parameters["noon_true_anomaly"])
    return SunGeometry.from_ecliptic(parameters["sun_ecliptic_longitude"],
                                     parameters["orbit_inclination"], parameters["orbit_raan"])
