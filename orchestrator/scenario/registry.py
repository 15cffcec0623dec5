"""The registry of components: each registered once, with everything the system needs of it.

A ``ComponentEntry`` names a component class (``components/``), its pythonfmu script
(``fmus/``), its scenario keys and how a scenario sets its FMU parameters, and the units its
ports use. The FMU build, the scenario schema, the system of a run, the monolithic solve and
the SSP export all read this registry; the systems a scenario starts from are data here too
(``PRESETS``): the paper's three components and their connections (``DEFAULT_COMPONENTS``,
``DEFAULT_CONNECTIONS``), and the Sun's, with the Thermal component.

Ours are registered below; another package registers its own with ``register(entry)``, or by
declaring an entry point in the group ``ssps_cosim.components`` whose object is its
``ComponentEntry`` (found the first time the registry is read). A scenario then adds it with
its ``[system]`` table (``orchestrator.scenario.structure``); ``orchestrator.run.fmus``
builds the FMUs.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from importlib.metadata import entry_points
from pathlib import Path
from typing import Any, Callable, Mapping, Protocol

from components.attitude.model import Attitude
from components.attitude.quaternion import AttitudeQuaternion
from components.controller.model import AttitudeController
from components.environment.model import Environment
from components.orbit import EARTH_RADIUS, EARTH_SPHERE_OF_INFLUENCE
from components.ports import RESPONSE_UNITS, PortedComponent, Range
from components.structure.model import Structure
from components.structure.params import StructureParams
from components.thermal.model import Thermal
from orchestrator.master.system import Connection
from orchestrator.safety import caps
from orchestrator.scenario.keys import Key, in_range, port_key, substep
from orchestrator.scenario.physics import STRUCTURE_KEYS, PhysicsInputs

FMUS_DIR = Path(__file__).resolve().parents[2] / "fmus"
ENTRY_POINT_GROUP = "ssps_cosim.components"


class ScenarioView(Protocol):
    """What an entry's ``parameters`` reads of a validated scenario: its file, every dotted
    key's value (defaults filled) and the physics inputs (``orchestrator.scenario.physics``)."""

    path: Path
    values: Mapping[str, Any]

    def physics(self) -> PhysicsInputs: ...


@dataclass(frozen=True)
class ComponentEntry:
    """One component, as the system knows it.

    name : the FMU's model name, and the instance name it has in the default system;
    component : its ``PortedComponent`` class (the physics, for the in-process slave and the
        monolithic solve);
    fmu_script : the pythonfmu script that exposes it (``class <name>(ComponentSlave)``);
    keys : its scenario keys {dotted name: Key};
    parameters : {parameter: value} of its FMU from a validated scenario;
    units : {unit symbol: SI base-unit exponents} of the units its ports use that
        ``fmus.model_description.SI_BASE_UNITS`` does not know;
    bundle : package folders its FMU carries besides ``components/`` and the facade;
    needs : {parameter: (value, inputs)}: at that value the parameter acts through those
        inputs, which must then be connected (unconnected, it has no effect);
    size : why the component of these {parameter: value} (its FMU's start values filled in)
        is beyond the machine, or None, estimated before it is built; the orbit period [s]
        when known.
    """

    name: str
    component: type[PortedComponent]
    fmu_script: Path
    keys: Mapping[str, Key] = field(default_factory=dict)
    parameters: Callable[[ScenarioView], dict[str, Any]] = lambda scenario: {}
    units: Mapping[str, Mapping[str, int]] = field(default_factory=dict)
    bundle: tuple[Path, ...] = ()
    needs: Mapping[str, tuple[Any, tuple[str, ...]]] = field(default_factory=dict)
    size: Callable[[Mapping[str, Any], "float | None"], "str | None"] = \
        lambda parameters, period: None

    @property
    def fmu_key(self) -> str:
        """The scenario key of an FMU file to use instead of ours."""
        return f"simulation.{self.name.lower()}_fmu"


_ENTRIES: dict[str, ComponentEntry] = {}
_discovered = False
generation = 0          # bumped by every change of the registry (caches key on it)


def register(entry: ComponentEntry) -> ComponentEntry:
    """Add ``entry`` (or replace the one of the same name); returns it."""
    global generation
    if not entry.name.isidentifier():
        raise ValueError(f"component name {entry.name!r}: must be an identifier")
    _ENTRIES[entry.name] = entry
    generation += 1
    return entry


