"""Sweep engines: run the points of a sweep serially or in parallel on Dask distributed.

An engine maps one module-level function over the argument tuples of the points and returns,
in the order of the points, ``(result, None)`` or ``(None, "Type: message")`` for a point whose
function raised — a failed point never sinks the others. The Dask engine starts an embedded
``LocalCluster`` (2 worker processes, one thread each, on 127.0.0.1, no dashboard) when it is
entered, or connects to an existing scheduler at once (so that an unreachable address is
bad input, reported before anything is written). Workers import the function's module: the
project must be installed where they run (it is, editable, for a ``LocalCluster``), and
relative paths in a scenario are read from the workers' working folder.

``ssps run --scheduler ADDRESS`` picks the engine (``none``: serial); a run without an active
engine maps its points on a fresh ``LocalCluster`` (``ssps reproduce`` keeps one active for
all its sweeps, twins and ensembles).
"""
from __future__ import annotations

import contextlib
import logging
import shutil
import signal
import tempfile
import threading
from contextvars import ContextVar
from typing import Any, Callable, Sequence

from orchestrator.engine.progress import PointsProgress
from orchestrator.engine.scheduler import checked_address, identity
from orchestrator.safety.errors import BadInput, named
from orchestrator.safety.interrupts import closing, ctrl_c

SERIAL = "none"                # --scheduler none: run the points in this process, in order
CONNECT_TIMEOUT_s = 5.0        # to reach a scheduler and find a worker there [s]
LOCAL_WORKERS = 2

Outcome = tuple[Any, "str | None"]
# the error of the points that Ctrl-C kept from finishing (the others are kept)
INTERRUPTED = "interrupted (Ctrl-C) before it finished"
_active: ContextVar["Engine | None"] = ContextVar("sweep_engine", default=None)


def failure(exc: BaseException) -> str:
    """A point's error as one line: the exception type and message."""
    return f"{type(exc).__name__}: {exc}"


def failed(outcome: Outcome) -> bool:
    """The point raised, or returned a result dict with an ``error`` (no equilibrium)."""
    result, error = outcome
    return error is not None or (isinstance(result, dict) and "error" in result)


class Engine:
    """Serial engine; also the interface. Use ``with engine:`` around the runs that use it."""

    name = "serial"

    def __enter__(self) -> "Engine":
        self._token = _active.set(self)
        return self

    def __exit__(self, *exc_info) -> None:
        _active.reset(self._token)
        closing(self.close)

    def close(self) -> None:
        """Release what the engine holds (nothing, serially)."""

    def map(self, fn: Callable, args: Sequence[tuple],
            progress: PointsProgress) -> list[Outcome]:
        """``fn(*a)`` for each ``a`` of ``args``, in order; exceptions become outcomes, and
        Ctrl-C makes every point not yet finished an ``INTERRUPTED`` one."""
        return self.start(fn, args).collect(progress)

    def start(self, fn: Callable, args: Sequence[tuple]) -> "Batch":
        """The points of ``map``, started (serially: run when collected), so that this
        process can do other work before it collects them."""
        return Batch(fn, args)


class Batch:
    """Points started on an engine: ``collect`` waits for their outcomes (serially: runs
    them), ``cancel`` keeps the finished ones and makes the others ``INTERRUPTED``."""

    def __init__(self, fn: Callable, args: Sequence[tuple]):
        self.fn, self.args = fn, list(args)

    def collect(self, progress: PointsProgress) -> list[Outcome]:
        outcomes: list[Outcome] = []
        try:
            for a in self.args:
                try:
                    outcomes.append((self.fn(*a), None))
                except Exception as exc:
                    if ctrl_c(exc):
                        raise KeyboardInterrupt from None
                    outcomes.append((None, failure(exc)))
                progress.update(len(outcomes), sum(map(failed, outcomes)))
        except KeyboardInterrupt:
            outcomes += [(None, INTERRUPTED)] * (len(self.args) - len(outcomes))
        return outcomes

    def cancel(self) -> list[Outcome]:
        return [(None, INTERRUPTED)] * len(self.args)


