"""Scenario files: the TOML schema, its validation, and the one mapping onto the physics inputs.

A scenario is a TOML file of sections — ``scenario``, ``panel``, ``bus``, ``tethers``, ``orbit``,
``thermal``, ``modes``, ``sweep``, ``simulation``, ``initial``, ``system`` — whose keys are
listed, with their types, units and rules, by ``schema()``: the keys of this module and those
of every registered component (``orchestrator.scenario.registry``; the Structure's are its
``StructureParams`` fields, ranges and defaults included). Keys are named dotted
(``tethers.diameter``); keys left out take their default (Table 1 for the model).
``--set key=value`` overrides are TOML values checked exactly like the file. Any problem raises
``ScenarioError`` whose message names the dotted key (or the file) and the offending value.
"""
from __future__ import annotations

import dataclasses

import functools
import itertools
import math
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable

from components.environment.thermal import TableProfile
from components.orbit import DEFAULT_ALTITUDE, CircularOrbit
from components.structure.params import StructureParams
from components.ports import Range, shown
from orchestrator.safety import caps
from orchestrator.scenario import registry
from orchestrator.master.algorithms import ALGORITHMS
from orchestrator.scenario.structure import describe, fmu_file
from orchestrator.scenario.keys import (Key, ScenarioError, at_least_one, at_most_chars, folder_name,
                               in_range, named, positive, substep, substep_complaint,
                               type_complaint)

KINDS = ("equilibrium", "modes", "sweep", "simulate")
SWEEP_ANALYSES = ("equilibrium", "modes", "simulate")
SOLVERS = ("cosim", "monolithic")
EXTRAPOLATIONS = ("auto", "zoh", "linear")
DYNAMIC_SECTIONS = ("simulation", "initial", "system")   # only for simulate runs
# an FMU file in place of ours, for each component of the default system
FMU_KEYS = {name: f"simulation.{name.lower()}_fmu"
            for name in dict.fromkeys(c for components, _ in registry.SYSTEMS.values()
                                      for c in components)}
MODEL_SECTIONS = ("panel", "bus", "tethers", "orbit", "thermal")   # what the statics read
EXCLUSIVE = {"orbit.altitude": "orbit.radius", "orbit.radius": "orbit.altitude"}

