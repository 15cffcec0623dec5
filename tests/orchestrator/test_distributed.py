"""Sweeps on Dask distributed: the same table as serially, failed points reported with their
value and error, Ctrl-C keeping the finished points, and an unreachable scheduler as bad input
with nothing written."""
import json
import logging
import operator
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from distributed import LocalCluster

from interrupting import interrupted
from orchestrator.engine import cluster as distributed
from orchestrator.cli import main

# Three tether diameters at LEO on the default model; 1.3e-4 m is below the ~1.39e-4 m at
# which the tethers stop holding the panel against the tidal load (no stable equilibrium).
SWEEP = """[scenario]
name = "diameters"
kind = "sweep"
description = "three tether diameters at LEO"
[modes]
count = 4
[sweep]
parameter = "tethers.diameter"
analysis = "modes"
values = [2e-4, 1.3e-4, 2.8e-3]
"""


@pytest.fixture(scope="module")
def sweep_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("sweep") / "diameters.toml"
    path.write_text(SWEEP, encoding="utf-8")
    return path


def _run(path, out, *extra):
    status = main(["run", str(path), "--out", str(out), *extra])
    return status, (out / "sweep.csv").read_bytes(), \
        json.loads((out / "summary.json").read_text())["sweep"]


@pytest.fixture(scope="module")
def serial(sweep_file):
    return _run(sweep_file, sweep_file.parent / "serial", "--scheduler", "none")


def test_local_cluster_sweep_gives_the_serial_table(sweep_file, serial, capsys):
    status, table, sweep = _run(sweep_file, sweep_file.parent / "dask")
    assert status == 0 == serial[0], "two stable points of three are a successful sweep"
    assert table == serial[1], "sweep.csv on a 2-worker LocalCluster must equal the serial one"
    assert sweep == serial[2], "summary.json's points must equal the serial ones, in order"
    err = capsys.readouterr().err
    assert "3/3 points, 1 failed" in err, f"the progress bar counts the points: {err!r}"
    assert "tethers.diameter = 0.00013: no stable equilibrium" in err, \
        f"the failed point is named with its value and error: {err!r}"


def test_failed_point_keeps_its_value_and_the_others_succeed(serial):
    points = serial[2]["points"]
    assert [p["value"] for p in points] == [2e-4, 1.3e-4, 2.8e-3], "points in value order"
    assert points[1]["error"].startswith("no stable equilibrium"), points[1]
    assert all("modes" in p for p in (points[0], points[2])), "the other points have modes"


def test_existing_scheduler_gives_the_serial_table(sweep_file, serial):
    with LocalCluster(n_workers=1, threads_per_worker=1, host="127.0.0.1",
                      dashboard_address=None, silence_logs=logging.ERROR) as cluster:
        status, table, _ = _run(sweep_file, sweep_file.parent / "remote",
                                "--scheduler", cluster.scheduler_address)
    assert (status, table) == serial[:2], "--scheduler ADDRESS must give the serial table"


@pytest.mark.parametrize("engine", [distributed.Engine, distributed.DaskEngine])
def test_worker_exception_is_an_outcome_not_a_crash(engine):
    bar = distributed.PointsProgress("test", 3)
    with engine() as e:
        outcomes = e.map(operator.truediv, [(1, 2), (1, 0), (3, 4)], bar)
    assert outcomes == [(0.5, None), (None, "ZeroDivisionError: division by zero"),
                        (0.75, None)], f"{engine.__name__}: one failure, in place: {outcomes}"


def test_unreachable_scheduler_is_bad_input_and_writes_nothing(sweep_file, monkeypatch,
                                                                capsys):
    monkeypatch.setattr(distributed, "CONNECT_TIMEOUT_s", 2.0)
    out = sweep_file.parent / "unreachable"
    assert main(["run", str(sweep_file), "--out", str(out),
                 "--scheduler", "tcp://127.0.0.1:1"]) == 2, "exit 2: bad input"
    err = capsys.readouterr().err
    assert "--scheduler tcp://127.0.0.1:1: no Dask scheduler reachable within 2 s" in err, err
    assert not out.exists(), "nothing may be written before the scheduler is reached"


def _interrupt_at_second(x):
    if x == 2:
        raise KeyboardInterrupt
    return x


def test_ctrl_c_keeps_the_finished_points_serially():
    bar = distributed.PointsProgress("test", 3)
    with distributed.Engine() as e:
        outcomes = e.map(_interrupt_at_second, [(1,), (2,), (3,)], bar)
    assert outcomes == [(1, None), (None, distributed.INTERRUPTED),
                        (None, distributed.INTERRUPTED)], outcomes


