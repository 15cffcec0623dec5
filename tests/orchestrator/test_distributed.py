"""Sweeps on Dask distributed: the same table as serially, failed points reported with their
value and error, and an unreachable scheduler as bad input with nothing written."""
import json
import logging
import operator

import pytest
from distributed import LocalCluster

from orchestrator import distributed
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
