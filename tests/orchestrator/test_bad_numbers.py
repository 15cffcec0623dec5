"""Every bad number is bad input (issue 15): values that overflow when converted or squared,
integers beyond int64 or beyond what a key allows, sub-steps and runs beyond what the machine
can do, texts and sweeps beyond their caps. Each exits 2 before anything is written, with a
message naming the key and the value cut to ~100 characters; each bound admits the physical
values next to it."""
import itertools
import os
import subprocess
import sys
from pathlib import Path

import pytest

from orchestrator.safety import caps
from orchestrator.cli import main
from orchestrator.scenario.file import load

STATIC = """[scenario]
kind = "equilibrium"
[panel]
nx = 4
ny = 3
"""
DYNAMIC = """[scenario]
kind = "simulate"
[simulation]
orbits = 0.01
step = 5.0
"""
LONGEST_MESSAGE = 400           # a message names the key and ~100 characters of the value


def _refused(tmp_path, capsys, text, sets, *words):
    """Run the scenario ``text`` with ``sets``: exit 2, the ``words`` in the message, a short
    message, no results folder."""
    path = tmp_path / "scenario.toml"
    path.write_text(text, encoding="utf-8")
    out = tmp_path / "out"
    status = main(["run", str(path), "--out", str(out), *[x for s in sets for x in ("--set", s)]])
    message = capsys.readouterr().err
    assert status == 2, f"bad input must exit 2: {message[:300]}"
    for word in words:
        assert word in message, f"{word!r} not in {message[:300]!r}"
    assert len(message) < LONGEST_MESSAGE, f"a {len(message)}-character message"
    assert not out.exists(), "bad input must write nothing"
    return message


@pytest.mark.parametrize("text, setting, words", [
    # 1 followed by 400 zeros is a TOML integer that no float holds
    (STATIC, "panel.mass=1" + "0" * 400, ("panel.mass = 1000", "...", "±1e+30")),
    (STATIC, "panel.subpanel_size=5e-324", ("panel.subpanel_size = 5e-324", "[1e-06, 1e+06]")),
    (STATIC, "panel.nx=99999999999999999999", ("panel.nx = 99999999999999999999", "integer")),
    (STATIC, "orbit.altitude=1e200", ("orbit.altitude = 1e+200",)),
    (STATIC, "orbit.altitude=1e10", ("orbit.altitude = 10000000000.0", "must be in (0, ")),
    (STATIC, "orbit.radius=6e6", ("orbit.radius = 6000000.0", "(6378137, 9.25e+08]")),
    (STATIC, "delta_T.value=1e29", ("delta_T.value = 1e+29", "[-1000, 1000]")),
    (STATIC, "modes.count=1000000", ("modes.count = 1000000", "[1, 200]")),
    (DYNAMIC, "simulation.step=5e-324", ("simulation.step = 5e-324", ">= 0.001")),
    (DYNAMIC, "simulation.orbits=1e308", ("simulation.orbits = 1e+308",)),
    (DYNAMIC, "simulation.max_iterations=9223372036854775808",
     ("simulation.max_iterations = 9223372036854775808", "integer")),
    (DYNAMIC, "initial.rate_fraction=1e29", ("initial.rate_fraction = 1e+29",)),
    (DYNAMIC, "delta_T.amplitude=1e29", ("delta_T.amplitude = 1e+29", "[0, 200]")),
])
def test_a_number_out_of_its_range_is_bad_input(tmp_path, capsys, text, setting, words):
    _refused(tmp_path, capsys, text, [setting], *words)


@pytest.mark.parametrize("substep, words", [
    ("5e-324", ("simulation.attitude_substep = 5e-324", ">= 0.001")),   # 10^324 sub-steps
    ("1e-300", ("simulation.attitude_substep = 1e-300", ">= 0.001")),   # hung
    ("4e-3", ("simulation.attitude_substep = 0.004 s", "simulation.step = 5.0 s / 1000"))])
def test_an_attitude_substep_below_1_ms_or_a_thousandth_of_the_step_is_bad_input(
        tmp_path, capsys, substep, words):
    """5e-324 s asked for 10^324 sub-steps a step (SIGSEGV), 1e-300 s hung."""
    _refused(tmp_path, capsys, DYNAMIC, [f"simulation.attitude_substep={substep}"], *words)


def test_an_attitude_substep_of_a_thousandth_of_the_step_is_accepted(tmp_path):
    scenario = load(_file(tmp_path, DYNAMIC), ["simulation.attitude_substep=5e-3"])
    assert scenario.values["simulation.attitude_substep"] == 5e-3


def _file(folder, text):
    path = folder / "ok.toml"
    path.write_text(text, encoding="utf-8")
    return path


def test_a_run_of_more_steps_than_the_machine_can_do_is_bad_input(tmp_path, capsys):
    """1e9 orbits were accepted with a 2.3e9 s estimate."""
    message = _refused(tmp_path, capsys, DYNAMIC, ["simulation.orbits=1e9"],
                       "simulation.orbits = 1000000000.0", "1.14e+12 steps", "1,000,000")
    assert "simulation.step = 5.0 s" in message


def test_a_run_within_the_step_cap_is_accepted(tmp_path):
    longest = caps.MAX_STEPS * 5.0 / 5676.978 * 0.999      # orbits of 1e6 steps of 5 s
    steps = load(_file(tmp_path, DYNAMIC), [f"simulation.orbits={longest}"]).simulation_steps()
    assert caps.MAX_STEPS * 0.99 < steps <= caps.MAX_STEPS


