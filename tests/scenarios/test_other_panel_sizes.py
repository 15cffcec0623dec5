"""A panel of another size than the paper's 15 × 14 sub-panels in a simulation.

The Structure's field outputs ``w[i,j]``, ``tension[i,j]`` are named by its tether nodes, so its
port table depends on ``panel.nx``, ``panel.ny`` (``PortedComponent.ports_for``). The monolithic
solve's in-process slaves take the table of their parameters: a 6 × 5 panel runs and records
its 7 × 6 nodes (it stopped with ``KeyError: 'w[0,6]'``). Our FMUs are built with the default
table (an FMU's variables are fixed when it is built), so the co-simulation of such a panel is
bad input naming the keys and the way out (it failed after loading, in the FMU's
initialisation)."""
import csv

import numpy as np

from orchestrator.cli import main

FIG19A = "scenarios/paper/fig19a_dynamics_leo.toml"
SIZE = ["--set", "panel.nx=6", "--set", "panel.ny=5"]
EQUILIBRIUM = """[scenario]
name = "eq"
kind = "equilibrium"
[panel]
nx = 6
ny = 5
"""


def test_the_monolithic_solve_runs_a_panel_of_another_size(tmp_path):
    """Fig. 19(a)'s system (no δT) on a 6 × 5 panel starts, at rest in the orbital frame, in
    the statics' equilibrium of that panel: its recorded fields at t = 0 are the equilibrium's
    deflection and tensions node by node (to round-off: both solve the same equilibrium
    equations, one through the dynamics' initial state, the other through ``ssps run`` of an
    equilibrium scenario), at the 7 × 6 nodes' coordinates."""
    run, statics = tmp_path / "run", tmp_path / "statics"
    assert main(["run", FIG19A, "--out", str(run), *SIZE, "--set", "simulation.orbits=0.02",
                 "--set", "simulation.solver='monolithic'"]) == 0
    (tmp_path / "eq.toml").write_text(EQUILIBRIUM)
    assert main(["run", str(tmp_path / "eq.toml"), "--out", str(statics)]) == 0
    fields = np.load(run / "fields.npz")
    assert fields["w"].shape[1:] == (7, 6) and fields["tension"].shape[1:] == (7, 6)
    np.testing.assert_array_equal(fields["x_nodes"], 100.0 * np.arange(-3, 4))
    np.testing.assert_array_equal(fields["y_nodes"], 100.0 * np.arange(-2.5, 3.0))
    w, tension = np.zeros((7, 6)), np.zeros((7, 6))
    for row in csv.DictReader((statics / "equilibrium_nodes.csv").open()):
        i, j = int(row["i"]), int(row["j"])
        w[i, j], tension[i, j] = float(row["w_m"]), float(row["tension_N"])
    assert fields["times"][0] == 0.0
    np.testing.assert_allclose(fields["w"][0], w, rtol=0, atol=1e-12 * np.abs(w).max())
    np.testing.assert_allclose(fields["tension"][0], tension, rtol=0,
                               atol=1e-12 * tension.max())


def test_the_co_simulation_of_another_size_is_refused_naming_the_keys(tmp_path, capsys):
    out = tmp_path / "cosim"
    assert main(["run", FIG19A, "--out", str(out), *SIZE,
                 "--set", "simulation.orbits=0.02"]) == 2
    err = capsys.readouterr().err
    assert "panel.nx = 6, panel.ny = 5" in err and "nx = 15, ny = 14" in err, err
    assert "simulation.solver = 'monolithic'" in err, err
    assert not (out / "summary.json").exists()
