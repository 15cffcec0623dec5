"""One pass through a run (issue 20): a scenario's system is described once and each FMU is
instantiated once per run, whether the run comes from a TOML file or from its SSP export, and
both write the same set of files through the one folder protocol."""
from pathlib import Path

import pytest

from orchestrator.cli import main
from orchestrator.master.fmu_slave import FMUSlave
from orchestrator.run.folder import OUTPUTS
from orchestrator.scenario import file as scenario_file

REPO = Path(__file__).resolve().parents[2]
FIG19B = REPO / "scenarios" / "paper" / "fig19b_dynamics_leo_thermal.toml"
FMU_DIR = REPO / "fmus" / "dist"
# 23 steps of 5 s: two field records (every 12 steps), so every figure is drawn
SHORT = ["--set", "simulation.orbits=0.02", "--set", f"simulation.fmu_dir='{FMU_DIR}'"]
PAPER_SYSTEM = ["Attitude", "Environment", "Structure"]


@pytest.fixture
def loads(monkeypatch):
    """The instance names of every FMU instantiated (``FMUSlave._load``), in order."""
    names = []
    original = FMUSlave._load

    def counted(self, name):
        names.append(name)
        return original(self, name)

    monkeypatch.setattr(FMUSlave, "_load", counted)
    return names


@pytest.fixture
def described(monkeypatch):
    """How many times a scenario's system structure is described."""
    calls = []
    original = scenario_file.describe

    def counted(scenario):
        calls.append(scenario.name)
        return original(scenario)

    monkeypatch.setattr(scenario_file, "describe", counted)
    return calls


def test_a_toml_run_describes_its_system_once_and_loads_each_fmu_once(tmp_path, loads,
                                                                      described):
    assert main(["run", str(FIG19B), "--out", str(tmp_path / "toml"), *SHORT]) == 0
    assert sorted(loads) == PAPER_SYSTEM, f"each FMU instantiated once: {loads}"
    assert described == ["fig19b_dynamics_leo_thermal"], f"described once: {described}"


def test_an_ssp_run_loads_each_fmu_once_and_writes_what_the_toml_run_writes(tmp_path, loads):
    archive = tmp_path / "fig19b.ssp"
    assert main(["export-ssp", str(FIG19B), "-o", str(archive), *SHORT]) == 0
    loads.clear()
    assert main(["run", str(archive), "--out", str(tmp_path / "ssp")]) == 0
    assert sorted(loads) == PAPER_SYSTEM, f"each FMU instantiated once: {loads}"
    assert main(["run", str(FIG19B), "--out", str(tmp_path / "toml"), *SHORT]) == 0
    toml = sorted(p.name for p in (tmp_path / "toml").iterdir())
    ssp = sorted(p.name for p in (tmp_path / "ssp").iterdir())
    assert ssp == toml, "a TOML run and the SSP export of it write the same files"
    assert {"deformation_history.png", "fields.npz", "euler_angles.png"} <= set(toml)
    assert set(toml) <= set(OUTPUTS), "every file written is one the protocol removes first"
