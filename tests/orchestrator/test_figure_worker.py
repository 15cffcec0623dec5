"""The figure worker (``ssps run`` draws a simulation's figures in it while the tables are
written): it draws what it is sent, in its own session, and when it cannot the run draws in
its own process, where an error is raised as it was without a worker."""
import os
import sys

import numpy as np
import pytest

from orchestrator.master.execution import RunResult
from orchestrator.master.settings import RunSettings
from orchestrator.results import figure_worker, simulation_figures, simulation_files
from orchestrator.results.figure_worker import FigureWorker
from orchestrator.results.records import Simulation

PNG = b"\x89PNG\r\n\x1a\n"
STEPS = 200


def _simulation(w_shape=(STEPS // 10, 4, 3)) -> Simulation:
    """A synthetic run on an orbit: angles, slack, tension and fields every 10 steps."""
    times = np.arange(STEPS) * 5.0
    anomaly = times * 1e-3
    records = {"Environment.true_anomaly": anomaly,
               **{f"Attitude.{a}": k * 1e-3 * np.sin(anomaly)
                  for k, a in enumerate(("roll", "pitch", "yaw"), 1)},
               "Structure.slack_count": np.arange(STEPS) % 7,
               "Structure.max_tension": 30.0 + np.cos(anomaly)}
    fields = {"times": times[::10], "x_nodes": np.linspace(-750, 750, 4),
              "y_nodes": np.linspace(-700, 700, 3), "w": np.ones(w_shape),
              "tension": np.ones(w_shape)}
    result = RunResult(times, records, True, STEPS, np.zeros(STEPS), np.ones(STEPS),
                       np.zeros((STEPS, 0)), np.zeros(0))
    return Simulation(result, fields, RunSettings("strong", "auto", 1e-9, 30, 5.0, STEPS,
                                                  "cosim", 10, 5800.0))


def _figures(folder):
    return sorted(p.name for p in folder.iterdir() if p.suffix == ".png")


def test_the_worker_draws_the_figures_while_the_tables_are_written(tmp_path, monkeypatch):
    def not_here(*args):
        raise AssertionError("drawn in the run's process")
    monkeypatch.setattr(simulation_figures, "draw", not_here)   # the parent's only
    with FigureWorker.start() as worker:
        simulation_files.write(_simulation(), tmp_path, "synthetic", worker)
    assert _figures(tmp_path) == ["deformation_history.png", "euler_angles.png", "slack.png"]
    assert all((tmp_path / f).read_bytes().startswith(PNG) for f in _figures(tmp_path))
    assert (tmp_path / "timeseries.csv").read_text().count("\n") == STEPS + 1
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".part")]


def test_a_figure_that_fails_in_the_worker_is_drawn_here_and_raises_as_before(tmp_path):
    """A w of the wrong shape: the worker exits 1, the run draws and raises panel_snapshots'
    own ValueError."""
    with FigureWorker.start() as worker:
        with pytest.raises(ValueError, match="shape"):
            simulation_files.write(_simulation(w_shape=(STEPS // 10, 3, 4)), tmp_path, "",
                                   worker)
        assert worker.process.returncode == 1
    assert (tmp_path / "timeseries.csv").is_file()


def test_a_worker_that_cannot_start_leaves_the_drawing_here(monkeypatch, tmp_path):
    monkeypatch.setattr(sys, "executable", str(tmp_path / "no-python"))
    assert FigureWorker.start() is None
    simulation_files.write(_simulation(), tmp_path, "synthetic", None)
    assert "euler_angles.png" in _figures(tmp_path)


def test_an_idle_worker_ends_at_once_and_the_terminal_does_not_reach_it(tmp_path):
    """Sent nothing (a run on no orbit), it is ended when let go; it runs in its own
    session, so the terminal's Ctrl-C stops the run, never the drawing of what it
    computed."""
    worker = FigureWorker.start()
    assert os.getsid(worker.process.pid) != os.getsid(0)
    worker.close()
    assert worker.process.returncode is not None and not worker.drawn()
    assert not list(tmp_path.iterdir())


def test_the_worker_reads_no_pickle(tmp_path):
    """An object array in the request (pickled by numpy) is refused: nothing read runs code."""
    worker = FigureWorker.start()
    worker.send(np.arange(3.0), {"Environment.true_anomaly": np.array([None] * 3)}, None,
                tmp_path, "")
    assert not worker.drawn() and worker.process.returncode == 1
    assert not list(tmp_path.iterdir())
    assert figure_worker.WAIT_S >= 60          # a loaded machine's drawing is not cut short