# Five one-orbit monolithic runs at LEO with the Fig. 16 δT, about 1 s each.
SIMULATION_SWEEP = """[scenario]
name = "amplitudes"
kind = "sweep"
[delta_T]
profile = "paper"
[simulation]
orbits = 1.0
solver = "monolithic"
[sweep]
parameter = "delta_T.amplitude"
analysis = "simulate"
values = [0.2, 0.4, 0.6, 0.8, 1.0]
"""


def _interrupted_sweep(tmp_path, pause=None):
    """(exit status, stderr, summary's sweep) of SIMULATION_SWEEP run as a command and sent
    Ctrl-C (to its whole process group, as a terminal does) once a point or two finished;
    with ``pause`` [s], a second Ctrl-C that long after the first."""
    path = tmp_path / "amplitudes.toml"
    path.write_text(SIMULATION_SWEEP, encoding="utf-8")
    out = tmp_path / "out"
    status, err = interrupted(["run", str(path), "--out", str(out)],
                              lambda seen: "1/5 points" in seen or "2/5 points" in seen, pause)
    return status, err, json.loads((out / "summary.json").read_text()).get("sweep")


def _finished_and_stopped(sweep):
    return ([p for p in sweep["points"] if "error" not in p],
            [p for p in sweep["points"] if p.get("error") == distributed.INTERRUPTED])


def test_ctrl_c_during_a_dask_sweep_stops_cleanly_and_keeps_what_was_computed(tmp_path):
    """Ctrl-C at a terminal reaches the whole process group, the LocalCluster's workers too:
    exit 130, no traceback, the finished points in the table and the others marked."""
    status, err, sweep = _interrupted_sweep(tmp_path)
    assert status == 130, f"exit 128 + SIGINT: {err}"
    assert "Traceback" not in err, err
    assert "interrupted (Ctrl-C)" in err, err
    assert sweep["complete"] is False
    finished, stopped = _finished_and_stopped(sweep)
    assert finished and stopped and len(finished) + len(stopped) == 5, sweep["points"]
    rows = (tmp_path / "out" / "sweep.csv").read_text().splitlines()
    assert len(rows) == 6 and sum("interrupted" in r for r in rows) == len(stopped), rows


def test_a_second_ctrl_c_while_the_sweep_stops_keeps_the_finished_points(tmp_path):
    """An impatient user presses Ctrl-C twice: the second lands while the sweep cancels its
    unfinished points, or while it writes. The sweep is stopping already, so it waits: exit
    130, and the summary still holds every finished point and marks the others (it lost
    them all before the runners recorded their results ahead of their files)."""
    status, err, sweep = _interrupted_sweep(tmp_path, pause=0.05)
    assert status == 130, f"exit 128 + SIGINT: {err}"
    assert sweep is not None, err
    finished, stopped = _finished_and_stopped(sweep)
    assert finished and len(finished) + len(stopped) == 5, (sweep["points"], err)


COSIM_SWEEP = f"""[scenario]
name = "cosim"
kind = "sweep"
[delta_T]
profile = "paper"
[simulation]
orbits = 3.0
fmu_dir = "{Path(__file__).resolve().parents[2] / 'fmus' / 'dist'}"
[sweep]
parameter = "delta_T.amplitude"
analysis = "simulate"
values = [0.5, 1.0, 1.5]
"""


@pytest.mark.slow
def test_ctrl_c_during_a_cosim_sweep_leaves_no_fmu_folder_of_the_workers(tmp_path):
    """Each worker extracts its three FMUs; stopped in the middle of a point, a worker is
    killed by its nanny and removes nothing itself (6 folders were left): the engine gives
    the workers a temporary folder of its own and removes it with the cluster."""
    path = tmp_path / "cosim.toml"
    path.write_text(COSIM_SWEEP, encoding="utf-8")
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    process = subprocess.Popen([sys.executable, "-m", "orchestrator.cli", "run", str(path),
                                "--out", str(tmp_path / "out")], stderr=subprocess.DEVNULL,
                               env=os.environ | {"TMPDIR": str(tmp), "OPENBLAS_NUM_THREADS": "1"})
    deadline = time.monotonic() + 240
    while len(list(tmp.rglob("ssps_fmu_*"))) < 6 and time.monotonic() < deadline \
            and process.poll() is None:
        time.sleep(0.5)
    assert len(list(tmp.rglob("ssps_fmu_*"))) >= 6, "both workers run a co-simulation"
    process.send_signal(signal.SIGINT)
    assert process.wait(timeout=120) == 130
    assert list(tmp.rglob("ssps_*")) == [], "no FMU folder (nor the workers' folder) is left"


