"""The master: runs a system with an algorithm over a fixed communication step, from a step
counter (t_k = t0 + k h, never a running sum), initialising it consistently at t0 and calling
the observers; a Ctrl-C or a slave's failure stops it after the last complete step, with
everything recorded so far."""
from __future__ import annotations

import contextlib
import math
import time as clock
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from orchestrator.master.algorithms import Algorithm
from orchestrator.master.exchange import Exchange, Outputs
from orchestrator.safety.interrupts import at_once, deferred_interrupt
from orchestrator.master.observers import Observer, ObserverPlan
from orchestrator.master.slaves import SlaveError
from orchestrator.master.system import System

# relative mismatch accepted between (t_end − t0) / h and the nearest whole number of steps
_STEP_DIVISION_TOLERANCE = 1e-9


INIT_TOLERANCE = 1e-13    # relative change of an input that still counts at t0
INIT_MAX_PASSES = 100


def _differs(new: Any, old: Any) -> bool:
    if old is None:
        return True
    if isinstance(new, float) and isinstance(old, float):
        return abs(new - old) > INIT_TOLERANCE * max(abs(new), abs(old))
    return new != old


@dataclass
class RunResult:
    """What a run produced, complete or not.

    Attributes
    ----------
    times : ndarray
        Communication points recorded [s], t0 first.
    records : dict[str, ndarray]
        Every observer's arrays, one value per recorded time.
    complete : bool
        False if the run was interrupted or a slave failed.
    steps : int
        Communication steps done.
    residuals, iterations : ndarray (steps,)
        Residual of each step (relative to the amplitude so far) [1] and its passes.
    interface_defects : ndarray (steps, connections)
        |source value − input used| of every step and connection [the connection's unit].
    interface_scale : ndarray (connections,)
        Largest |value| each connection carried [its unit].
    error : SlaveError or None
        Why the run stopped early (slave, time [s], message), if a slave failed.
    wall_time_s : float
        Wall-clock time of the run [s].
    note : str or None
        How the algorithm ran the system, when a user should know (a fallback).
    """

    times: np.ndarray
    records: dict[str, np.ndarray]
    complete: bool
    steps: int
    residuals: np.ndarray
    iterations: np.ndarray
    interface_defects: np.ndarray
    interface_scale: np.ndarray
    error: SlaveError | None = None
    wall_time_s: float = 0.0
    note: str | None = None

    @property
    def max_interface_residual(self) -> float:
        """Largest defect relative to its connection's amplitude over the run [1] (0 if none)."""
        if not self.interface_defects.size:
            return 0.0
        scale = np.maximum(self.interface_scale, np.finfo(float).tiny)
        return float(np.max(self.interface_defects / scale))


def step_count(t0: float, t_end: float, h: float) -> int:
    """Number of steps of ``h`` [s] from ``t0`` to ``t_end`` [s]; ValueError unless it divides."""
    span = t_end - t0
    if not (math.isfinite(span) and span > 0.0):
        raise ValueError(f"t_end = {t_end!r} s must be after t0 = {t0!r} s")
    n = round(span / h)
    if n < 1 or abs(n * h - span) > _STEP_DIVISION_TOLERANCE * span:
        raise ValueError(f"step {h!r} s does not divide the interval [{t0!r}, {t_end!r}] s "
                         "into a whole number of steps")
    return n


