"""The figure workers (``ssps run`` draws a simulation's figures in them while the tables are
written): each draws its share, in its own session, and what they cannot draw the run draws
in its own process, where an error is raised as it was without them."""
import os
import sys

import numpy as np
import pytest

from orchestrator.master.execution import RunResult
from orchestrator.master.settings import RunSettings
from orchestrator.results import figure_worker, simulation_figures, simulation_files
from orchestrator.results.figure_worker import FigureWorker
from orchestrator.results.histories import History
from orchestrator.results.records import Simulation

PNG = b"\x89PNG\r\n\x1a\n"
STEPS = 200
DRAWN = ["deformation_history.png", "euler_angles.png", "slack.png"]   # no Sun in the records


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


@pytest.mark.parametrize("cpus, load, count", [(2, 1.5, 1), (2, 0.4, 2), (8, 7.5, 1), (8, 3.0, 2)])
def test_the_workers_draw_the_figures_while_the_tables_are_written(tmp_path, monkeypatch,
                                                                   cpus, load, count):
    """One worker on two busy CPUs, two where a CPU is idle besides the stepping one, each
    its share; none drawn in the run's process."""
    def not_here(times, records, fields, out_dir, title, names):
        raise AssertionError(f"{names} drawn in the run's process")
    monkeypatch.setattr(simulation_figures, "draw", not_here)   # the parent's only
    with figure_worker.started(simulation_figures.shares(cpus, load), tmp_path) as workers:
        assert len(workers) == count
        assert sorted(n for w in workers for n in w.share) == sorted(simulation_figures.FIGURES)
        simulation_files.write(_simulation(), tmp_path, "synthetic", workers)
    assert _figures(tmp_path) == DRAWN
    assert all((tmp_path / f).read_bytes().startswith(PNG) for f in _figures(tmp_path))
    assert (tmp_path / "timeseries.csv").read_text().count("\n") == STEPS + 1
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".part")]


