"""The toy paper-profile thermal model's registry entry (no scenario keys: its one parameter,
noon at ν = π/2, is the Environment's default)."""
from pathlib import Path

from orchestrator.scenario.registry import ComponentEntry
from paper_thermal import PaperThermal

HERE = Path(__file__).resolve().parent

ENTRY = ComponentEntry("PaperThermal", PaperThermal, HERE / "paper_thermal_fmu.py",
                       bundle=(HERE / "paper_thermal",))
