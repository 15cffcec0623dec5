"""Scenario files: read, override and validate a TOML file into a ``Scenario``.

A scenario is a TOML file of sections — ``scenario``, ``panel``, ``bus``, ``tethers``, ``orbit``,
``delta_T``, ``sun``, ``radiation``, ``heat_balance``, ``modes``, ``sweep``, ``simulation``,
``initial``, ``ensemble``, ``system`` — whose keys are listed, with their types, units and rules, by
``schema.schema()``. Keys are named dotted (``tethers.diameter``); keys left out take their
default (Table 1 for the model). ``--set key=value`` overrides are TOML values checked exactly
like the file. A renamed key (``schema.RENAMED``) is read under its new name with a one-line
notice. Any problem raises ``BadInput`` whose message names the dotted key (or the file) and
the offending value.
"""
from __future__ import annotations

import itertools
import math
import re
import sys
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable

from components.environment.delta_T_profile import TableProfile
from components.orbit import DEFAULT_ALTITUDE
from components.ports import shown
from orchestrator.safety import caps
from orchestrator.safety.errors import BadInput, named
from orchestrator.scenario.effects import check_effects
from orchestrator.scenario.keys import substep_complaint, type_complaint
from orchestrator.scenario.members import checked_nudges
from orchestrator.scenario.physics import PhysicsInputs, physics_inputs
from orchestrator.scenario.schema import (DYNAMIC_ANALYSES, DYNAMIC_SECTIONS, EXCLUSIVE,
                                          FMU_KEYS, KINDS, RENAMED, schema, sweepable)