BASE_SCHEMA: dict[str, Key] = {
    "scenario.name": Key(str, "", "results folder name (default: the file name)", folder_name),
    "scenario.kind": Key(str, "", "what to compute", choices=KINDS),
    "scenario.description": Key(str, "", "one line naming the figure",
                                at_most_chars(caps.MAX_DESCRIPTION_CHARS), default=""),
    # ARPACK keeps 2k + 1 vectors of the 2n gyroscopic state (32 k n bytes: 0.6 GB at 200
    # modes of 100k DOFs) and its time grows as k²; the paper draws 10.
    "modes.count": Key(int, "1", "modes per definition", in_range(Range(1, 200)), default=10),
    # the length of a run is capped by its steps (caps.MAX_STEPS, checked with the step)
    "simulation.orbits": Key(float, "1", "run length in orbits", positive, default=10.0),
    # the Structure sub-steps at the communication step: the sub-step's bound is the step's
    "simulation.step": Key(float, "s", "communication step", substep, default=5.0),
    "simulation.algorithm": Key(str, "", "co-simulation master algorithm", choices=ALGORITHMS,
                                default="strong"),
    "simulation.solver": Key(str, "", "cosim (the FMUs) or monolithic (the components "
                             "coupled directly)", choices=SOLVERS, default="cosim"),
    "simulation.extrapolation": Key(str, "", "input extrapolation of jacobi / gauss-seidel: "
                                    "zoh, linear, or auto (jacobi: zoh, gauss-seidel: linear)",
                                    choices=EXTRAPOLATIONS, default="auto"),
    "simulation.tolerance": Key(float, "1", "interface residual of the iterative scheme",
                                positive, default=1e-9),
    # every pass steps every FMU again; fig19b settles to 1e-9 in 3.04 passes a step on average
    "simulation.max_iterations": Key(int, "1", "passes per step of the iterative scheme",
                                     in_range(Range(1, 1000)), default=30),
    "simulation.fields_every": Key(int, "1", "steps between recorded w / tension fields",
                                   at_least_one, default=12),
    "simulation.fmu_dir": Key(str, "", "folder of the FMUs (built there when missing or old)",
                              default="fmus/dist"),
    **{key: Key(str, "", f"a {name} FMU to use instead of ours", default="")
       for name, key in FMU_KEYS.items()},
    "sweep.parameter": Key(str, "", "the dotted key to vary"),
    "sweep.values": Key(list, "", "the values it takes"),
    "sweep.grid": Key(dict, "", "instead of parameter and values: a table {dotted key: values}, "
                      "run at every combination (cartesian product, the first key slowest)"),
    "sweep.analysis": Key(str, "", "per point", choices=SWEEP_ANALYSES, default="modes"),
    "system.preset": Key(str, "", "the system the others change: 'paper' (Environment, "
                         "Attitude, Structure) or 'sun' (with the Thermal component's δT and "
                         "the Sun to the Structure)", choices=tuple(registry.SYSTEMS),
                         default="paper"),
    "system.components": Key(dict, "", "components added to the preset system or replacing "
                             "one: {instance name: registered component, or an .fmu file}"),
    "system.connections": Key(list, "", "connections added: [[\"A.output\", \"B.input\"], …]"),
    "system.disconnect": Key(list, "", "connections of the preset system removed: "
                             "[[\"A.output\", \"B.input\"], …]"),
    "system.parameters": Key(dict, "", "FMU parameter values by instance: "
                             "{instance: {parameter: value}}"),
    "system.order": Key(list, "", "every instance once: the order of initialisation and of "
                        "Gauss-Seidel"),
}


@functools.cache
def _schema(generation: int) -> dict[str, Key]:
    keys = dict(BASE_SCHEMA)
    for entry in registry.entries().values():
        for key, spec in entry.keys.items():
            if key in keys and keys[key] != spec:
                raise ValueError(f"component {entry.name!r} redefines the scenario key {key!r}")
            keys[key] = spec
    return keys


def schema() -> dict[str, Key]:
    """Every scenario key: this module's and those of the registered components."""
    registry.entries()                    # the entry points, before the generation is read
    return _schema(registry.generation)


def sweepable() -> tuple[str, ...]:
    """The keys a sweep may vary: the numeric keys of the registered components (not the run
    settings of [simulation] or [initial])."""
    return tuple(k for k, spec in schema().items() if k not in BASE_SCHEMA
                 and k.split(".")[0] not in DYNAMIC_SECTIONS and spec.type in (float, int))


def structure_keys() -> dict[str, str]:
    """{StructureParams field: its dotted key} (of the Structure's keys, those of Table 1)."""
    fields = {f.name for f in dataclasses.fields(StructureParams)}
    return {spec.param: key for key, spec in registry.entry("Structure").keys.items()
            if spec.param in fields}


@dataclass(frozen=True)
class PhysicsInputs:
    """What the analysis needs: structure parameters, the orbit and δT [K]."""

    params: StructureParams
    orbit: CircularOrbit
    delta_T: float