def test_the_interrupted_sync_traceback_of_distributed_is_dropped_and_nothing_else():
    """distributed's ``sync`` leaves a ``cancel`` callback that reads an unassigned ``future``
    when Ctrl-C comes first; tornado logs its NameError with a traceback (seen 2 in ~10 runs
    of the Ctrl-C test under load). The filter drops that record alone: a NameError from
    anywhere else, and any other error, still reach the log."""
    from orchestrator.engine.cluster import _InterruptedSyncNoise

    def record_of(raise_it):
        try:
            raise_it()
        except Exception:
            return logging.LogRecord("tornado.application", logging.ERROR, __file__, 1,
                                     "Exception in callback", None, sys.exc_info())

    namespace = {}
    exec(compile("def cancel():\n    return future\n",
                 "/x/site-packages/distributed/utils.py", "exec"), namespace)
    noise = _InterruptedSyncNoise()
    assert not noise.filter(record_of(namespace["cancel"]))

    def elsewhere():
        return undefined_name  # noqa: F821

    assert noise.filter(record_of(elsewhere))
    assert noise.filter(record_of(lambda: 1 / 0))


def test_ctrl_c_while_the_local_cluster_starts_stops_the_sweep(monkeypatch):
    """Ctrl-C in the 1.5-3 s of the LocalCluster's start-up was lost (SIGINT was ignored
    then, so that the workers would ignore it): the sweep ran to the end with exit 0. Now
    it is held and delivered once the cluster is up, and the cluster is closed."""
    import distributed as dask_distributed

    started = []

    class Interrupted(dask_distributed.LocalCluster):
        def __init__(self, *args, **kwargs):
            os.kill(os.getpid(), signal.SIGINT)          # in the middle of the start-up
            super().__init__(*args, **kwargs)
            started.append(self)

    monkeypatch.setattr(dask_distributed, "LocalCluster", Interrupted)
    engine = distributed.DaskEngine()
    with pytest.raises(KeyboardInterrupt):
        with engine:
            pytest.fail("the sweep must not start after a Ctrl-C")
    assert started and started[0].status.name == "closed", "the cluster is closed"
    assert engine.scratch is None


def test_the_workers_block_ctrl_c_and_nothing_is_left_in_the_temporary_folder(
        tmp_path, monkeypatch):
    """The workers keep SIGINT blocked (Ctrl-C at a terminal reaches them too: this process
    stops the sweep); the scheduler's dask-scratch-space was left in the temporary folder
    after every sweep."""
    import tempfile

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    with distributed.DaskEngine() as engine:
        masks = engine.client.run(_blocked_signals)
    assert masks and all(signal.SIGINT in m for m in masks.values()), masks
    assert list(tmp_path.iterdir()) == []


def _blocked_signals():
    return signal.pthread_sigmask(signal.SIG_BLOCK, set())


def test_a_stop_after_the_summary_is_written_keeps_its_outcome(sweep_file, monkeypatch,
                                                                capsys):
    """SIGTERM after every point finished, while the engine closed, gave exit 130 beside a
    summary with ``complete: true``. The summary is the outcome: exit 0, and the engine's
    close runs to its end."""
    closed = []

    def close(self):
        os.kill(os.getpid(), signal.SIGTERM)
        closed.append(True)

    monkeypatch.setattr(distributed.Engine, "close", close)
    out = sweep_file.parent / "stopped_closing"
    assert main(["run", str(sweep_file), "--out", str(out), "--scheduler", "none"]) == 0
    assert closed == [True], "the close went on after the signal"
    assert json.loads((out / "summary.json").read_text())["complete"] is True
    assert "stopped while closing" in capsys.readouterr().err


def test_an_embedded_cluster_starts_no_more_workers_than_its_tasks():
    """A twin sends one run to the engine at a time: its cluster starts one worker, not two
    (an idle worker process is an interpreter and distributed's imports on the core that the
    twin and member 0 share); a sweep, or an unknown count, the usual two."""
    from orchestrator.engine.cluster import LOCAL_WORKERS, engine_for

    assert engine_for(True, None, 1).workers == 1
    assert engine_for(True, None, 7).workers == LOCAL_WORKERS == 2
    assert engine_for(True, None).workers == LOCAL_WORKERS
