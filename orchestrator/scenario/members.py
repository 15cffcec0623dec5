"""The members of an ensemble (docs/predictability.md): member 0 is the run itself, member 1
its twin nudged by exactly the stated sizes, members 2… nudged by the sizes times standard
normal draws of a recorded seed. A relative size s nudges a value x to x (1 + s z), an absolute
one to x + s z; an integer key is rounded after the nudge. The scenario's ensemble keys are
checked here (``checked_nudges``)."""
from __future__ import annotations

from pathlib import Path
from typing import Any, Callable

import numpy as np

from components.ports import shown
from orchestrator.safety.errors import BadInput, named
from orchestrator.scenario.keys import positive, type_complaint
from orchestrator.scenario.schema import sweepable

# the nudge of an ensemble that names none: the initial rates by one part in 10⁷
DEFAULT_RELATIVE = {"initial.rate_fraction": 1e-7}
TABLES = ("ensemble.relative", "ensemble.absolute")     # in the order of the draws


def draws(members: int, keys: int, seed: int) -> np.ndarray:
    """z (members, keys): 0 for member 0, 1 for member 1, standard normal draws of
    ``numpy.random.default_rng(seed)`` for the others, member by member."""
    z = np.zeros((members, keys))
    if members > 1:
        z[1] = 1.0
    if members > 2:
        z[2:] = np.random.default_rng(seed).standard_normal((members - 2, keys))
    return z


def nudged(values: dict[str, Any], relative: dict[str, float], absolute: dict[str, float],
           z: np.ndarray) -> dict[str, Any]:
    """The nudged values {key: value} of one member's draws ``z`` (one per key, the relative
    keys first, each table in its order)."""
    out = {}
    for (key, size), zk in zip([*relative.items(), *absolute.items()], z):
        base = values[key]
        value = base * (1.0 + size * zk) if key in relative else base + size * zk
        out[key] = round(value) if isinstance(base, int) else float(value)
    return out


def member_values(values: dict[str, Any], members: int, seed: int,
                  relative: dict[str, float], absolute: dict[str, float]
                  ) -> list[dict[str, Any]]:
    """The nudged keys of every member, member 0's unchanged ({key: value} each)."""
    z = draws(members, len(relative) + len(absolute), seed)
    return [nudged(values, relative, absolute, row) for row in z]


def checked_nudges(values: dict[str, Any], path: Path, check: Callable[..., Any]
                   ) -> dict[str, Any]:
    """The ensemble keys of a scenario's ``values`` checked (``check(key, value, where)``
    checks one value like the file): only for a simulation; the nudged keys numeric keys of
    the run, their sizes > 0, every member's values valid — a twin's at least, which
    ``ssps converge`` runs; the default nudge when an ensemble names none. Returns the
    nudge tables {``ensemble.relative``, ``ensemble.absolute``: {key: size}} ({} for a run
    alone without tables); BadInput naming the key otherwise."""
    given = sorted(k for k in values if k in TABLES)
    members = values["ensemble.members"]
    if values["scenario.kind"] != "simulate" and (members > 1 or given):
        raise BadInput(f"{path}: ensemble.members = {members}: only for "
                       f"scenario.kind = 'simulate'")
    if members == 1 and not given:
        return {}
    tables = {k: values.get(k, {}) for k in TABLES}
    if not any(tables.values()):
        tables["ensemble.relative"] = dict(DEFAULT_RELATIVE)
    numeric = set(sweepable()) | {"initial.rate_fraction"}
    for table, nudges in tables.items():
        for key, size in nudges.items():
            where = f"{path}: {table}.{named(key)}"
            if key not in numeric:
                raise BadInput(f"{where}: expected a numeric key of the run "
                               f"({', '.join(sorted(numeric))})")
            if key in tables["ensemble.relative"] and table == "ensemble.absolute":
                raise BadInput(f"{where}: nudged both relatively and absolutely")
            if key not in values:
                raise BadInput(f"{where}: the run has no value of {named(key)} to nudge")
            complaint = type_complaint(float, "", size) or positive(float(size))
            if complaint:
                raise BadInput(f"{where} = {shown(size)}: {complaint}")
    out = {k: {key: float(x) for key, x in t.items()} for k, t in tables.items()}
    for i, nudged in enumerate(member_values(values, max(members, 2), values["ensemble.seed"],
                                             *out.values())):
        for key, x in nudged.items():
            check(key, x, f"{path}: ensemble member {i}: ")
    return out
