"""The toy growth source's registry entry: its class, FMU script, scenario keys
(``[toy] rate`` [rad/s], ``growth`` [1/s]) and how a scenario sets its parameters."""
from pathlib import Path

from growth_source import GrowthSource
from orchestrator.scenario.keys import Key, positive
from orchestrator.scenario.registry import ComponentEntry

HERE = Path(__file__).resolve().parent

ENTRY = ComponentEntry(
    "GrowthSource", GrowthSource, HERE / "growth_source_fmu.py",
    keys={"toy.rate": Key(float, "rad/s", "initial rate r₀", default=0.0),
          "toy.growth": Key(float, "1/s", "saddle rate λ", positive, default=1e-4)},
    parameters=lambda scenario: {"rate0": scenario.values["toy.rate"],
                                 "growth": scenario.values["toy.growth"]},
    bundle=(HERE / "growth_source",))