@dataclass(frozen=True)
class Scenario:
    """A validated scenario: ``values`` holds every applicable dotted key, defaults filled."""

    path: Path
    values: dict[str, Any]

    @property
    def name(self) -> str:
        return self.values["scenario.name"]

    @property
    def kind(self) -> str:
        return self.values["scenario.kind"]

    @property
    def description(self) -> str:
        return self.values["scenario.description"]

    def physics(self) -> PhysicsInputs:
        """Map the scenario onto ``StructureParams``, the orbit and δT: the only such mapping
        (computed once per scenario)."""
        if "_physics" not in self.__dict__:
            self.__dict__["_physics"] = self._physics()     # a frozen dataclass: no setattr
        return self.__dict__["_physics"]

    def _physics(self) -> PhysicsInputs:
        v = self.values
        keys = structure_keys()
        try:
            params = StructureParams(**{field: v[key] for field, key in keys.items()
                                        if key in v})
        except ValueError as exc:
            field, _, rest = str(exc).partition(" ")
            raise ScenarioError(f"{self.path}: {keys.get(field, field)} {rest}") from None
        dynamic = self.kind == "simulate" or v.get("sweep.analysis") == "simulate"
        complaint = caps.structure_complaint(params, dynamic)
        if complaint:
            raise ScenarioError(f"{self.path}: panel.nx = {params.nx}, panel.ny = {params.ny}, "
                                f"panel.elements_per_subpanel = "
                                f"{params.elements_per_subpanel}: {complaint}")
        key = "orbit.radius" if "orbit.radius" in v else "orbit.altitude"
        try:
            orbit = (CircularOrbit(radius=v[key]) if key == "orbit.radius"
                     else CircularOrbit.from_altitude(v[key]))
        except ValueError as exc:
            raise ScenarioError(f"{self.path}: {key} = {shown(v[key])}: {exc}") from None
        return PhysicsInputs(params, orbit, v["thermal.delta_T"])

    def simulation_steps(self) -> int:
        """Communication steps of a simulate run: orbits × period / step, rounded;
        ScenarioError if the step is longer than the run or the run is beyond the machine
        (``caps.run_complaint``)."""
        v = self.values
        orbits, step = v["simulation.orbits"], v["simulation.step"]
        duration = orbits * self.physics().orbit.period    # finite: both factors are bounded
        if step > duration:
            raise ScenarioError(f"{self.path}: simulation.step = {shown(step)} s: longer than "
                                f"the run ({orbits} orbits = {duration:.6g} s)")
        steps = max(1, round(duration / step))
        params = self.physics().params
        complaint = caps.run_complaint(steps, v["simulation.fields_every"],
                                       2 * (params.nx + 1) * (params.ny + 1))
        if complaint:
            raise ScenarioError(f"{self.path}: simulation.orbits = {shown(orbits)} with "
                                f"simulation.step = {shown(step)} s: {complaint}")
        return steps

    def check_simulation(self) -> None:
        """What single keys cannot check of a simulation: its length
        (``simulation_steps``), the Attitude's sub-step against the step, the δT profile's
        file (read here, so that its own problem is the message) and the FMU files."""
        v = self.values
        self.simulation_steps()
        if "simulation.attitude_substep" in v:
            complaint = substep_complaint(v["simulation.attitude_substep"],
                                          v["simulation.step"])
            if complaint:
                raise ScenarioError(f"{self.path}: simulation.attitude_substep = "
                                    f"{shown(v['simulation.attitude_substep'])} s: {complaint}")
        profile = v["thermal.profile"]
        if profile not in ("constant", "paper"):
            try:
                TableProfile.from_csv(profile)
            except ValueError as exc:
                raise ScenarioError(f"{self.path}: thermal.profile = {shown(profile)}: "
                                    f"{exc}") from None
        for key in FMU_KEYS.values():
            if v[key]:
                fmu_file(v[key], f"{self.path}: {key}")

    def with_value(self, key: str, value: Any) -> "Scenario":
        """This scenario with ``key`` set (an orbit radius replaces an altitude and back)."""
        values = {k: x for k, x in self.values.items() if k != EXCLUSIVE.get(key)}
        values[key] = value
        return Scenario(self.path, values)

    def sweep_keys(self) -> list[str]:
        """The swept dotted keys: one, or a grid's in their order."""
        grid = self.values.get("sweep.grid")
        return list(grid) if grid else [self.values["sweep.parameter"]]

    def sweep_points(self) -> list[tuple[Any, "Scenario"]]:
        """(value, scenario at that value) for each point of the sweep; a grid point's value
        is the {key: value} table of its combination."""
        grid = self.values.get("sweep.grid")
        if not grid:
            key = self.values["sweep.parameter"]
            return [(x, self.with_value(key, x)) for x in self.values["sweep.values"]]
        points = []
        for combination in itertools.product(*grid.values()):
            value = dict(zip(grid, combination))
            point = self
            for key, x in value.items():
                point = point.with_value(key, x)
            points.append((value, point))
        return points


