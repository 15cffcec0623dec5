"""Fixtures of the FMU tests: the FMUs, built once per session, and a factory of drivers."""
from __future__ import annotations

import pytest
from fmi_driver import Driver

from orchestrator.run.fmus import build_fmus


@pytest.fixture(scope="session")
def fmu_paths(tmp_path_factory):
    """{model name: path} of freshly built FMUs in a session temporary folder."""
    return build_fmus(tmp_path_factory.mktemp("fmus"))


@pytest.fixture
def driver(fmu_paths):
    """Factory of started ``Driver`` instances, freed at the end of the test."""
    made = []

    def make(name, **parameters):
        d = Driver(fmu_paths[name], f"{name}{len(made)}")
        made.append(d)
        return d.start(**parameters)

    yield make
    for d in made:
        d.close()
