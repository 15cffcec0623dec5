"""The toy torque source's registry entry: its class, FMU script, scenario keys
(``[torque] x, y, z`` [N m]) and how a scenario sets its parameters."""
from pathlib import Path

from orchestrator.scenario.keys import Key
from orchestrator.scenario.registry import ComponentEntry
from torque_source import ConstantTorque

HERE = Path(__file__).resolve().parent

ENTRY = ComponentEntry(
    "ConstantTorque", ConstantTorque, HERE / "torque_source_fmu.py",
    keys={f"torque.{ax}": Key(float, "N m", f"constant torque about {ax}_B", default=0.0)
          for ax in "xyz"},
    parameters=lambda scenario: {f"torque_{ax}0": scenario.values[f"torque.{ax}"]
                                 for ax in "xyz"},
    bundle=(HERE / "torque_source",))
