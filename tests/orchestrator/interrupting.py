"""A command run as a user runs it at a terminal, then sent Ctrl-C: to its whole process
group (the LocalCluster's workers too), as a terminal does."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from typing import Callable


def interrupted(argv: list[str], ready: Callable[[str], bool], pause: float | None = None,
                wait: float = 120.0) -> tuple[int, str]:
    """(exit status, stderr) of ``python -m orchestrator.cli *argv`` sent SIGINT once its
    stderr so far is ``ready`` (or it ended, or ``wait`` [s] passed); with ``pause`` [s], a
    second SIGINT that long after the first."""
    process = subprocess.Popen([sys.executable, "-m", "orchestrator.cli", *argv],
                               stderr=subprocess.PIPE, text=True, start_new_session=True)
    seen, deadline = "", time.monotonic() + wait
    while not ready(seen) and time.monotonic() < deadline and process.poll() is None:
        seen += process.stderr.read(1)
    os.killpg(process.pid, signal.SIGINT)
    if pause is not None:
        time.sleep(pause)
        os.killpg(process.pid, signal.SIGINT)
    status = process.wait(timeout=wait)
    with process.stderr:
        return status, seen + process.stderr.read()