def unregister(name: str) -> None:
    """Remove the entry ``name`` (a test's toy component, say)."""
    global generation
    _ENTRIES.pop(name, None)
    generation += 1


def entries() -> dict[str, ComponentEntry]:
    """Every registered entry by name, those of installed packages included."""
    global _discovered
    if not _discovered:
        _discovered = True
        for point in entry_points(group=ENTRY_POINT_GROUP):
            register(point.load())
    return dict(_ENTRIES)


def entry(name: str) -> ComponentEntry:
    """The entry ``name``; KeyError naming the registered ones."""
    known = entries()
    if name not in known:
        raise KeyError(f"no component {name!r} is registered (registered: "
                       f"{', '.join(sorted(known))})")
    return known[name]


# ---------------------------------------------------------------- the default system

DEFAULT_COMPONENTS = ("Environment", "Attitude", "Structure")   # order of initialisation
_ATTITUDE_SIGNALS = tuple(f"{a}{s}" for a in ("roll", "pitch", "yaw")
                          for s in ("", "_rate", "_acceleration"))
# Environment feeds the orbit rate to both others and δT to the Structure; the Attitude its
# Euler angles, rates and accelerations to the Structure; the Structure returns the coupling
# torque. Gauss-Seidel order: Environment, Attitude, Structure (the Attitude's t0 outputs do
# not depend on its torque input, which breaks the algebraic loop at t0).
DEFAULT_CONNECTIONS = (
    Connection("Environment.orbit_rate", "Attitude.orbit_rate"),
    Connection("Environment.orbit_rate", "Structure.orbit_rate"),
    Connection("Environment.temperature_difference", "Structure.temperature_difference"),
    *(Connection(f"Attitude.{s}", f"Structure.{s}") for s in _ATTITUDE_SIGNALS),
    *(Connection(f"Structure.torque_{ax}", f"Attitude.torque_{ax}") for ax in "xyz"),
)

# The Sun's system (docs/thermal.md §4): the Thermal component between the Environment and
# the core takes the Sun, the orbit and the attitude and gives the Structure its δT in place
# of the Environment's profile; the Structure takes the Sun for its radiation pressure (which
# acts when its ``radiation_pressure`` is on).
SUN_COMPONENTS = ("Environment", "Thermal", "Attitude", "Structure")
_SUN = ("sun_x", "sun_y", "sun_z", "shadow_factor")
SUN_CONNECTIONS = (
    *(c for c in DEFAULT_CONNECTIONS if c.target != "Structure.temperature_difference"),
    Connection("Thermal.temperature_difference", "Structure.temperature_difference"),
    *(Connection(f"Environment.{s}", f"Thermal.{s}")
      for s in _SUN + ("orbit_radius", "orbit_rate")),
    *(Connection(f"Attitude.{a}", f"Thermal.{a}") for a in ("roll", "pitch", "yaw")),
    *(Connection(f"Environment.{s}", f"Structure.{s}") for s in _SUN),
)
# The paper's system under attitude control (docs/linearization.md §3): the controller reads
# the Euler angles and rates and its torque acts on the bus, the Attitude's external torque.
CONTROL_COMPONENTS = ("Environment", "AttitudeController", "Attitude", "Structure")
CONTROL_CONNECTIONS = (
    *DEFAULT_CONNECTIONS,
    *(Connection(f"Attitude.{a}{s}", f"AttitudeController.{a}{s}")
      for a in ("roll", "pitch", "yaw") for s in ("", "_rate")),
    *(Connection(f"AttitudeController.torque_{ax}", f"Attitude.external_torque_{ax}")
      for ax in "xyz"),
)
# a scenario's ``system.preset``: {name: (components in the order of initialisation,
# connections)}
PRESETS = {"paper": (DEFAULT_COMPONENTS, DEFAULT_CONNECTIONS),
           "sun": (SUN_COMPONENTS, SUN_CONNECTIONS),
           "control": (CONTROL_COMPONENTS, CONTROL_CONNECTIONS)}

# sections whose keys set one registered component's parameters and nothing else: given in a
# run whose system has no such component (or in the statics) they would have no effect
COMPONENT_SECTIONS = {"heat_balance": "Thermal", "radiation": "Structure"}
# keys that act only while another key has a value: {key: (that key, the value)}
ACTIVE_WHEN = {f"radiation.{face}_{kind}_fraction": ("radiation.pressure", "on")
               for face in ("top", "bottom") for kind in ("absorbed", "specular")}


