"""Ctrl-C and SIGTERM during a run: the first one is a flag the loops check between steps, a
second one interrupts at once; both keep what was computed. While the results are written
both wait until they are (``shielded``), so that every file is whole and summary.json says
how the run ended.

SIGTERM (``kill``, a batch system ending a job) is handled like Ctrl-C: the run stops, its
results are kept and the FMUs' temporary folders are removed (only SIGKILL skips that).

Where there is no step to keep whole — a system's initialisation, which may take minutes (the
Thermal's periodic start) — the first one interrupts at once (``at_once``). An FMU runs in
this interpreter, so the KeyboardInterrupt is raised inside its code, which turns it into an
FMI error; ``stop_requested`` tells the master that the error is the stop, not a failure.
"""
from __future__ import annotations

import contextlib
import signal
import sys
import threading

STOPS = (signal.SIGINT, signal.SIGTERM)
STOPPED = "interrupted (Ctrl-C or SIGTERM)"     # the summary's error of a stopped run


def ctrl_c(exc: BaseException) -> bool:
    """Whether ``exc`` is Ctrl-C: a KeyboardInterrupt, or the SystemError a compiled (numba)
    function turns it into when it lands during the call."""
    return isinstance(exc, KeyboardInterrupt) or (
        isinstance(exc, SystemError)
        and any(isinstance(e, KeyboardInterrupt) for e in (exc.__cause__, exc.__context__)))


@contextlib.contextmanager
def _handled(handler, then_ignored: bool = False):
    """``handler`` for SIGINT and SIGTERM inside the block (the main thread only: elsewhere
    a KeyboardInterrupt is caught by the loop instead), the previous ones after it — or,
    ``then_ignored``, none: the process only exits after the block."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {s: signal.signal(s, handler) for s in STOPS}
    try:
        yield
    finally:
        for s, h in previous.items():
            signal.signal(s, signal.SIG_IGN if then_ignored else h)


_requested = {"set": False}           # a stop was asked for during this command


def stop_requested() -> bool:
    """Whether Ctrl-C or SIGTERM came since the command began (``stops_interrupt``)."""
    return _requested["set"]


def _interrupt(signum, frame):
    _requested["set"] = True
    raise KeyboardInterrupt


@contextlib.contextmanager
def stops_interrupt(then_exits: bool = False):
    """SIGTERM raises KeyboardInterrupt inside the block, as Ctrl-C does: a whole command
    then stops through its ``finally`` blocks (FMUs terminated, temporary folders removed).
    ``then_exits``: the process exits after the block, so a signal after it has nothing left
    to stop and is ignored (a second Ctrl-C as the command returned killed the process by
    SIGINT, its status -2, its exit unfinished)."""
    _requested["set"] = False
    with _handled(_interrupt, then_ignored=then_exits):
        yield


@contextlib.contextmanager
def at_once():
    """The first Ctrl-C or SIGTERM interrupts at once inside the block (there is no step to
    keep whole: an initialisation), whatever the handler around it."""
    with _handled(_interrupt):
        yield


@contextlib.contextmanager
def deferred_interrupt():
    """Turn the first Ctrl-C (or SIGTERM) into a flag checked between steps; a second one
    interrupts now.

    A step is never cut in the middle (an interrupt inside a compiled kernel would surface as
    a SystemError).
    """
    flag = {"set": False}

    def handler(signum, frame):
        _requested["set"] = True
        if flag["set"]:
            raise KeyboardInterrupt
        flag["set"] = True

    with _handled(handler):
        yield flag


def closing(close) -> None:
    """``close()`` (a cluster, the slaves, temporary folders) run to its end although Ctrl-C
    or SIGTERM comes meanwhile — the first waits and is raised after it, a second one
    interrupts at once — so that what a run leaves behind is removed."""
    with deferred_interrupt() as came:
        close()
    if came["set"]:
        raise KeyboardInterrupt


@contextlib.contextmanager
def shielded():
    """Ctrl-C and SIGTERM wait until the block ends (the results being written, each file
    whole); the first that came is then raised as KeyboardInterrupt."""
    flag = {"set": False}

    def handler(signum, frame):
        if not flag["set"]:
            print("\nssps: stopping once the results are written", file=sys.stderr,
                  flush=True)
        flag["set"] = _requested["set"] = True

    with _handled(handler):
        yield
    if flag["set"]:
        raise KeyboardInterrupt