def test_a_mesh_beyond_the_memory_budget_is_bad_input_with_its_estimate(tmp_path, capsys):
    message = _refused(tmp_path, capsys, STATIC, ["panel.elements_per_subpanel=200"],
                       "panel.elements_per_subpanel = 200", "DOFs) needs ~", "GiB")
    assert f"{caps.MEMORY_BUDGET / caps.GIB:.1f} GiB" in message


def test_a_simulation_is_estimated_with_its_time_step(tmp_path, capsys):
    """The tether responses of the time step grow as tethers × DOFs: a 100 × 100 panel fits
    for its statics but not for a simulation."""
    from components.structure.params import StructureParams

    params = StructureParams(nx=100, ny=100)
    assert caps.structure_complaint(params, dynamic=False) is None
    assert caps.structure_complaint(params, dynamic=True) is not None
    _refused(tmp_path, capsys, DYNAMIC, ["panel.nx=100", "panel.ny=100"], "to simulate")


MEASURE = """
import json, resource, sys
from components.structure.model import Structure
rss = lambda: resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
start = rss()
s = Structure(nx=30, ny=28)
s.initialize(0.0)
s.step(0.0, 5.0)
print(json.dumps(rss() - start))
"""


def test_the_memory_estimate_bounds_a_measured_simulation():
    """Peak RSS of a 30 × 28 Structure's initialisation and first step (2,697 DOFs, 899
    tethers: the tether responses dominate) is below the estimate, and the estimate is not
    more than 3 × what it needs (115 MB measured against ~255 MB estimated with the base)."""
    from components.structure.params import StructureParams

    result = subprocess.run([sys.executable, "-c", MEASURE], capture_output=True, text=True,
                            timeout=600, env=os.environ | {"OPENBLAS_NUM_THREADS": "1"},
                            cwd=Path(caps.__file__).resolve().parents[1])
    assert result.returncode == 0, result.stderr[-2000:]
    used = int(result.stdout.split()[-1])
    estimate = caps.structure_bytes(StructureParams(nx=30, ny=28), dynamic=True)
    assert used < estimate - caps.BASE_BYTES * 0.5, (used, estimate)
    assert estimate < 3 * (used + caps.BASE_BYTES), (used, estimate)


def test_a_text_beyond_its_cap_is_bad_input_and_not_echoed(tmp_path, capsys):
    """A 5 MB scenario.description hung the figures; a 1 MB one is refused at once."""
    message = _refused(tmp_path, capsys, STATIC, ['scenario.description="' + "x" * 10**6 + '"'],
                       "scenario.description = 'xxx", "characters")
    assert "xxx..." in message


def test_an_unknown_keys_huge_value_is_cut_in_the_message(tmp_path, capsys):
    """An unknown key's error echoed its whole 50 MB value."""
    _refused(tmp_path, capsys, STATIC, ['tethers.colour="' + "y" * 10**6 + '"'],
             "tethers.colour = 'yyy", "unknown key")


def test_a_scenario_file_beyond_its_cap_is_bad_input(tmp_path, capsys):
    text = STATIC + "# " + "z" * caps.MAX_SCENARIO_BYTES + "\n"
    _refused(tmp_path, capsys, text, [], "bytes, more than the 1,048,576")


def test_an_integer_of_5000_digits_is_bad_input(tmp_path, capsys):
    """Python refuses to convert an integer of more than 4300 digits: a ValueError that is
    not a TOMLDecodeError."""
    _refused(tmp_path, capsys, STATIC + "[bus]\nmass = " + "7" * 5000 + "\n", [],
             "not a valid TOML file")
    _refused(tmp_path, capsys, STATIC, ["bus.mass=" + "7" * 5000], "bus.mass = '777",
             "not a TOML value")


def test_a_grid_beyond_the_sweep_cap_is_refused_before_a_point_is_made(tmp_path, capsys,
                                                                       monkeypatch):
    """A 10^7-point grid spent 120 s and 2.9 GB validating; the cap is checked on the sizes,
    before any combination is made."""
    values = ", ".join(str(2e-3 + 1e-6 * k) for k in range(100))
    grid = (STATIC.replace('"equilibrium"', '"sweep"') + '[sweep]\nanalysis = "equilibrium"\n'
            f'[sweep.grid]\n"tethers.diameter" = [{values}]\n"bus.mass" = [{values}]\n'
            f'"panel.mass" = [{values}]\n"panel.core_height" = [{values}]\n')

    def no_product(*args):
        raise AssertionError("the points of the grid were made")

    monkeypatch.setattr(itertools, "product", no_product)
    _refused(tmp_path, capsys, grid, [], "100 x 100 x 100 x 100 = 100,000,000 points")


def test_sweep_values_beyond_the_cap_are_bad_input(tmp_path, capsys):
    values = ", ".join(["2e-3"] * (caps.MAX_SWEEP_POINTS + 1))
    sweep = (STATIC.replace('"equilibrium"', '"sweep"') + '[sweep]\nanalysis = "equilibrium"\n'
             f'parameter = "tethers.diameter"\nvalues = [{values}]\n')
    _refused(tmp_path, capsys, sweep, [], "sweep.values", "10,001 values, more than 10,000")


@pytest.mark.parametrize("table, words", [
    ("{Attitude = {Ixx = 1" + "0" * 400 + "}}", ("Attitude.Ixx", "Ixx = 1000", "±1e+30")),
    # an FMI 2 Integer is a 32-bit int: 2^40 would wrap in the FMU
    ("{Structure = {nx = 1099511627776}}", ("Structure.nx", "nx = 1099511627776",
                                            "(an FMI 2 Integer)")),
])
def test_a_component_parameter_beyond_what_its_port_takes_is_bad_input(tmp_path, capsys,
                                                                         table, words):
    _refused(tmp_path, capsys, DYNAMIC + f"[system]\nparameters = {table}\n", [], *words)