# ---------------------------------------------------------------- our components

def _structure_parameters(scenario: ScenarioView) -> dict[str, Any]:
    """Table 1 as the scenario sets it, the radiation pressure's ``[radiation]`` and the
    longest sub-step: the communication step."""
    params, v = scenario.physics().params, scenario.values
    values = {f.name: getattr(params, f.name) for f in dataclasses.fields(StructureParams)}
    return values | {name: v[key] for key, name in _RADIATION_KEYS.items()} | {
        "max_substep": v["simulation.step"]}


# ``[radiation]``: the solar radiation pressure on the panel (its Sun comes from connections)
_RADIATION_KEYS = {"radiation.pressure": "radiation_pressure",
                   **{f"radiation.{face}_{kind}_fraction": f"{face}_{kind}_fraction"
                      for face in ("top", "bottom") for kind in ("absorbed", "specular")}}


def _environment_parameters(scenario: ScenarioView) -> dict[str, Any]:
    v = scenario.values
    return {"altitude": scenario.physics().orbit.altitude,
            "thermal_profile": v["delta_T.profile"],
            "thermal_amplitude": v["delta_T.amplitude"],
            "delta_T_constant": v["delta_T.value"]}


def _attitude_parameters(scenario: ScenarioView) -> dict[str, Any]:
    """The rigid inertia of the scenario's structure, the initial Euler-angle rates (a
    fraction of the orbital rate [rad/s]) and the longest sub-step (default: the step)."""
    v, physics = scenario.values, scenario.physics()
    ix, iy, iz = physics.params.rigid_inertia
    rate0 = v["initial.rate_fraction"] * physics.orbit.rate
    return {"Ixx": ix, "Iyy": iy, "Izz": iz, "roll_rate0": rate0, "pitch_rate0": rate0,
            "yaw_rate0": rate0,
            "max_substep": v.get("simulation.attitude_substep", v["simulation.step"])}


def _structure_keys() -> dict[str, Key]:
    """``[panel]``, ``[bus]``, ``[tethers]``: every StructureParams field, and
    ``[radiation]``, from their ports."""
    return {key: port_key(Structure.port(name))
            for key, name in (STRUCTURE_KEYS | _RADIATION_KEYS).items()}


def _environment_keys() -> dict[str, Key]:
    """``[orbit]`` (an altitude or a radius; without either, the default altitude),
    ``[delta_T]`` (δT prescribed over the orbit) and ``[sun]`` (its geometry, the shadow)."""
    altitude = Environment.port("altitude")
    sun = {f"sun.{key}": port_key(Environment.port(name)) for key, name in _SUN_KEYS.items()}
    return sun | {
        "orbit.altitude": Key(float, "m", f"{altitude.description}; without it or "
                              "orbit.radius, 500 km", in_range(altitude.range)),
        "orbit.radius": Key(float, "m", "circular orbit radius (instead of the altitude)",
                            in_range(Range(EARTH_RADIUS, EARTH_SPHERE_OF_INFLUENCE,
                                           low_open=True))),
        "delta_T.value": port_key(Environment.port("delta_T_constant"),
                                  "δT = T_top − T_bottom, top facing the bus (the statics; "
                                  "the 'constant' profile of a simulation)"),
        "delta_T.profile": port_key(Environment.port("thermal_profile")),
        "delta_T.amplitude": port_key(Environment.port("thermal_amplitude")),
    }


_SUN_KEYS = {"geometry": "sun_geometry", "beta_angle": "beta_angle",
             "noon_true_anomaly": "noon_true_anomaly",
             "ecliptic_longitude": "sun_ecliptic_longitude",
             "orbit_inclination": "orbit_inclination", "orbit_raan": "orbit_raan",
             "shadow": "shadow_model"}


def _environment_parameters_with_sun(scenario: ScenarioView) -> dict[str, Any]:
    v = scenario.values
    return _environment_parameters(scenario) | {name: v[f"sun.{key}"]
                                                for key, name in _SUN_KEYS.items()}