from orchestrator.scenario.structure import SystemStructure, describe, fmu_file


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

    @property
    def dynamic(self) -> bool:
        """A time integration: a simulation, or a sweep of simulations."""
        return (self.kind == "simulate"
                or self.values.get("sweep.analysis") in DYNAMIC_ANALYSES)

    def physics(self) -> PhysicsInputs:
        """The scenario's ``StructureParams``, orbit and δT (``physics.physics_inputs``),
        computed once per scenario."""
        if "_physics" not in self.__dict__:                 # a frozen dataclass: no setattr
            self.__dict__["_physics"] = physics_inputs(self.values, self.path, self.dynamic)
        return self.__dict__["_physics"]

    def structure(self) -> SystemStructure:
        """The system of a simulation (``structure.describe``), described once per scenario
        and handed on to the run."""
        if "_structure" not in self.__dict__:
            self.__dict__["_structure"] = describe(self)
        return self.__dict__["_structure"]

    def simulation_steps(self) -> int:
        """Communication steps of a simulate run: orbits × period / step, rounded;
        BadInput if the step is longer than the run or the run is beyond the machine
        (``caps.run_complaint``)."""
        v = self.values
        orbits, step = v["simulation.orbits"], v["simulation.step"]
        duration = orbits * self.physics().orbit.period    # finite: both factors are bounded
        if step > duration:
            raise BadInput(f"{self.path}: simulation.step = {shown(step)} s: longer than "
                           f"the run ({orbits} orbits = {duration:.6g} s)")
        steps = max(1, round(duration / step))
        params = self.physics().params
        complaint = caps.run_complaint(steps, v["simulation.fields_every"],
                                       2 * (params.nx + 1) * (params.ny + 1))
        if complaint:
            raise BadInput(f"{self.path}: simulation.orbits = {shown(orbits)} with "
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
                raise BadInput(f"{self.path}: simulation.attitude_substep = "
                               f"{shown(v['simulation.attitude_substep'])} s: {complaint}")
        profile = v["delta_T.profile"]
        if profile not in ("constant", "paper"):
            try:
                TableProfile.from_csv(profile)
            except ValueError as exc:
                raise BadInput(f"{self.path}: delta_T.profile = {shown(profile)}: "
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
        """(value, scenario at that value) for each point of the sweep, made once per
        scenario; a grid point's value is the {key: value} table of its combination."""
        if "_points" not in self.__dict__:
            self.__dict__["_points"] = self._sweep_points()
        return self.__dict__["_points"]

    def _sweep_points(self) -> list[tuple[Any, "Scenario"]]:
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
    """Read, override and validate a scenario file; raise BadInput on any bad input."""
    path = Path(path)
    if not path.is_file():
        raise BadInput(f"{path}: no such scenario file")
    if path.stat().st_size > caps.MAX_SCENARIO_BYTES:
        raise BadInput(f"{path}: {path.stat().st_size:,} bytes, more than the "
                       f"{caps.MAX_SCENARIO_BYTES:,} a scenario file may have")
    try:
        document = tomllib.loads(path.read_text(encoding="utf-8"))
    except (ValueError, UnicodeDecodeError) as exc:   # ValueError: an int of > 4300 digits
        raise BadInput(f"{path}: not a valid TOML file ({shown(str(exc), 200)})") from None
    values = {current_name(k, f"{path}: "): x for k, x in _flatten(document, path).items()}
    values = {k: check(k, x, f"{path}: ") for k, x in values.items()}
    for text in overrides:
        key, value = parse_override(text)
        key = current_name(key, "--set ")
        values.pop(EXCLUSIVE.get(key), None)       # an orbit radius replaces an altitude
        values[key] = check(key, value, "--set ")
    scenario = Scenario(path, _completed(values, path))
    given = set(values) | (set(scenario.sweep_keys()) if scenario.kind == "sweep" else set())
    for _, point in (scenario.sweep_points() if scenario.kind == "sweep" else [(None, scenario)]):
        point.physics()
        if "simulation.step" in point.values:
            point.check_simulation()
            point.structure()            # the system: components, connections, parameters
        check_effects(point, given)      # no key without an effect
    return scenario


def current_name(key: str, where: str = "") -> str:
    """The key's name now: a renamed key (``schema.RENAMED``) with a one-line notice on
    stderr naming the new one, any other key as it is."""
    new = RENAMED.get(key)
    if new is None:
        return key
    print(f"ssps: {where}{key} is now {new} (read as {new}; rename it)", file=sys.stderr)
    return new


def parse_override(text: str) -> tuple[str, Any]:
    """Split ``key=value`` and parse the value as TOML (a bare word is taken as a string)."""
    key, sep, raw = (part.strip() for part in text.partition("="))
    if not sep or not key:
        raise BadInput(f"--set {shown(text)}: expected key=value")
    try:
        document = tomllib.loads(f"value = {raw}")
    except ValueError:                     # TOMLDecodeError, or an int of > 4300 digits
        if re.fullmatch(r"[A-Za-z_][A-Za-z0-9_-]*", raw):
            return key, raw
        raise BadInput(f"--set {named(key)} = {shown(raw)}: not a TOML value") from None
    if set(document) != {"value"}:
        raise BadInput(f"--set {named(key)} = {shown(raw)}: not a single TOML value")
    return key, document["value"]


def check(key: str, value: Any, where: str = "") -> Any:
    """Return ``value`` converted to the type of ``key``, or raise BadInput naming both
    (the value cut to ~100 characters)."""
    keys = schema()
    if key not in keys:
        section = key.split(".")[0]
        known = sorted(k for k in keys if k.startswith(section + "."))
        hint = f"known in [{named(section)}]: {', '.join(known)}" if known else \
            f"sections are {', '.join(sorted({k.split('.')[0] for k in keys}))}"
        raise BadInput(f"{where}{named(key)} = {shown(value)}: unknown key ({hint})")
    spec = keys[key]
    complaint = type_complaint(spec.type, spec.unit, value)
    if complaint is None and spec.choices and value not in spec.choices:
        complaint = f"expected one of {', '.join(spec.choices)}"
    if complaint is None and spec.type in (int, float):
        value = spec.type(value)
    if complaint is None and spec.rule is not None:
        complaint = spec.rule(value)
    if complaint:
        raise BadInput(f"{where}{key} = {shown(value)}: {complaint}")
    return value


def _flatten(document: dict, path: Path) -> dict[str, Any]:
    flat = {}
    for section, table in document.items():
        if not isinstance(table, dict):
            raise BadInput(f"{path}: {named(section)} = {shown(table)}: expected a "
                           f"[{named(section)}] section")
        flat.update({f"{section}.{name}": value for name, value in table.items()})
    return flat


def _completed(values: dict[str, Any], path: Path) -> dict[str, Any]:
    """Check the keys against each other and fill in the defaults."""
    if "scenario.kind" not in values:
        raise BadInput(f"{path}: scenario.kind is missing (one of {', '.join(KINDS)})")
    if "orbit.altitude" in values and "orbit.radius" in values:
        raise BadInput(f"{path}: orbit.altitude = {shown(values['orbit.altitude'])} and "
                       f"orbit.radius = {shown(values['orbit.radius'])}: give one of them")
    sweep_keys = sorted(k for k in values if k.startswith("sweep."))
    if values["scenario.kind"] == "sweep":
        values = values | _checked_sweep(values, path)
    elif sweep_keys:
        raise BadInput(f"{path}: {sweep_keys[0]} = {shown(values[sweep_keys[0]])}: "
                       f"only for scenario.kind = 'sweep'")
    done = {"scenario.name": path.stem}
    if "orbit.radius" not in values:
        done["orbit.altitude"] = DEFAULT_ALTITUDE
    dynamic = (values["scenario.kind"] == "simulate"
               or values.get("sweep.analysis") in DYNAMIC_ANALYSES)
    misplaced = sorted(k for k in values if k.split(".")[0] in DYNAMIC_SECTIONS)
    if misplaced and not dynamic:
        raise BadInput(f"{path}: {misplaced[0]} = {shown(values[misplaced[0]])}: only for "
                       f"scenario.kind = 'simulate' (or a sweep of simulations)")
    for key, spec in schema().items():
        section = key.split(".")[0]
        if spec.default is not None and section != "sweep" and \
                (dynamic or section not in DYNAMIC_SECTIONS):
            done[key] = spec.default
    if values["scenario.kind"] == "sweep":
        done["sweep.analysis"] = schema()["sweep.analysis"].default
    values = done | values
    return values | checked_nudges(values, path, check) if dynamic else values


def _checked_sweep(values: dict[str, Any], path: Path) -> dict[str, Any]:
    """The sweep keys checked: one ``parameter`` with its ``values``, or a ``grid``."""
    if "sweep.grid" in values:
        given = [k for k in ("sweep.parameter", "sweep.values") if k in values]
        if given:
            raise BadInput(f"{path}: {given[0]} = {shown(values[given[0]])}: give either "
                           f"sweep.grid or sweep.parameter and sweep.values")
        grid = {current_name(k, f"{path}: sweep.grid: "): xs
                for k, xs in values["sweep.grid"].items()}
        sizes = [len(xs) if isinstance(xs, list) else 1 for xs in grid.values()]
        if math.prod(sizes) > caps.MAX_SWEEP_POINTS:       # before a point is made
            raise BadInput(f"{path}: sweep.grid: {' x '.join(map(str, sizes))} = "
                           f"{math.prod(sizes):,} points, more than the "
                           f"{caps.MAX_SWEEP_POINTS:,} a sweep may run")
        for a, b in EXCLUSIVE.items():
            if a in grid and b in grid:
                raise BadInput(f"{path}: sweep.grid sweeps {a} and {b}: give one of them")
        return {"sweep.grid": {key: _checked_sweep_values(key, xs, path, f"sweep.grid.{key}",
                                                          f"sweep.grid.{key}")
                               for key, xs in grid.items()}}
    for key in ("sweep.parameter", "sweep.values"):
        if key not in values:
            raise BadInput(f"{path}: {key} is missing for scenario.kind = 'sweep'")
    parameter = current_name(values["sweep.parameter"], f"{path}: sweep.parameter: ")
    checked = _checked_sweep_values(parameter, values["sweep.values"], path,
                                    f"sweep.parameter = {shown(parameter)}", "sweep.values")
    return {"sweep.parameter": parameter, "sweep.values": checked}


def _checked_sweep_values(key: str, xs: Any, path: Path, names_key: str, list_key: str) -> list:
    """``xs`` (the value of ``list_key``), a non-empty list of values of the sweepable
    ``key`` (named by ``names_key`` in a complaint), each checked."""
    if key not in sweepable():
        raise BadInput(f"{path}: {names_key}: expected a numeric key of "
                       f"{', '.join(sweepable())}")
    if not isinstance(xs, list) or not xs:
        raise BadInput(f"{path}: {list_key} = {shown(xs)}: expected a non-empty array")
    return [check(key, x, f"{path}: {list_key}[{i}]: ") for i, x in enumerate(xs)]
