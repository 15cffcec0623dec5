"""Adding a component: a toy constant torque source (tests/toy/: its class, its FMU script,
its registry entry and a scenario — no other file) runs in the paper's system through the TOML
path, co-simulated and monolithic, and through an exported SSP archive; the attitude holds the
static offset of a constant roll torque on the gravity-gradient libration.

Closed form (docs/physics.md): the roll row of Eq. (2) at rest, 4n²(Iy − Iz) φ = τ_x, gives
φ = τ_x / (4n²(Iy − Iz)) for the rigid system. The flexible system's static offset is
τ_x (K⁻¹)_roll,roll with K the stiffness of Eq. (2) at its equilibrium: the panel's static
coupling makes it 5.6e-4 larger here. Started at that offset, the system is at rest in
equilibrium and must stay there.
"""
from __future__ import annotations

import csv
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from components.orbit import CircularOrbit
from components.structure.equilibrium import solve_equilibrium
from components.structure.floating_frame import FloatingFrameModel
from components.structure.params import StructureParams
from orchestrator.scenario import registry
from orchestrator.cli import main

TOY = Path(__file__).resolve().parents[1] / "toy"
SCENARIO = TOY / "constant_torque.toml"
TORQUE_X = 5.0e4                     # [N m], as in the scenario


@pytest.fixture(scope="module", autouse=True)
def toy_entry():
    """The toy's entry registered for this module's tests, and removed after."""
    sys.path.insert(0, str(TOY))
    from torque_entry import ENTRY

    registry.register(ENTRY)
    yield ENTRY
    registry.unregister(ENTRY.name)
    sys.path.remove(str(TOY))


def rigid_offset() -> float:
    n = CircularOrbit.from_altitude(500e3).rate
    ix, iy, iz = StructureParams().rigid_inertia
    return TORQUE_X / (4.0 * n * n * (iy - iz))


@pytest.fixture(scope="module")
def flexible_offset() -> float:
    """τ_x (K⁻¹)_roll,roll of the paper's model at LEO, its taut set at equilibrium [rad]."""
    model = FloatingFrameModel(StructureParams(), CircularOrbit.from_altitude(500e3).rate)
    taut = solve_equilibrium(model, 0.0).taut
    unit = np.zeros(model.n_dofs)
    unit[0] = 1.0
    return float(TORQUE_X * model.stiffness(taut).factorize()(unit)[0])


def roll_history(out: Path) -> dict[str, np.ndarray]:
    with open(out / "timeseries.csv", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    data = np.array(rows[1:], float)
    return {name: data[:, i] for i, name in enumerate(rows[0])}


def run(tmp_path: Path, solver: str, offset: float) -> dict[str, np.ndarray]:
    out = tmp_path / solver
    status = main(["run", str(SCENARIO), "--out", str(out), "--set",
                   f"simulation.solver={solver!r}", "--set",
                   f"system.parameters={{Attitude={{roll0={offset!r}}}}}"])
    assert status == 0
    return roll_history(out)


def test_the_flexible_static_offset_is_the_closed_form(flexible_offset):
    """Within the panel's static coupling, which the stiff 2.8 mm tethers keep at 5.6e-4
    (K_θδ K_δδ⁻¹ K_δθ against 4n²(Iy − Iz)): 1e-3."""
    assert abs(flexible_offset / rigid_offset() - 1.0) < 1e-3


@pytest.mark.parametrize("solver", ["cosim", "monolithic"])
def test_a_constant_torque_holds_the_static_offset(tmp_path, flexible_offset, solver):
    """Half an orbit from rest at the offset: roll stays there to 5e-6 of it — the
    linearisation's error, the gravity-gradient torque's sin 2φ / 2 against φ, is (2/3) φ²
    = 8.5e-7 of it and the start puts the panel at its own static state, so the bound is a few
    φ²; pitch and yaw stay at rest (1e-8 rad, against a 1.1e-3 rad offset)."""
    r = run(tmp_path, solver, flexible_offset)
    roll = r["Attitude.roll"]
    assert len(roll) == 569, "half an orbit of 5 s steps and t0"
    assert np.max(np.abs(roll - flexible_offset)) < 5e-6 * flexible_offset
    assert np.max(np.abs(r["Attitude.pitch"])) < 1e-8
    assert np.max(np.abs(r["Attitude.yaw"])) < 1e-8
    assert np.all(r["Torque.torque_x"] == TORQUE_X), "the toy's output is recorded"


def test_the_exported_archive_runs_the_added_component(tmp_path, flexible_offset):
    """The SSP export carries the toy's FMU and connections; our master runs the archive
    as it runs the scenario file: the same roll to 1e-12 rad."""
    sets = ["--set", f"system.parameters={{Attitude={{roll0={flexible_offset!r}}}}}",
            "--set", "simulation.orbits=0.1"]
    archive = tmp_path / "torque.ssp"
    assert main(["export-ssp", str(SCENARIO), "-o", str(archive), *sets]) == 0
    with zipfile.ZipFile(archive) as zf:
        assert "resources/Torque.fmu" in zf.namelist()
    assert main(["run", str(archive), "--out", str(tmp_path / "ssp")]) == 0
    assert main(["run", str(SCENARIO), "--out", str(tmp_path / "toml"), *sets]) == 0
    ssp, toml = roll_history(tmp_path / "ssp"), roll_history(tmp_path / "toml")
    assert np.max(np.abs(ssp["Attitude.roll"] - toml["Attitude.roll"])) < 1e-12
    assert np.max(np.abs(ssp["Attitude.roll"] - flexible_offset)) < 5e-6 * flexible_offset
