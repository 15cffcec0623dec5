"""The scenario schema: every dotted key with its type, unit, rule and default — the run
settings of this module and the keys of every registered component — and the keys that were
renamed, which old files may still use (``RENAMED``: a one-line notice names the new key).

``docs/scenario_keys.md`` is generated from ``schema()`` (``key_table``; a test keeps them
equal).
"""
from __future__ import annotations

import functools

from components.ports import Range
from components.thermal.model import Thermal
from orchestrator.master.schemes import ALGORITHMS
from orchestrator.safety import caps
from orchestrator.scenario import registry
from orchestrator.scenario.keys import (Key, at_least_one, at_most_chars, folder_name, in_range,
                                        positive, substep)

KINDS = ("equilibrium", "modes", "sweep", "simulate")
SWEEP_ANALYSES = ("equilibrium", "modes", "simulate", "closed_loop")
DYNAMIC_ANALYSES = ("simulate", "closed_loop")          # sweeps whose points simulate
SOLVERS = ("cosim", "monolithic")
EXTRAPOLATIONS = ("auto", "zoh", "linear")
DYNAMIC_SECTIONS = ("simulation", "initial", "system", "ensemble")   # only for simulate runs
# an FMU file in place of ours, for each component of a preset system
FMU_KEYS = registry.fmu_keys()
EXCLUSIVE = {"orbit.altitude": "orbit.radius", "orbit.radius": "orbit.altitude"}

BASE_SCHEMA: dict[str, Key] = {
    "scenario.name": Key(str, "", "results folder name (default: the file name)", folder_name),
    "scenario.kind": Key(str, "", "what to compute", choices=KINDS),
    "scenario.description": Key(str, "", "one line naming the figure",
                                at_most_chars(caps.MAX_DESCRIPTION_CHARS), default=""),
    # ARPACK keeps 2k + 1 vectors of the 2n gyroscopic state (32 k n bytes: 0.6 GB at 200
    # modes of 100k DOFs) and its time grows as k²; the paper draws 10.
    "modes.count": Key(int, "1", "modes per definition, 1 to 200", in_range(Range(1, 200)),
                       default=10),
    # the length of a run is capped by its steps (caps.MAX_STEPS, checked with the step)
    "simulation.orbits": Key(float, "1", "run length in orbits (rounded to whole steps; at most "
                             f"{caps.MAX_STEPS:,} steps)", positive, default=10.0),
    # the Structure sub-steps at the communication step: the sub-step's bound is the step's
    "simulation.step": Key(float, "s", "communication step, at least 1 ms", substep, default=5.0),
    "simulation.algorithm": Key(str, "", "the master's algorithm: strong (one pass a step, the "
                                "panel–attitude loop closed inside the Structure's step, "
                                "docs/strong_coupling.md; iterative when an FMU gives no "
                                "preview), jacobi, gauss-seidel, or iterative (Gauss-Seidel "
                                "with rollback, quasi-Newton)", choices=ALGORITHMS,
                                default="strong"),
    "simulation.solver": Key(str, "", "cosim (the FMUs) or monolithic (the components "
                             "coupled directly)", choices=SOLVERS, default="cosim"),
    "simulation.extrapolation": Key(str, "", "input extrapolation of jacobi / gauss-seidel: "
                                    "zoh, linear, or auto (jacobi: zoh, gauss-seidel: linear)",
                                    choices=EXTRAPOLATIONS, default="auto"),
    "simulation.tolerance": Key(float, "1", "interface residual of iterative (and of strong's "
                                "fallback)",
                                positive, default=1e-9),
    # every pass steps every FMU again; fig19b settles to 1e-9 in 3.04 passes a step on average
    "simulation.max_iterations": Key(int, "1", "passes per step of iterative (and of strong's "
                                     "fallback), 1 to 1000",
                                     in_range(Range(1, 1000)), default=30),
    "simulation.fields_every": Key(int, "1", "steps between recorded w / tension fields",
                                   at_least_one, default=12),
    "simulation.fmu_dir": Key(str, "", "folder of the FMUs (built there when missing or old)",
                              default="fmus/dist"),
    **{key: Key(str, "", f"an FMU file to run as the {name} instead of ours (same ports and "
                "units)", default="")
       for name, key in FMU_KEYS.items()},
    # an ensemble of nudged runs (docs/predictability.md, scenario/members.py)
    "ensemble.members": Key(int, "1", "runs: 1 the run alone, 2 with its twin nudged by exactly "
                            "the sizes, more with the sizes times normal draws; at most "
                            f"{caps.MAX_MEMBERS}", in_range(Range(1, caps.MAX_MEMBERS)),
                            default=1),
    "ensemble.seed": Key(int, "1", "seed of the members' draws (recorded in summary.json)",
                         in_range(Range(0, 2 ** 63 - 1)), default=1),
    "ensemble.relative": Key(dict, "", "relative nudges {dotted key: size} of numeric keys of "
                             "the run: x (1 + size z); with members > 1 and no nudge, "
                             "{initial.rate_fraction = 1e-7}"),
    "ensemble.absolute": Key(dict, "", "absolute nudges {dotted key: size}: x + size z"),
    "ensemble.fraction": Key(float, "1", "the horizon's fraction f of an angle's amplitude, "
                             "in (0, 1)", in_range(Range(0.0, 1.0, low_open=True,
                                                         high_open=True)), default=0.1),
    "sweep.parameter": Key(str, "", "the dotted key to vary"),
    "sweep.values": Key(list, "", "the values it takes"),
    "sweep.grid": Key(dict, "", "instead of parameter and values: a table {dotted key: values}, "
                      "run at every combination (cartesian product, the first key slowest)"),
    "sweep.analysis": Key(str, "", "per point", choices=SWEEP_ANALYSES, default="modes"),
    "system.preset": Key(str, "", "the system the others change: 'paper' (Environment, "
                         "Attitude, Structure), 'sun' (with the Thermal component's δT and "
                         "the Sun to the Structure) or 'control' (with the AttitudeController's "
                         "torque on the bus)", choices=tuple(registry.PRESETS),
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


# {old dotted key: its new name}: the Environment's prescribed δT was [thermal], beside the
# Thermal component's [heat]; each section is now named for what it holds
RENAMED = {"thermal.delta_T": "delta_T.value", "thermal.profile": "delta_T.profile",
           "thermal.amplitude": "delta_T.amplitude",
           **{f"heat.{p.name}": f"heat_balance.{p.name}" for p in Thermal.ports("parameter")}}


def key_table() -> str:
    """The Markdown table of every scenario key (``docs/scenario_keys.md``): key, type, unit,
    meaning and default, in the schema's order."""
    def cell(text) -> str:
        return str(text).replace("|", "\\|")

    rows = ["| key | type | unit | meaning | default |", "|---|---|---|---|---|"]
    for key, spec in schema().items():
        kind = {float: "float", int: "integer", str: "string", list: "array",
                dict: "table"}[spec.type]
        meaning = spec.doc + (f" (one of {', '.join(spec.choices)})" if spec.choices else "")
        default = "" if spec.default is None else f"`{spec.default!r}`"
        rows.append(f"| `{key}` | {kind} | {cell(spec.unit)} | {cell(meaning)} | {default} |")
    return "\n".join(rows) + "\n"


if __name__ == "__main__":
    print(key_table(), end="")
