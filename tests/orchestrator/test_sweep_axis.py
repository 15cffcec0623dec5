"""The sweep figures' axis rule (``drawing.log_spaced``), on the values of the project's own sweep
scenarios: the paper draws Fig. 7's diameters on a log axis and Fig. 17's amplitudes on a
linear one; a conductance sweep 2…200 W/(m² K) reads only on a log axis."""
import tomllib
from pathlib import Path

import pytest

from orchestrator.results.drawing import log_spaced

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"


def swept_values(relative):
    return tomllib.loads((SCENARIOS / relative).read_text(encoding="utf-8"))["sweep"]["values"]


@pytest.mark.parametrize("relative, logarithmic", [
    ("paper/fig07_diameter_sweep_leo.toml", True),
    ("paper/fig17_amplitude_sweep_leo.toml", False),
    ("sun/sweeps/conductance_leo_pinned.toml", True),
    ("sun/sweeps/beta_leo_pinned.toml", False),         # starts at β = 0
])
def test_the_project_sweeps_get_the_paper_axes(relative, logarithmic):
    assert log_spaced(swept_values(relative)) is logarithmic


def test_log_axis_needs_positive_values_over_a_decade():
    assert not log_spaced([])
    assert not log_spaced([1.0, 2.0, 4.0, 8.0])         # geometric, but under a decade
    assert not log_spaced([-1.0, 10.0, 100.0])
    assert log_spaced([1.0, 100.0])
    assert log_spaced([1.0, 10.0, 100.0, 1000.0])
    assert not log_spaced([1.0, 334.0, 667.0, 1000.0])  # even steps over three decades
