"""Sweeps over a grid of several keys: every combination in a fixed order, the same checks as a
one-key sweep, one table row per point with a column per key, and failed points named with
all their coordinates."""
import csv
import io
import json

import pytest

from components.orbit import EARTH_RADIUS
from orchestrator.cli import main
from orchestrator.safety.errors import BadInput
from orchestrator.scenario.file import load

# 1.3e-4 m tethers cannot hold the panel at LEO (no stable equilibrium below ~1.39e-4 m); the
# 2.8e-3 m default holds it with every tether taut at δT = 0, and at δT = −1 K.
GRID = """[scenario]
name = "grid"
kind = "sweep"
[sweep]
analysis = "equilibrium"
[sweep.grid]
"tethers.diameter" = [1.3e-4, 2.8e-3]
"delta_T.value" = [0.0, -1.0]
"""


def write(tmp_path, text, name="grid.toml"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def test_grid_points_are_the_cartesian_product_first_key_slowest(tmp_path):
    scenario = load(write(tmp_path, GRID))
    points = scenario.sweep_points()
    assert [value for value, _ in points] == [
        {"tethers.diameter": 1.3e-4, "delta_T.value": 0.0},
        {"tethers.diameter": 1.3e-4, "delta_T.value": -1.0},
        {"tethers.diameter": 2.8e-3, "delta_T.value": 0.0},
        {"tethers.diameter": 2.8e-3, "delta_T.value": -1.0}]
    for value, point in points:
        physics = point.physics()
        assert physics.params.tether_diameter == value["tethers.diameter"]
        assert physics.delta_T == value["delta_T.value"]
    assert scenario.sweep_keys() == ["tethers.diameter", "delta_T.value"]


def test_grid_of_altitudes_sets_the_orbit(tmp_path):
    text = GRID.replace('"delta_T.value" = [0.0, -1.0]', '"orbit.altitude" = [5e5, 1e6]')
    radii = [p.physics().orbit.radius for _, p in load(write(tmp_path, text)).sweep_points()]
    assert radii == [EARTH_RADIUS + 5e5, EARTH_RADIUS + 1e6] * 2


@pytest.mark.parametrize("replace, expected", [
    (('"delta_T.value" = [0.0, -1.0]', '"delta_T.value" = [0.0, "hot"]'),
     "sweep.grid.delta_T.value[1]"),
    (('"delta_T.value" = [0.0, -1.0]', '"delta_T.value" = []'), "non-empty array"),
    (('"delta_T.value" = [0.0, -1.0]', '"panel.joints" = ["pinned"]'),
     "sweep.grid.panel.joints: expected a numeric key"),
    (('"delta_T.value" = [0.0, -1.0]', '"orbit.altitude" = [5e5]\n"orbit.radius" = [7e6]'),
     "give one of them"),
    (('analysis = "equilibrium"', 'analysis = "equilibrium"\nparameter = "orbit.radius"'),
     "give either sweep.grid or sweep.parameter"),
    (('"tethers.diameter" = [1.3e-4, 2.8e-3]', '"tethers.diameter" = [-1e-3, 2.8e-3]'),
     "-0.001"),
])
def test_bad_grid_names_key_and_value(tmp_path, replace, expected):
    with pytest.raises(BadInput) as err:
        load(write(tmp_path, GRID.replace(*replace)))
    assert expected in str(err.value), str(err.value)


def test_grid_sweep_table_has_a_column_per_key_and_names_failed_points(tmp_path, capsys):
    path = write(tmp_path, GRID)
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--scheduler", "none"]) == 0
    out = tmp_path / "out"
    rows = list(csv.reader(io.StringIO((out / "sweep.csv").read_text())))
    assert rows[0][:3] == ["tethers.diameter", "delta_T.value", "status"]
    assert [r[:2] for r in rows[1:]] == [["0.00013", "0.0"], ["0.00013", "-1.0"],
                                          ["0.0028", "0.0"], ["0.0028", "-1.0"]]
    assert [r[2] == "ok" for r in rows[1:]] == [False, False, True, True], rows
    sweep = json.loads((out / "summary.json").read_text())["sweep"]
    assert sweep["parameters"] == ["tethers.diameter", "delta_T.value"]
    assert sweep["grid"] == {"tethers.diameter": [1.3e-4, 2.8e-3], "delta_T.value": [0.0, -1.0]}
    slack = [p["equilibrium"]["slack_count"] for p in sweep["points"][2:]]
    assert slack[0] == 0 and slack[1] >= slack[0], "δT < 0 lifts the edges off their tethers"
    err = capsys.readouterr().err
    assert "tethers.diameter = 0.00013, delta_T.value = -1.0: no stable equilibrium" in err, err
    assert (out / "sweep.png").stat().st_size > 0
