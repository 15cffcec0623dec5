"""A simulation's figures drawn in worker processes, started before the run steps: they import
matplotlib while the run steps and draw while the run writes its tables, each its share
(``simulation_figures.shares``), so that a one-run process (``ssps run``) waits only for what
is left of the drawing.

A worker (``python -m orchestrator.results.figure_worker``) reads one request from its
standard input — the arrays as an .npz stream, read with ``allow_pickle=False``, so nothing it
reads runs code — and writes its figures whole into the results folder (``safety.atomic``).
It runs in its own session: Ctrl-C at the terminal stops the run, which still draws what it
computed; the run stops the worker, SIGTERM after ``WAIT_S``, which removes a half-written
file on its way out. When the worker cannot draw — it failed to start, died, or a figure
raised — ``drawn`` says so and the caller draws in its own process, where an error is raised
as it would be without a worker.
"""
from __future__ import annotations

import contextlib
import gc
import io
import json
import os
import signal
import subprocess
import sys
from pathlib import Path
from typing import Iterator

import numpy as np

from orchestrator.results import simulation_figures

WAIT_S = 600.0        # the longest wait for the worker's figures [s] before it is stopped


class FigureWorker:
    """The parent's side: ``start`` the worker of a ``share`` of the figures, ``send`` it a
    run's arrays once, ``drawn`` waits for it; ``close`` (or the ``with`` block's end) lets
    it go."""

    def __init__(self, process: subprocess.Popen, share: tuple[str, ...]):
        self.process, self.share, self.sent = process, share, False

    @classmethod
    def start(cls, share: tuple[str, ...]) -> FigureWorker | None:
        """A worker of the figures ``share`` importing what it draws with, or None when no
        process can be started. It imports this code, from where this process does."""
        root = str(Path(__file__).resolve().parents[2])
        path = os.pathsep.join(p for p in (root, os.environ.get("PYTHONPATH")) if p)
        try:
            process = subprocess.Popen([sys.executable, "-m", __name__], stdin=subprocess.PIPE,
                                       stdout=subprocess.DEVNULL,
                                       env=dict(os.environ, PYTHONPATH=path),
                                       start_new_session=True)
        except OSError:
            return None
        return cls(process, share)

    def send(self, times: np.ndarray, records: dict[str, np.ndarray],
             fields: dict[str, np.ndarray] | None, out_dir: Path, title: str) -> None:
        """The worker draws its share of the figures of these arrays
        (``simulation_figures.draw``) into ``out_dir`` while the caller goes on."""
        meta = {"out_dir": str(Path(out_dir).resolve()), "title": title,
                "names": list(self.share),
                "records": list(records), "fields": None if fields is None else list(fields)}
        arrays = {"times": times, **{f"record{i}": v for i, v in enumerate(records.values())},
                  **{f"field_{k}": v for k, v in (fields or {}).items()}}
        stream = io.BytesIO()
        np.savez(stream, meta=np.array(json.dumps(meta)), **arrays)
        try:
            self.process.stdin.write(stream.getbuffer())
            self.process.stdin.close()
            self.sent = True
        except OSError:                 # the worker is gone: the caller draws
            pass

    def drawn(self) -> bool:
        """Wait for the worker; whether it drew every figure it was sent."""
        self.close()
        return self.sent and self.process.returncode == 0

    def close(self) -> None:
        """The worker ended: at once when it was sent nothing, otherwise when it has drawn
        (stopped after ``WAIT_S``)."""
        if self.process.returncode is not None:
            return
        if not self.sent:
            self.process.terminate()
        try:
            self.process.stdin.close()
        except OSError:
            pass
        try:
            self.process.wait(WAIT_S)
        except subprocess.TimeoutExpired:
            self.process.terminate()
            self.process.wait()

    def __enter__(self) -> FigureWorker:
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()


@contextlib.contextmanager
def started(shares) -> Iterator[list[FigureWorker]]:
    """A worker per share of the figures (none for those that cannot start), let go when the
    block ends."""
    workers = [w for w in map(FigureWorker.start, shares) if w is not None]
    try:
        yield workers
    finally:
        for worker in workers:
            worker.close()


def _serve() -> int:
    """The worker: import matplotlib now, while the run steps, then draw the one request
    read from standard input; exit status 0 when it drew (or was sent nothing), 1 otherwise."""
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(1))     # a .part file is removed
    from orchestrator.results import figures_dynamics  # noqa: F401  (matplotlib, now)

    data = sys.stdin.buffer.read()
    if not data:
        return 0
    try:
        with np.load(io.BytesIO(data), allow_pickle=False) as npz:
            meta = json.loads(str(npz["meta"]))
            records = {name: npz[f"record{i}"] for i, name in enumerate(meta["records"])}
            fields = (None if meta["fields"] is None
                      else {k: npz[f"field_{k}"] for k in meta["fields"]})
            simulation_figures.draw(npz["times"], records, fields, Path(meta["out_dir"]),
                                    meta["title"], [_figure(n) for n in meta["names"]])
    except Exception:                 # the caller draws in its process and sees the error
        return 1
    gc.freeze()              # the exit skips a last collection of matplotlib's objects
    return 0


def _figure(name: str) -> str:
    """A figure's name as the request gives it, one of ``simulation_figures.FIGURES``."""
    if name not in simulation_figures.FIGURES:
        raise ValueError(f"no figure {name!r}")
    return name


if __name__ == "__main__":
    sys.exit(_serve())
