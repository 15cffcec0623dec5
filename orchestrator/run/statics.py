"""The statics of a scenario: its equilibrium under the tidal and thermal loads (with slack
tethers) and, if asked, its natural modes by both definitions, as summary entries."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from components.structure.equilibrium import NoStableEquilibrium, solve_equilibrium
from components.structure.floating_frame import FloatingFrameModel
from components.structure.modes import natural_modes
from orchestrator.safety.atomic import plain
from orchestrator.scenario.file import Scenario

DEFINITIONS = ("undamped", "gyroscopic")   # K φ = ω² M φ (the paper's); with G
SHARES = ("roll", "pitch", "yaw", "panel")


@dataclass
class Solution:
    """One analysed configuration: its equilibrium and modes by definition (maybe none)."""

    equilibrium: Any
    modes: dict[str, list] = field(default_factory=dict)


def solve(scenario: Scenario, with_modes: bool) -> Solution:
    """Equilibrium of ``scenario`` and, if asked, both kinds of modes, sorted by frequency."""
    physics = scenario.physics()
    model = FloatingFrameModel(physics.params, physics.orbit.rate)
    equilibrium = solve_equilibrium(model, physics.delta_T)
    if not with_modes:
        return Solution(equilibrium)
    count = scenario.values["modes.count"]
    modes = {d: sorted(natural_modes(model, equilibrium, kind=d, count=count),
                       key=lambda m: m.frequency_Hz) for d in DEFINITIONS}
    return Solution(equilibrium, modes)


def equilibrium_summary(equilibrium) -> dict[str, Any]:
    """The equilibrium's figures, ``eq.summary()`` [m, N, rad, counts], as plain Python."""
    return {k: plain(v) for k, v in equilibrium.summary().items()}


def modes_summary(modes: dict[str, list]) -> dict[str, list[dict]]:
    """Per definition, the modes as {frequency_Hz, label, shares}, sorted by frequency."""
    return {d: [{"frequency_Hz": float(m.frequency_Hz), "label": m.label,
                 "shares": {s: float(m.shares[s]) for s in SHARES}} for m in ms]
            for d, ms in modes.items()}


def no_equilibrium(exc: NoStableEquilibrium) -> str:
    """The summary's ``error`` of a configuration without a stable equilibrium."""
    text = str(exc)
    return text if text.startswith("no stable equilibrium") else f"no stable equilibrium: {text}"