def load(path: str | Path, overrides: Iterable[str] = ()) -> Scenario:
    """Read, override and validate a scenario file; raise ScenarioError on any bad input."""
    path = Path(path)
    if not path.is_file():
        raise ScenarioError(f"{path}: no such scenario file")
    if path.stat().st_size > caps.MAX_SCENARIO_BYTES:
        raise ScenarioError(f"{path}: {path.stat().st_size:,} bytes, more than the "
                            f"{caps.MAX_SCENARIO_BYTES:,} a scenario file may have")
    try:
        document = tomllib.loads(path.read_text(encoding="utf-8"))
    except (ValueError, UnicodeDecodeError) as exc:   # ValueError: an int of > 4300 digits
        raise ScenarioError(f"{path}: not a valid TOML file ({shown(str(exc), 200)})") from None
    values = {k: check(k, x, f"{path}: ") for k, x in _flatten(document, path).items()}
    for text in overrides:
        key, value = parse_override(text)
        values.pop(EXCLUSIVE.get(key), None)       # an orbit radius replaces an altitude
        values[key] = check(key, value, "--set ")
    scenario = Scenario(path, _completed(values, path))
    for _, point in (scenario.sweep_points() if scenario.kind == "sweep" else [(None, scenario)]):
        point.physics()
        if "simulation.step" in point.values:
            point.check_simulation()
            describe(point)              # the system: components, connections, parameters
    return scenario


def parse_override(text: str) -> tuple[str, Any]:
    """Split ``key=value`` and parse the value as TOML (a bare word is taken as a string)."""
    key, sep, raw = (part.strip() for part in text.partition("="))
    if not sep or not key:
        raise ScenarioError(f"--set {shown(text)}: expected key=value")
    try:
        document = tomllib.loads(f"value = {raw}")
    except ValueError:                     # TOMLDecodeError, or an int of > 4300 digits
        if re.fullmatch(r"[A-Za-z_][A-Za-z0-9_-]*", raw):
            return key, raw
        raise ScenarioError(f"--set {named(key)} = {shown(raw)}: not a TOML value") from None
    if set(document) != {"value"}:
        raise ScenarioError(f"--set {named(key)} = {shown(raw)}: not a single TOML value")
    return key, document["value"]


def check(key: str, value: Any, where: str = "") -> Any:
    """Return ``value`` converted to the type of ``key``, or raise ScenarioError naming both
    (the value cut to ~100 characters)."""
    keys = schema()
    if key not in keys:
        section = key.split(".")[0]
        known = sorted(k for k in keys if k.startswith(section + "."))
        hint = f"known in [{named(section)}]: {', '.join(known)}" if known else \
            f"sections are {', '.join(sorted({k.split('.')[0] for k in keys}))}"
        raise ScenarioError(f"{where}{named(key)} = {shown(value)}: unknown key ({hint})")
    spec = keys[key]
    complaint = type_complaint(spec.type, spec.unit, value)
    if complaint is None and spec.choices and value not in spec.choices:
        complaint = f"expected one of {', '.join(spec.choices)}"
    if complaint is None and spec.type in (int, float):
        value = spec.type(value)
    if complaint is None and spec.rule is not None:
        complaint = spec.rule(value)
    if complaint:
        raise ScenarioError(f"{where}{key} = {shown(value)}: {complaint}")
    return value


def _flatten(document: dict, path: Path) -> dict[str, Any]:
    flat = {}
    for section, table in document.items():
        if not isinstance(table, dict):
            raise ScenarioError(f"{path}: {named(section)} = {shown(table)}: expected a "
                                f"[{named(section)}] section")
        flat.update({f"{section}.{name}": value for name, value in table.items()})
    return flat