class _InterruptedSyncNoise(logging.Filter):
    """Drops one record: the traceback distributed (2026.11) logs through tornado when Ctrl-C
    interrupts ``distributed.utils.sync`` before its future exists — the callback ``cancel``
    it leaves then reads the unassigned ``future`` (NameError). It says nothing of the run,
    which stops cleanly; the README promises no traceback on Ctrl-C."""

    def filter(self, record: logging.LogRecord) -> bool:
        error = record.exc_info[1] if record.exc_info else None
        if not isinstance(error, NameError):
            return True
        frame = error.__traceback__
        while frame.tb_next is not None:
            frame = frame.tb_next
        code = frame.tb_frame.f_code
        return not (code.co_name == "cancel"
                    and code.co_filename.endswith(("distributed/utils.py",
                                                   "distributed\\utils.py")))


# kept for the process: the callback may run while the cluster closes, or after
logging.getLogger("tornado.application").addFilter(_InterruptedSyncNoise())


class DaskEngine(Engine):
    """Points as Dask tasks, on an embedded LocalCluster of ``workers`` processes (``address``
    None) or a scheduler."""

    def __init__(self, address: str | None = None, timeout: float | None = None,
                 workers: int = LOCAL_WORKERS):
        self.address, self.cluster, self.client, self.scratch = address, None, None, None
        self.timeout = CONNECT_TIMEOUT_s if timeout is None else timeout
        self.workers = workers
        self.name = f"dask at {address}" if address else f"dask, {workers} local workers"
        if address:
            self.client = _connect(address, self.timeout)

    def __enter__(self) -> "DaskEngine":
        if self.client is None:
            from distributed import Client, LocalCluster

            # the workers' temporary folder (their FMUs' extractions, Dask's scratch) and the
            # scheduler's scratch are this one, removed with the cluster: a worker stopped in
            # the middle of a point is killed by its nanny and cannot remove its own, and the
            # scheduler left a dask-scratch-space in the temporary folder after every sweep
            self.scratch = tempfile.mkdtemp(prefix="ssps_sweep_")
            try:
                with _starting():
                    self.cluster = LocalCluster(
                        n_workers=self.workers, threads_per_worker=1, processes=True,
                        host="127.0.0.1", dashboard_address=None, silence_logs=logging.ERROR,
                        local_directory=self.scratch, env={"TMPDIR": self.scratch},
                        scheduler_kwargs={"local_directory": self.scratch})
                    self.client = Client(self.cluster, set_as_default=False)
            except BaseException:
                closing(self.close)
                raise
        return super().__enter__()

    def close(self) -> None:
        if self.client is not None:
            self.client.close()
        if self.cluster is not None:
            self.cluster.close()
        if self.scratch is not None:
            shutil.rmtree(self.scratch, ignore_errors=True)
        self.client = self.cluster = self.scratch = None

    def start(self, fn: Callable, args: Sequence[tuple]) -> "DaskBatch":
        # pure=False: a point is computed again on every run, never taken from a cache
        return DaskBatch(self.client, [self.client.submit(fn, *a, pure=False) for a in args])


class DaskBatch:
    """Points submitted as Dask futures (``Batch``'s interface)."""

    def __init__(self, client, futures: list):
        self.client, self.futures = client, futures
        self.outcomes: list[Outcome | None] = [None] * len(futures)

    def collect(self, progress: PointsProgress) -> list[Outcome]:
        from distributed import as_completed

        index = {f.key: i for i, f in enumerate(self.futures)}
        done = bad = 0
        try:
            for future in as_completed(self.futures, loop=self.client.loop):
                outcome = self.outcomes[index[future.key]] = _outcome(future)
                done, bad = done + 1, bad + failed(outcome)
                progress.update(done, bad)
        except KeyboardInterrupt:
            return self.cancel()
        return list(self.outcomes)

    def cancel(self) -> list[Outcome]:
        for i, future in enumerate(self.futures):
            if self.outcomes[i] is None and future.status in ("finished", "error"):
                self.outcomes[i] = _outcome(future)
        self.client.cancel([f for f, o in zip(self.futures, self.outcomes) if o is None])
        return [(None, INTERRUPTED) if o is None else o for o in self.outcomes]