class Master:
    """Runs a system with a fixed communication step, from a step counter.

    Initialisation at ``t0``: parameters are applied, then the slaves are initialised one by
    one in the algorithm's order; before its ``initialize`` each slave receives the ``t0``
    outputs of the slaves already initialised that feed it, while inputs from slaves later in
    the order keep their start values (FMI 2 gives no outputs before the end of
    initialisation, so an algebraic loop at ``t0`` is broken where the order puts it: put
    first the slaves whose ``t0`` outputs do not depend on their inputs).

    Parameters
    ----------
    system : System
        Slaves, connections and parameters.
    algorithm : Algorithm
        Jacobi, GaussSeidel or IterativeGaussSeidel.
    step : float
        Communication step h [s], > 0.
    t0 : float
        Start time [s].
    observers : list[Observer]
        Read-only observers, called at t0 and after every step.
    """

    def __init__(self, system: System, algorithm: Algorithm, step: float, t0: float = 0.0,
                 observers: list[Observer] = ()):
        if not (math.isfinite(step) and step > 0.0):
            raise ValueError(f"step = {step!r} s: must be a finite number > 0")
        self.system, self.algorithm = system, algorithm
        self.step, self.t0 = float(step), float(t0)
        self.observers = list(observers)
        self._used = False

    def run(self, t_end: float, on_step: Callable[[int, int, float], None] | None = None
            ) -> RunResult:
        """Run from ``t0`` to ``t_end`` [s] and terminate the slaves.

        The structure, the step and the algorithm are checked before any slave is
        initialised (SystemStructureError / ValueError). A SlaveError or a Ctrl-C stops the run after
        the last complete step, with ``complete = False`` and everything recorded so far.

        Parameters
        ----------
        t_end : float
            End time [s]; ``(t_end - t0) / step`` must be a whole number (to 1e-9 relative).
        on_step : callable, optional
            ``on_step(steps_done, total_steps, t)`` after every step, t [s].
        """
        if self._used:
            raise RuntimeError("a Master runs once: build a new one with fresh slaves")
        n = step_count(self.t0, t_end, self.step)
        self.system.check()
        self.algorithm.check(self.system)
        plan = self._plan = ObserverPlan(self.observers, self.system)
        self._extras: dict[tuple[int, ...], dict[str, list[str]]] = {}
        self._readings: dict[tuple[int, ...], dict[str, tuple[str, ...]]] = {}
        exchange = self._exchange = Exchange(self.system, self.algorithm.reads())
        self._used = True
        started = clock.perf_counter()
        times, reports, error, stopped = [], [], None, False
        try:
            with deferred_interrupt() as interrupt:
                try:
                    with at_once():            # no step to keep whole: stop at once
                        self._initialize(exchange)
                    self._observe(times, self.t0, exchange.current, plan.due(0))
                    for k in range(n):
                        due = plan.due(k + 1)
                        if self.algorithm.single_pass:
                            exchange.reading = self._reading(exchange, due)
                        outputs, report = self.algorithm.advance(
                            exchange, self.t0 + k * self.step, self.step)
                        exchange.advance(outputs)
                        reports.append(report)
                        t = self.t0 + (k + 1) * self.step
                        self._observe(times, t, outputs, due)
                        if on_step is not None:
                            on_step(k + 1, n, t)
                        if interrupt["set"]:
                            stopped = True
                            break
                except SlaveError as failure:
                    error = failure
                except KeyboardInterrupt:
                    stopped = True
        finally:
            with deferred_interrupt() as late:     # every slave terminated, its folder gone
                self._terminate()
            stopped = stopped or late["set"]
        return RunResult(
            times=np.array(times), records=plan.records(len(times)),
            complete=error is None and not stopped, steps=len(reports),
            residuals=np.array([r.residual for r in reports], float),
            iterations=np.array([r.iterations for r in reports], int),
            interface_defects=np.array([r.defects for r in reports], float).reshape(
                len(reports), len(exchange.links)),
            interface_scale=np.array(exchange.scale, float),
            error=error, wall_time_s=clock.perf_counter() - started, note=self.algorithm.note)

    def _initialize(self, exchange: Exchange) -> None:
        """Consistent values at t0: every slave enters initialisation (in the algorithm's
        order, fed by those before it), then passes over the order set every connected input
        to its source's current output until no input changes by more than ``INIT_TOLERANCE``
        (relative), which resolves algebraic loops such as the SSPS's added-mass coupling
        (attitude acceleration ↔ coupling torque); then all exit initialisation."""
        self.system.apply_parameters()
        outputs: Outputs = {}
        order = self.algorithm.order(self.system)
        for name in order:
            slave = self.system.slaves[name]
            slave.set_inputs({exchange.links[i].target_variable: exchange.source_value(outputs, i)
                              for i in exchange.into[name]
                              if exchange.links[i].source_slave in outputs})
            slave.enter_initialization(self.t0)
            outputs[name] = exchange.read(name)
        used = {i: None for i in range(len(exchange.links))}
        for _ in range(INIT_MAX_PASSES):
            changed = False
            for name in order:
                new = {i: exchange.source_value(outputs, i) for i in exchange.into[name]}
                moved = {i: v for i, v in new.items() if _differs(v, used[i])}
                if moved:
                    changed = True
                    used.update(moved)
                    self.system.slaves[name].set_inputs(
                        {exchange.links[i].target_variable: v for i, v in moved.items()})
                    outputs[name] = exchange.read(name)
            if not changed:
                break
        for name in order:
            self.system.slaves[name].exit_initialization()
            outputs[name] = exchange.read(name)
        exchange.advance(outputs)

    def _extra(self, exchange: Exchange, due: tuple[int, ...]) -> dict[str, list[str]]:
        """{slave: outputs} that the observers ``due`` read and no connection carries."""
        extra = self._extras.get(due)
        if extra is None:
            extra = self._extras[due] = {
                slave: kept for slave, names in self._plan.wanted(due).items()
                if (kept := [n for n in names if n not in exchange.needed[slave]])}
        return extra

    def _reading(self, exchange: Exchange, due: tuple[int, ...]) -> dict[str, tuple[str, ...]]:
        """``Exchange.reading`` for a step whose end the observers ``due`` record."""
        reading = self._readings.get(due)
        if reading is None:
            extra = self._extra(exchange, due)
            reading = self._readings[due] = {
                name: exchange.needed[name] + tuple(extra.get(name, ())) for name in
                exchange.needed}
        return reading

    def _observe(self, times: list[float], t: float, outputs: Outputs,
                 due: tuple[int, ...]) -> None:
        """Call the observers ``due`` at the communication point ``t`` [s], after reading
        what they need that the last reads of the step did not bring."""
        times.append(t)
        missing = {slave: names for slave, names in self._extra(self._exchange, due).items()
                   if names[0] not in outputs.get(slave, {})}
        if missing:
            outputs = {**outputs}
            for slave, names in missing.items():
                outputs[slave] = {**outputs.get(slave, {}),
                                  **self.system.slaves[slave].get_outputs(names)}
        self._plan.observe(due, t, outputs)

    def _terminate(self) -> None:
        """Terminate every slave, reporting none of their errors over the run's own."""
        for slave in self.system.slaves.values():
            with contextlib.suppress(SlaveError):
                slave.terminate()