def _thermal_keys() -> dict[str, Key]:
    """``[heat_balance]``: the Thermal model's parameters (optics, capacities, the core's
    conductance, the environment's fluxes, its sub-step and start), from its ports."""
    return {f"heat_balance.{p.name}": port_key(p) for p in Thermal.ports("parameter")}


def _structure_size(parameters: Mapping[str, Any], period: float | None) -> str | None:
    """The Structure's memory (``caps.structure_complaint``) from its parameters."""
    fields = {f.name for f in dataclasses.fields(StructureParams)}
    try:
        params = StructureParams(**{k: v for k, v in parameters.items() if k in fields})
    except ValueError:
        return None                    # the parameter's own check names it
    return caps.structure_complaint(params, dynamic=True)


def _thermal_size(parameters: Mapping[str, Any], period: float | None) -> str | None:
    """The work of the Thermal's periodic initial state (``caps.thermal_complaint``)."""
    if period is None or parameters.get("initial_temperatures") != "periodic":
        return None
    return caps.thermal_complaint(int(parameters["core_layers"]),
                                  float(parameters["max_substep"]), period)


def _thermal_parameters(scenario: ScenarioView) -> dict[str, Any]:
    return {p.name: scenario.values[f"heat_balance.{p.name}"]
            for p in Thermal.ports("parameter")}


# units of the Thermal model's ports [SI base-unit exponents]
THERMAL_UNITS = {"W/m2": {"kg": 1, "s": -3}, "J/m2": {"kg": 1, "s": -2},
                 "W/(m2 K)": {"kg": 1, "s": -3, "K": -1}, "J/(m2 K)": {"kg": 1, "s": -2, "K": -1}}

_ATTITUDE_KEYS = {
    # 100 orbital rates (a turn a minute at LEO) is tumbling, not the librations Eq. (2) is for
    "initial.rate_fraction": Key(float, "1", "initial Euler-angle rates as a fraction of the "
                                 "orbital rate (Table 2: 0.1; Fig. 19's scale: 0.001)",
                                 in_range(Range(-100.0, 100.0)), default=1e-3),
    "simulation.attitude_substep": Key(float, "s", "longest sub-step of the Attitude's "
                                       "integrator (absent: the communication step)", substep),
}

def _controller_keys() -> dict[str, Key]:
    """``[control]``: the attitude controller's law (bandwidth, damping, integral, notches,
    saturation, sample period), from its ports; the inertia is the structure's."""
    return {f"control.{p.name}": port_key(p) for p in AttitudeController.ports("parameter")
            if not p.name.startswith("I")}


def _controller_parameters(scenario: ScenarioView) -> dict[str, Any]:
    """The ``[control]`` keys and the scenario's rigid inertia, for which the gains are
    designed."""
    ix, iy, iz = scenario.physics().params.rigid_inertia
    return {key.partition(".")[2]: scenario.values[key] for key in _controller_keys()} | {
        "Ixx": ix, "Iyy": iy, "Izz": iz}


for _entry in (
        ComponentEntry("Structure", Structure, FMUS_DIR / "structure_fmu.py", _structure_keys(),
                       _structure_parameters, RESPONSE_UNITS,
                       needs={"radiation_pressure": ("on", _SUN)}, size=_structure_size),
        ComponentEntry("Environment", Environment, FMUS_DIR / "environment_fmu.py",
                       _environment_keys(), _environment_parameters_with_sun),
        ComponentEntry("Thermal", Thermal, FMUS_DIR / "thermal_fmu.py", _thermal_keys(),
                       _thermal_parameters, THERMAL_UNITS, size=_thermal_size),
        ComponentEntry("Attitude", Attitude, FMUS_DIR / "attitude_fmu.py", _ATTITUDE_KEYS,
                       _attitude_parameters, RESPONSE_UNITS),
        ComponentEntry("AttitudeQuaternion", AttitudeQuaternion,
                       FMUS_DIR / "attitude_quaternion_fmu.py", _ATTITUDE_KEYS,
                       _attitude_parameters),
        ComponentEntry("AttitudeController", AttitudeController,
                       FMUS_DIR / "controller_fmu.py", _controller_keys(),
                       _controller_parameters)):
    register(_entry)


def fmu_keys() -> dict[str, str]:
    """{component of a preset system: the scenario key of an FMU file to run in its place}."""
    return {name: entry(name).fmu_key
            for name in dict.fromkeys(c for components, _ in PRESETS.values() for c in components)}
