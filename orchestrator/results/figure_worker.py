"""A simulation's figures drawn in worker processes, started before the run steps: they import
matplotlib while the run steps and draw while the run writes its tables, each its share
(``simulation_figures.shares``), so that a one-run process (``ssps run``) waits only for what
is left of the drawing. An ensemble's first worker then draws its predictability figure too
(``send_ensemble``), with matplotlib imported already.

A worker (``python -m orchestrator.results.figure_worker FOLDER``) writes only into the results
folder it was started for. It reads requests from its standard input, each its length (8
bytes, little-endian, at most ``MAX_REQUEST``) and the arrays as an .npz stream, read with
``allow_pickle=False``, so nothing it reads runs code; it writes each request's figures whole
(``safety.atomic``), then one byte on its standard output (``DRAWN``), and ends at the end of
its input. It runs in its own session: Ctrl-C at the terminal stops the run, which still
draws what it computed; the run stops the worker, SIGTERM after ``WAIT_S``, which removes a
half-written file on its way out. When the worker cannot draw — it failed to start, died, or
a figure raised (it then exits 1) — ``drawn`` says so and the caller draws in its own
process, where an error is raised as it would be without a worker.
"""
from __future__ import annotations

import contextlib
import gc
import io
import json
import os
import selectors
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any, Iterator

import numpy as np

from orchestrator.results import simulation_figures
from orchestrator.safety import atomic

WAIT_S = 600.0        # the longest wait for the worker's figures [s] before it is stopped
DRAWN = b"\x01"       # a request's figures are written
MAX_REQUEST = 1 << 30  # [bytes]: a longer request is refused (a run's arrays are ~10 MB)
ENSEMBLE_FIGURE = "predictability.png"


class FigureWorker:
    """The parent's side: ``start`` the worker of a ``share`` of the figures, ``send`` it a
    run's arrays (and ``send_ensemble`` an ensemble's), ``drawn`` waits for what it was sent;
    ``close`` (or the ``with`` block's end) lets it go."""

    def __init__(self, process: subprocess.Popen, share: tuple[str, ...], out_dir: Path):
        self.process, self.share, self.out_dir = process, share, out_dir
        self.sent = self.pending = 0        # requests sent, and those not yet drawn
        self.failed = False

    @classmethod
    def start(cls, share: tuple[str, ...], out_dir: Path) -> FigureWorker | None:
        """A worker of the figures ``share`` into the folder ``out_dir``, importing what it
        draws with, or None when no process can be started. It imports this code, from where
        this process does."""
        out_dir = Path(os.path.realpath(out_dir))
        root = str(Path(__file__).resolve().parents[2])
        path = os.pathsep.join(p for p in (root, os.environ.get("PYTHONPATH")) if p)
        try:
            process = subprocess.Popen([sys.executable, "-m", __name__, str(out_dir)],
                                       stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                       env=dict(os.environ, PYTHONPATH=path),
                                       start_new_session=True)
        except OSError:
            return None
        return cls(process, share, out_dir)

    def send(self, times: np.ndarray, records: dict[str, np.ndarray],
             fields: dict[str, np.ndarray] | None, title: str) -> None:
        """The worker draws its share of the figures of these arrays
        (``simulation_figures.draw``) while the caller goes on."""
        meta = {"kind": "simulation", "title": title, "names": list(self.share),
                "records": list(records), "fields": None if fields is None else list(fields)}
        arrays = {"times": times, **{f"record{i}": v for i, v in enumerate(records.values())},
                  **{f"field_{k}": v for k, v in (fields or {}).items()}}
        self._request(meta, arrays)

    def send_ensemble(self, orbits: np.ndarray, envelope, entry: dict[str, Any],
                      title: str) -> None:
        """The worker draws an ensemble's ``ENSEMBLE_FIGURE`` (``figures_predictability.
        ensemble`` of the times in orbits, the ``Envelope`` and the summary's ``entry``) while
        the caller goes on."""
        shown = {k: entry[k] for k in ("angles", "fraction", "finished", "seed")}
        meta = {"kind": "ensemble", "title": title,
                "entry": json.loads(json.dumps(shown, default=atomic.plain))}
        self._request(meta, {"orbits": orbits, "minimum": envelope.minimum,
                             "median": envelope.median, "maximum": envelope.maximum,
                             "std": envelope.std})

    def _request(self, meta: dict[str, Any], arrays: dict[str, np.ndarray]) -> None:
        if self.failed:                 # it could not draw before: the caller draws
            return
        stream = io.BytesIO()
        np.savez(stream, meta=np.array(json.dumps(meta)), **arrays)
        try:
            self.process.stdin.write(len(stream.getbuffer()).to_bytes(8, "little"))
            self.process.stdin.write(stream.getbuffer())
            self.process.stdin.flush()
            self.sent, self.pending = self.sent + 1, self.pending + 1
        except OSError:                 # the worker is gone: the caller draws
            self.failed = True

    def drawn(self) -> bool:
        """Wait for the figures of the requests sent (at most ``WAIT_S``, then the worker is
        stopped); whether the worker drew every one of them."""
        deadline = time.monotonic() + WAIT_S
        while self.pending and not self.failed:
            with selectors.DefaultSelector() as answers:
                answers.register(self.process.stdout, selectors.EVENT_READ)
                ready = answers.select(max(0.0, deadline - time.monotonic()))
            said = os.read(self.process.stdout.fileno(), 1) if ready else None
            if said == DRAWN:
                self.pending -= 1
                continue
            self.failed = True
            if said != b"":             # timed out, or not our answer: stopped; else it ended
                self.process.terminate()
            self.process.wait()
        return bool(self.sent) and not self.failed

    def close(self) -> None:
        """The worker ended: at once when it was sent nothing, otherwise when it has drawn
        what it was sent (``drawn``) and read the end of its input."""
        if self.process.returncode is None:
            if self.sent:
                self.drawn()
            else:
                self.process.terminate()
        with contextlib.suppress(OSError):
            self.process.stdin.close()          # the end of its input: it exits
        try:
            self.process.wait(WAIT_S)
        except subprocess.TimeoutExpired:
            self.process.terminate()
            self.process.wait()
        self.process.stdout.close()

    def __enter__(self) -> FigureWorker:
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()