def _completed(values: dict[str, Any], path: Path) -> dict[str, Any]:
    """Check the keys against each other and fill in the defaults."""
    if "scenario.kind" not in values:
        raise ScenarioError(f"{path}: scenario.kind is missing (one of {', '.join(KINDS)})")
    if "orbit.altitude" in values and "orbit.radius" in values:
        raise ScenarioError(f"{path}: orbit.altitude = {shown(values['orbit.altitude'])} and "
                            f"orbit.radius = {shown(values['orbit.radius'])}: give one of them")
    sweep_keys = sorted(k for k in values if k.startswith("sweep."))
    if values["scenario.kind"] == "sweep":
        values = values | _checked_sweep(values, path)
    elif sweep_keys:
        raise ScenarioError(f"{path}: {sweep_keys[0]} = {shown(values[sweep_keys[0]])}: "
                            f"only for scenario.kind = 'sweep'")
    done = {"scenario.name": path.stem}
    if "orbit.radius" not in values:
        done["orbit.altitude"] = DEFAULT_ALTITUDE
    dynamic = values["scenario.kind"] == "simulate" or values.get("sweep.analysis") == "simulate"
    misplaced = sorted(k for k in values if k.split(".")[0] in DYNAMIC_SECTIONS)
    if misplaced and not dynamic:
        raise ScenarioError(f"{path}: {misplaced[0]} = {shown(values[misplaced[0]])}: only for "
                            f"scenario.kind = 'simulate' (or a sweep of simulations)")
    for key, spec in schema().items():
        section = key.split(".")[0]
        if spec.default is not None and section != "sweep" and \
                (dynamic or section not in DYNAMIC_SECTIONS):
            done[key] = spec.default
    if values["scenario.kind"] == "sweep":
        done["sweep.analysis"] = schema()["sweep.analysis"].default
    return done | values


def _checked_sweep(values: dict[str, Any], path: Path) -> dict[str, Any]:
    """The sweep keys checked: one ``parameter`` with its ``values``, or a ``grid``."""
    if "sweep.grid" in values:
        given = [k for k in ("sweep.parameter", "sweep.values") if k in values]
        if given:
            raise ScenarioError(f"{path}: {given[0]} = {shown(values[given[0]])}: give either "
                                f"sweep.grid or sweep.parameter and sweep.values")
        grid = values["sweep.grid"]
        sizes = [len(xs) if isinstance(xs, list) else 1 for xs in grid.values()]
        if math.prod(sizes) > caps.MAX_SWEEP_POINTS:       # before a point is made
            raise ScenarioError(f"{path}: sweep.grid: {' x '.join(map(str, sizes))} = "
                                f"{math.prod(sizes):,} points, more than the "
                                f"{caps.MAX_SWEEP_POINTS:,} a sweep may run")
        for a, b in EXCLUSIVE.items():
            if a in grid and b in grid:
                raise ScenarioError(f"{path}: sweep.grid sweeps {a} and {b}: give one of them")
        return {"sweep.grid": {key: _checked_sweep_values(key, xs, path, f"sweep.grid.{key}",
                                                          f"sweep.grid.{key}")
                               for key, xs in grid.items()}}
    for key in ("sweep.parameter", "sweep.values"):
        if key not in values:
            raise ScenarioError(f"{path}: {key} is missing for scenario.kind = 'sweep'")
    parameter = values["sweep.parameter"]
    return {"sweep.values": _checked_sweep_values(parameter, values["sweep.values"], path,
                                                  f"sweep.parameter = {shown(parameter)}",
                                                  "sweep.values")}


def _checked_sweep_values(key: str, xs: Any, path: Path, names_key: str, list_key: str) -> list:
    """``xs`` (the value of ``list_key``), a non-empty list of values of the sweepable
    ``key`` (named by ``names_key`` in a complaint), each checked."""
    if key not in sweepable():
        raise ScenarioError(f"{path}: {names_key}: expected a numeric key of "
                            f"{', '.join(sweepable())}")
    if not isinstance(xs, list) or not xs:
        raise ScenarioError(f"{path}: {list_key} = {shown(xs)}: expected a non-empty array")
    return [check(key, x, f"{path}: {list_key}[{i}]: ") for i, x in enumerate(xs)]