def _outcome(future) -> Outcome:
    return ((future.result(), None) if future.status == "finished"
            else (None, failure(future.exception())))


def engine_for(parallel: bool, scheduler: str | None, tasks: int | None = None) -> Engine:
    """The engine of an ``ssps run`` whose points may run in ``parallel`` (a serial one
    otherwise), ``tasks`` of them at most at a time when known (an embedded cluster starts
    no more workers: a twin's one).

    ``scheduler``: None for an embedded LocalCluster, ``"none"`` for serial, or a scheduler
    address (``tcp://host:port``), checked and reached now: BadInput if it is malformed or
    cannot be reached (``engine.scheduler``), or if there are no points to run on it.
    """
    if scheduler is not None and scheduler != SERIAL:
        if not parallel:
            raise BadInput(f"--scheduler {named(repr(scheduler))}: only a sweep's points, an "
                           "ensemble's members and ssps converge's runs run on a scheduler; "
                           "this run has none")
        return DaskEngine(checked_address(scheduler))
    if not parallel or scheduler == SERIAL:
        return Engine()
    return DaskEngine(workers=min(LOCAL_WORKERS, max(1, tasks or LOCAL_WORKERS)))


def active_engine() -> Engine | None:
    """The engine of the enclosing ``with engine:``, or None."""
    return _active.get()


def run_points(fn: Callable, args: Sequence[tuple], label: str, unit: str = "points"
               ) -> list[Outcome]:
    """Map ``fn`` over the points' ``args`` on the active engine (default: a LocalCluster),
    the progress bar counting ``unit``."""
    engine = _active.get()
    progress = PointsProgress(label, len(args), unit=unit)
    try:
        if engine is not None:
            return engine.map(fn, args, progress)
        with DaskEngine() as local:
            return local.map(fn, args, progress)
    finally:
        progress.close()


@contextlib.contextmanager
def _starting():
    """Ctrl-C and SIGTERM held, not lost, while the LocalCluster starts (1.5-3 s).

    SIGINT is blocked in this thread, and so in the threads the cluster starts and the worker
    processes they spawn (a mask is inherited, across exec too): Ctrl-C at a terminal reaches
    the whole process group, and it is this process that stops the sweep, keeping the
    finished points, and then closes the cluster. (Ignoring SIGINT instead, as before, lost a
    Ctrl-C of the start-up: the sweep ran to the end.) A Ctrl-C or SIGTERM that another
    thread takes meanwhile is noted; once the cluster is up a held Ctrl-C is delivered and a
    noted one raised as KeyboardInterrupt. multiprocessing's resource tracker is started
    first: starting it unblocks SIGINT in the thread that does (``pthread_sigmask(SIG_UNBLOCK)``
    in ``resource_tracker.ensure_running``)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    from multiprocessing import resource_tracker

    resource_tracker.ensure_running()
    came = []
    previous = {s: signal.signal(s, lambda signum, frame: came.append(signum))
                for s in (signal.SIGINT, signal.SIGTERM)}
    mask = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        for number, handler in previous.items():
            signal.signal(number, handler)
        signal.pthread_sigmask(signal.SIG_SETMASK, mask)        # a held Ctrl-C: now
    if came:
        raise KeyboardInterrupt


def _connect(address: str, timeout: float):
    """A Client of the scheduler at ``address``, once it answered ``identity`` within
    ``timeout`` [s] (a Client alone waits for good on a server that never answers)."""
    from distributed import Client

    identity(address, timeout)
    try:
        client = Client(address, timeout=timeout, set_as_default=False)
    except (OSError, TimeoutError, ValueError, TypeError) as exc:
        raise BadInput(f"--scheduler {address}: no Dask scheduler reachable within "
                       f"{timeout:g} s ({exc})") from None
    try:
        client.wait_for_workers(1, timeout=timeout)
    except (OSError, TimeoutError) as exc:
        client.close()
        raise BadInput(f"--scheduler {address}: the scheduler has no workers "
                       f"({exc})") from None
    return client