def test_a_figure_that_fails_in_a_worker_is_drawn_here_and_raises_as_before(tmp_path):
    """A w of the wrong shape: the worker of Fig. 18 exits 1, the other draws its share, and
    the run draws Fig. 18 and raises panel_snapshots' own ValueError."""
    drawn_here = []
    draw = simulation_figures.draw

    def here(times, records, fields, out_dir, title, names):
        drawn_here.extend(names)
        draw(times, records, fields, out_dir, title, names)
    with figure_worker.started(simulation_figures.shares(8), tmp_path) as workers, \
            pytest.MonkeyPatch.context() as patch:
        patch.setattr(simulation_figures, "draw", here)
        with pytest.raises(ValueError, match="shape"):
            simulation_files.write(_simulation(w_shape=(STEPS // 10, 3, 4)), tmp_path, "",
                                   workers)
        # the worker that failed has ended; the other waits for more until it is let go
        assert [w.process.returncode for w in workers] == [1, None]
    assert [w.process.returncode for w in workers] == [1, 0]
    assert drawn_here == ["deformation_history.png"]
    assert "euler_angles.png" in _figures(tmp_path) and (tmp_path / "timeseries.csv").is_file()


def test_workers_that_cannot_start_leave_the_drawing_here(monkeypatch, tmp_path):
    monkeypatch.setattr(sys, "executable", str(tmp_path / "no-python"))
    with figure_worker.started(simulation_figures.shares(8), tmp_path) as workers:
        assert workers == []
        simulation_files.write(_simulation(), tmp_path, "synthetic", workers)
    assert _figures(tmp_path) == DRAWN


def test_an_idle_worker_ends_at_once_and_the_terminal_does_not_reach_it(tmp_path):
    """Sent nothing (a run on no orbit), it is ended when let go; it runs in its own
    session, so the terminal's Ctrl-C stops the run, never the drawing of what it
    computed."""
    worker = FigureWorker.start(("euler_angles.png",), tmp_path)
    assert os.getsid(worker.process.pid) != os.getsid(0)
    worker.close()
    assert worker.process.returncode is not None and not worker.drawn()
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("records, names", [
    ({"Environment.true_anomaly": np.array([None] * 3)}, ("euler_angles.png",)),
    ({"Environment.true_anomaly": np.arange(3.0)}, ("../../escape.png",))])
def test_the_worker_reads_no_pickle_and_draws_only_its_figures(tmp_path, records, names):
    """An object array in the request (pickled by numpy) is refused — nothing read runs
    code — and so is a name that is not one of the figures."""
    with FigureWorker.start(names, tmp_path / "out") as worker:
        worker.send(np.arange(3.0), records, None, "")
        assert not worker.drawn() and worker.process.returncode == 1
    assert not list(tmp_path.iterdir())
    assert figure_worker.WAIT_S >= 60          # a loaded machine's drawing is not cut short


def _ensemble_entry() -> tuple[np.ndarray, dict, np.ndarray]:
    """Two members' Euler angles over 200 points and the summary entry the figure reads."""
    times = np.arange(STEPS) * 5.0
    members = np.stack([np.sin(times[:, None] * 1e-3 * np.arange(1, 4)) * (1.0 + e)
                        for e in (0.0, 1e-3)])
    angle = {"amplitude_rad": 1.0, "threshold_rad": 0.1, "exponent_per_orbit": np.float64(2.4),
             "exponent_error_per_orbit": 0.2, "window_orbits": [0.1, 0.5],
             "horizon_orbits": 0.8, "horizon_s": 800.0}
    entry = {"angles": dict.fromkeys(("roll", "pitch", "yaw"), angle), "fraction": 0.1,
             "finished": 2, "seed": 1, "orbit_s": 1000.0}
    return times, entry, members


def test_a_worker_draws_the_ensembles_figure_after_the_runs(tmp_path, monkeypatch):
    """Member 0's figures, then the ensemble's from the same worker (its matplotlib imported
    already): predictability.png is drawn there, none of it here, and the worker exits 0
    once let go."""
    from orchestrator.results import figures_predictability
    from orchestrator.run import ensemble

    def not_here(*args):
        raise AssertionError("the ensemble's figure drawn in the run's process")
    monkeypatch.setattr(figures_predictability, "ensemble", not_here)
    times, entry, members = _ensemble_entry()
    kept = [History(times, m) for m in members]
    with figure_worker.started(simulation_figures.shares(2, 1.5), tmp_path) as workers:
        simulation_files.write(_simulation(), tmp_path, "synthetic", workers)
        ensemble.write(entry, kept, tmp_path, "synthetic", workers[:1])
        assert workers[0].sent == 2 and workers[0].process.returncode is None
    assert workers[0].process.returncode == 0
    assert _figures(tmp_path) == sorted(DRAWN + ["predictability.png"])
    assert (tmp_path / "predictability.png").read_bytes().startswith(PNG)
    with np.load(tmp_path / "ensemble.npz", allow_pickle=False) as z:
        assert z["euler_angles_rad"].shape == (2, STEPS, 3)


def test_an_ensemble_figure_the_worker_cannot_draw_is_drawn_here(tmp_path):
    """An entry whose angles the figure cannot read: the worker exits 1 and the run draws it,
    raising the figure's own error as it would without a worker."""
    from orchestrator.run import ensemble

    times, entry, members = _ensemble_entry()
    entry["angles"] = {"roll": entry["angles"]["roll"]}         # no pitch nor yaw
    kept = [History(times, m) for m in members]
    worker = FigureWorker.start(("euler_angles.png",), tmp_path)
    with worker, pytest.raises(KeyError, match="pitch"):
        ensemble.write(entry, kept, tmp_path, "", [worker])
    assert worker.process.returncode == 1 and not worker.drawn()


@pytest.mark.parametrize("request_bytes", [
    (2 ** 40).to_bytes(8, "little"),                     # longer than any request may be
    (100).to_bytes(8, "little") + b"short",              # the input ends inside a request
    b"\x05\x00"])                                        # the input ends inside a length
def test_a_request_that_is_not_whole_is_refused(tmp_path, request_bytes):
    with FigureWorker.start(("euler_angles.png",), tmp_path) as worker:
        worker.process.stdin.write(request_bytes)
        worker.process.stdin.close()
        assert worker.process.wait(60) == 1
    assert not list(tmp_path.iterdir())


def test_a_worker_draws_only_into_its_own_folder(tmp_path):
    """The folder is the worker's from its start, not the request's: a run writing elsewhere
    draws there itself, and a request of an unknown kind is refused."""
    mine, other = tmp_path / "mine", tmp_path / "other"
    mine.mkdir(), other.mkdir()
    with figure_worker.started(simulation_figures.shares(8), mine) as workers:
        assert figure_worker.of_folder(workers, other) == []
        simulation_files.write(_simulation(), other, "synthetic", workers)
        assert all(w.sent == 0 for w in workers)
        workers[0]._request({"kind": "anything", "title": ""}, {})
        assert not workers[0].drawn() and workers[0].process.returncode == 1
    assert _figures(other) == DRAWN and not list(mine.iterdir())


def test_a_worker_whose_parent_is_gone_exits_without_a_traceback(tmp_path, capfd):
    """It drew, and nobody reads its answer any more: exit 1, nothing on its stderr (the
    terminal it shares with the run)."""
    worker = FigureWorker.start(("euler_angles.png",), tmp_path)
    worker.process.stdout.close()            # the parent's end of the answers: gone
    records = {"Environment.true_anomaly": np.arange(3.0),
               **{f"Attitude.{a}": np.zeros(3) for a in ("roll", "pitch", "yaw")}}
    worker.send(np.arange(3.0) * 5.0, records, None, "")
    worker.process.stdin.close()
    assert worker.process.wait(60) == 1
    assert (tmp_path / "euler_angles.png").is_file()
    assert "Traceback" not in capfd.readouterr().err
