"""A bad ``--scheduler`` is bad input (exit 2) with a message, quickly (issue 22): a malformed
address took 12–13 s and ended in a ``Client.__del__`` traceback, ``''`` ran a local cluster
without a word, a server that accepts the connection and never answers hung the run for good
(SIGTERM did not end it), and one that answers HTTP gave a raw traceback."""
import contextlib
import os
import socket
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from orchestrator.cli import main
from tests.conftest import SWEEP

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture
def sweep(small):
    path = small.parent / "sw.toml"
    path.write_text(SWEEP)
    return path


@pytest.mark.parametrize("address", ["", " ", "garbage", "tcp://", "tcp://127.0.0.1",
                                     "127.0.0.1:99999", "tcp://127.0.0.1:0",
                                     "http://127.0.0.1:8786", "inproc://x", "tcp://:8786"])
def test_a_malformed_address_is_refused_before_anything_is_tried(sweep, capsys, monkeypatch,
                                                                 address):
    """Refused while the arguments are read: no connection is attempted, nothing written."""
    import distributed

    monkeypatch.setattr(distributed, "Client", None)        # any use would raise
    with pytest.raises(SystemExit) as exit_:
        main(["run", str(sweep), "--out", "out", "--scheduler", address])
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert "not a Dask scheduler address" in err and "Traceback" not in err, err
    assert not Path("out").exists()


def test_a_scheduler_for_a_run_without_points_is_refused(small, capsys):
    assert main(["run", str(small), "--scheduler", "tcp://127.0.0.1:8786"]) == 2
    assert "this run has none" in capsys.readouterr().err


@contextlib.contextmanager
def _server(answer: bytes | None):
    """A TCP server on 127.0.0.1 (its address) that accepts every connection and either never
    answers (``answer`` None) or sends ``answer`` once it has read something."""
    listener = socket.create_server(("127.0.0.1", 0))
    held = []

    def serve():
        with contextlib.suppress(OSError):
            while True:
                conn, _ = listener.accept()
                held.append(conn)
                if answer is not None:
                    conn.recv(65536)
                    conn.sendall(answer)
                    conn.close()

    threading.Thread(target=serve, daemon=True).start()
    try:
        yield f"tcp://127.0.0.1:{listener.getsockname()[1]}"
    finally:
        listener.close()
        for conn in held:
            conn.close()


@pytest.mark.parametrize("answer, words", [
    (None, "no Dask scheduler answered within 5 s"),
    (b"HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\nConnection: close\r\n\r\n",
     "what answers there is not a Dask scheduler"),
])
def test_a_server_that_is_no_scheduler_is_bad_input(sweep, answer, words):
    """Run as a command: on the old code the silent server hung it past the test's timeout
    (TimeoutExpired fails the test), the HTTP one ended in a traceback with exit 1."""
    with _server(answer) as address:
        result = subprocess.run([sys.executable, "-m", "orchestrator.cli", "run", str(sweep),
                                 "--out", str(sweep.parent / "out"), "--scheduler", address],
                                capture_output=True, text=True, cwd=REPO, timeout=120)
    assert result.returncode == 2, result.stderr[-2000:]
    assert words in result.stderr and "Traceback" not in result.stderr, result.stderr
    assert not (sweep.parent / "out").exists()


def test_a_refused_scheduler_leaves_no_fmu_loaded(tmp_path):
    """The engine is asked for inside the run plan's block: a --scheduler refused after the
    system was loaded (here: a run without points) terminates the FMUs and removes their
    temporary folders (the plan was left open: three ssps_fmu_* folders stayed behind)."""
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    result = subprocess.run(
        [sys.executable, "-m", "orchestrator.cli", "run",
         str(REPO / "scenarios" / "paper" / "fig22_dynamics_leo_pinned_thermal.toml"),
         "--out", str(tmp_path / "out"), "--set", "simulation.orbits=0.01",
         "--scheduler", "tcp://127.0.0.1:9"],
        capture_output=True, text=True, cwd=REPO, timeout=600,
        env={**os.environ, "OPENBLAS_NUM_THREADS": "1", "TMPDIR": str(tmp)})
    assert result.returncode == 2 and "this run has none" in result.stderr, result.stderr
    assert list(tmp.iterdir()) == [], "the FMUs' temporary folders are removed"
