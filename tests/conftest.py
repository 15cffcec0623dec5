"""Shared fixtures: the paper's orbits and models, computed once per test session."""
import math

import pytest

from components.structure.equilibrium import solve_equilibrium
from components.structure.floating_frame import FloatingFrameModel
from components.structure.params import StructureParams

MU_EARTH = 3.986004418e14          # m³/s² (docs/physics.md)
LEO_RADIUS = 6378.137e3 + 500e3    # m
GEO_RADIUS = 42164.17e3            # m


def orbit_rate(radius: float) -> float:
    return math.sqrt(MU_EARTH / radius ** 3)


@pytest.fixture(scope="session")
def solved():
    """solved(radius, delta_T=0, **params) -> (model, equilibrium), memoised."""
    cache = {}

    def get(radius, delta_T=0.0, **params):
        key = (radius, delta_T, tuple(sorted(params.items())))
        if key not in cache:
            model = FloatingFrameModel(StructureParams(**params), orbit_rate(radius))
            cache[key] = (model, solve_equilibrium(model, delta_T))
        return cache[key]

    return get


# the small equilibrium scenario of the command-line tests
SMALL = """[scenario]
name = "small"
kind = "equilibrium"
description = "4 x 3 sub-panels at LEO"
[panel]
nx = 4
ny = 3
[tethers]
diameter = 2.8e-3
"""

# a one-point sweep of it (the command-line tests of sweeps: the engine, the folder)
SWEEP = """[scenario]
name = "sw"
kind = "sweep"
[panel]
nx = 4
ny = 3
[sweep]
parameter = "tethers.diameter"
values = [2.8e-3]
analysis = "equilibrium"
"""


@pytest.fixture
def small(tmp_path, monkeypatch):
    """A small equilibrium scenario; the working directory is the empty ``tmp_path``."""
    monkeypatch.chdir(tmp_path)
    path = tmp_path / "small.toml"
    path.write_text(SMALL, encoding="utf-8")
    return path