def of_folder(workers, out_dir: Path) -> list[FigureWorker]:
    """Those of ``workers`` that draw into ``out_dir`` and have not failed."""
    here = Path(os.path.realpath(out_dir))
    return [w for w in workers if w.out_dir == here and not w.failed]


@contextlib.contextmanager
def started(shares, out_dir: Path) -> Iterator[list[FigureWorker]]:
    """A worker per share of the figures into ``out_dir`` (none for those that cannot start),
    let go when the block ends."""
    workers = [w for w in (FigureWorker.start(share, out_dir) for share in shares)
               if w is not None]
    try:
        yield workers
    finally:
        for worker in workers:
            worker.close()


def _serve(out_dir: Path) -> int:
    """The worker: import matplotlib now, while the run steps, then draw each request read from
    standard input into ``out_dir`` and say so on standard output (``DRAWN``); exit status 0
    at the end of the input, 1 at a request it could not draw (the caller draws it) or when
    nobody hears it any more."""
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(1))     # a .part file is removed
    from orchestrator.results import figures_dynamics  # noqa: F401  (matplotlib, now)

    said = os.fdopen(os.dup(1), "wb", buffering=0)    # standard output: only our bytes on it
    quiet = os.open(os.devnull, os.O_WRONLY)
    os.dup2(quiet, 1)
    os.close(quiet)
    with said:
        while (header := sys.stdin.buffer.read(8)):
            size = int.from_bytes(header, "little")
            data = (sys.stdin.buffer.read(size) if len(header) == 8 and size <= MAX_REQUEST
                    else b"")
            if not data or len(data) != size:
                return 1
            try:
                _draw(data, out_dir)
                said.write(DRAWN)
            except Exception:         # the caller draws in its process and sees the error
                return 1              # (or it is gone: nobody reads the answer)
    gc.freeze()              # the exit skips a last collection of matplotlib's objects
    return 0


def _draw(data: bytes, out_dir: Path) -> None:
    """The figures of one request (``FigureWorker.send``, ``send_ensemble``) into ``out_dir``."""
    with np.load(io.BytesIO(data), allow_pickle=False) as npz:
        meta = json.loads(str(npz["meta"]))
        if meta["kind"] == "ensemble":
            from orchestrator.results import figures_predictability
            from orchestrator.results.predictability import Envelope

            envelope = Envelope(npz["minimum"], npz["median"], npz["maximum"], npz["std"])
            figures_predictability.ensemble(npz["orbits"], envelope, meta["entry"],
                                            out_dir / ENSEMBLE_FIGURE, meta["title"])
        elif meta["kind"] == "simulation":
            records = {name: npz[f"record{i}"] for i, name in enumerate(meta["records"])}
            fields = (None if meta["fields"] is None
                      else {k: npz[f"field_{k}"] for k in meta["fields"]})
            simulation_figures.draw(npz["times"], records, fields, out_dir, meta["title"],
                                    [_figure(n) for n in meta["names"]])
        else:
            raise ValueError(f"no request of kind {meta['kind']!r}")


def _figure(name: str) -> str:
    """A figure's name as the request gives it, one of ``simulation_figures.FIGURES``."""
    if name not in simulation_figures.FIGURES:
        raise ValueError(f"no figure {name!r}")
    return name


if __name__ == "__main__":
    sys.exit(_serve(Path(sys.argv[1])))
