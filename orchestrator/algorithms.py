"""Co-simulation algorithms (Jacobi, Gauss-Seidel, iterative Gauss-Seidel) and the master loop.

Timing convention. Our components enforce their equations at the END of each step with the
inputs set before ``doStep``. So the value given to an input before the step t_k → t_{k+1} is a
prediction of its source at t_{k+1}: "zoh" holds the value at t_k, "linear" extrapolates the
last two communication points, 2 u_k − u_{k−1} (zoh on the first step). Communication points
come from a step counter, t_k = t0 + k h, never from a running sum.

Interface defect of a connection over a step: |source value at t_{k+1} − input value used|,
in the connection's unit. The step's residual, which the iterative scheme drives below its
tolerance, is the largest defect relative to the largest |value| that connection has carried
so far; the run's ``max_interface_residual`` divides by the amplitude over the whole run.
Integer and String connections are always held (zoh) and have no defect.
"""
from __future__ import annotations

import abc
import contextlib
import math
import signal
import threading
import time as clock
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from .observers import Observer
from .slaves import SlaveError
from .system import System, SystemError

EXTRAPOLATIONS = ("zoh", "linear")
# relative mismatch accepted between (t_end − t0) / h and the nearest whole number of steps
_STEP_DIVISION_TOLERANCE = 1e-9

Outputs = dict[str, dict[str, Any]]   # {slave: {output: value}}


@dataclass(frozen=True)
class _Link:
    """One connection, resolved: source and target slave and variable, and whether it is Real."""

    source_slave: str
    source_variable: str
    target_slave: str
    target_variable: str
    real: bool


@dataclass(frozen=True)
class StepReport:
    """One step: residual [1] and defects (per connection, its unit; module docstring), passes."""

    residual: float
    iterations: int
    defects: list[float]


class Exchange:
    """The values on the connections: source outputs at the last two communication points.

    Parameters
    ----------
    system : System
        A checked system.
    """

    def __init__(self, system: System):
        self.slaves = system.slaves
        self.links = [_Link(c.source_slave, c.source_variable, c.target_slave,
                            c.target_variable, system.port(c.source).type == "Real")
                      for c in system.connections]
        self.into = {name: [i for i, link in enumerate(self.links) if link.target_slave == name]
                     for name in self.slaves}
        # per target slave: (connection, target variable, source slave, source variable)
        self.feeds = {name: [(i, self.links[i].target_variable, self.links[i].source_slave,
                              self.links[i].source_variable) for i in into]
                      for name, into in self.into.items()}
        needed = {name: dict() for name in self.slaves}   # ordered sets of output names
        for link in self.links:
            needed[link.source_slave][link.source_variable] = None
        self.needed = {name: tuple(names) for name, names in needed.items()}
        # what ``read`` fetches: ``needed``, plus what the master asks for at this step
        self.reading = dict(self.needed)
        self.current: Outputs = {}
        self.previous: Outputs | None = None
        self.scale = [0.0] * len(self.links)   # max |value| carried so far, per connection
        # (index, source slave, source variable) of the Real connections: those with defects
        self._real = [(i, link.source_slave, link.source_variable)
                      for i, link in enumerate(self.links) if link.real]

    def read(self, name: str) -> dict[str, Any]:
        """The outputs of slave ``name`` in ``reading``: those connections need, and those
        the master's observers will read at the coming point (one fmi2Get, not two)."""
        names = self.reading[name]
        return self.slaves[name].get_outputs(names) if names else {}

    def source_value(self, outputs: Outputs, i: int) -> Any:
        link = self.links[i]
        return outputs[link.source_slave][link.source_variable]

    def predict(self, i: int, extrapolation: str) -> Any:
        """The value of connection ``i`` predicted at the end of the coming step."""
        now = self.source_value(self.current, i)
        if extrapolation == "linear" and self.links[i].real and self.previous is not None:
            return 2.0 * now - self.source_value(self.previous, i)
        return now

    def advance(self, outputs: Outputs) -> None:
        """Make ``outputs`` the values at the newest communication point."""
        self.previous, self.current = (self.current or None), outputs
        scale = self.scale
        for i, slave, variable in self._real:
            value = abs(outputs[slave][variable])
            if value > scale[i]:
                scale[i] = value

    def compare(self, outputs: Outputs, used: dict[int, Any], iterations: int) -> StepReport:
        """The defects of the inputs ``used`` against the source values in ``outputs``."""
        defects, residual = [0.0] * len(self.links), 0.0
        for i, slave, variable in self._real:
            new = outputs[slave][variable]
            defect = abs(new - used[i])
            if defect:
                defects[i] = defect
                residual = max(residual, defect / max(self.scale[i], abs(new), abs(used[i])))
        return StepReport(residual, iterations, defects)


class Algorithm(abc.ABC):
    """How slaves are stepped and values transferred over one communication step.

    ``single_pass``: every slave steps once per communication step, so what a slave's last
    read returns is its output at the new point (the master then reads the observers'
    outputs with it)."""

    single_pass = True

    def order(self, system: System) -> list[str]:
        """Order of initialisation (and of stepping, for Gauss-Seidel): the system's order."""
        return list(system.slaves)

    def check(self, system: System) -> None:
        """Raise ValueError if this algorithm cannot run ``system``."""

    @abc.abstractmethod
    def advance(self, exchange: Exchange, t: float, h: float) -> tuple[Outputs, StepReport]:
        """Step every slave from ``t`` to ``t + h`` [s]; return the outputs at ``t + h``."""


def _check_extrapolation(extrapolation: str) -> str:
    if extrapolation not in EXTRAPOLATIONS:
        raise ValueError(f"extrapolation {extrapolation!r} not in {EXTRAPOLATIONS}")
    return extrapolation


class Jacobi(Algorithm):
    """All slaves step in parallel from the time-t_k values: a one-step delay per connection.

    Parameters
    ----------
    extrapolation : {"zoh", "linear"}
        Prediction of every input at the end of the step.
    """

    def __init__(self, extrapolation: str = "zoh"):
        self.extrapolation = _check_extrapolation(extrapolation)

    def advance(self, exchange: Exchange, t: float, h: float) -> tuple[Outputs, StepReport]:
        used = {i: exchange.predict(i, self.extrapolation) for i in range(len(exchange.links))}
        for name, slave in exchange.slaves.items():
            if exchange.feeds[name]:
                slave.set_inputs({target: used[i] for i, target, _, _ in exchange.feeds[name]})
        for slave in exchange.slaves.values():
            slave.do_step(t, h)
        outputs = {name: exchange.read(name) for name in exchange.slaves}
        return outputs, exchange.compare(outputs, used, 1)


class GaussSeidel(Algorithm):
    """Slaves step one after the other in ``order``.

    A slave receives the t_{k+1} outputs of the slaves stepped before it in this step, and the
    predictions (``extrapolation``) of the others' values.

    Parameters
    ----------
    order : list[str]
        Every slave name exactly once.
    extrapolation : {"zoh", "linear"}
        Prediction of inputs whose source has not stepped yet.
    """

    def __init__(self, order: list[str], extrapolation: str = "zoh"):
        self._order = list(order)
        self.extrapolation = _check_extrapolation(extrapolation)

    def order(self, system: System) -> list[str]:
        return list(self._order)

    def check(self, system: System) -> None:
        if sorted(self._order) != sorted(system.slaves):
            raise SystemError(f"Gauss-Seidel order {self._order} must name every slave of "
                              f"the system once: {list(system.slaves)}")

    def advance(self, exchange: Exchange, t: float, h: float) -> tuple[Outputs, StepReport]:
        outputs, used = _sequential_pass(
            exchange, self._order, t, h, lambda i: exchange.predict(i, self.extrapolation))
        return outputs, exchange.compare(outputs, used, 1)


def _sequential_pass(exchange: Exchange, order: list[str], t: float, h: float,
                     guess: Callable[[int], Any], kept: Outputs | None = None
                     ) -> tuple[Outputs, dict[int, Any]]:
    """One Gauss-Seidel pass; ``guess(i)`` gives connection ``i`` while its source waits;
    the slaves in ``kept`` have stepped already (these are their outputs)."""
    outputs: Outputs = dict(kept or {})
    used: dict[int, Any] = {}
    for name in order:
        feeds = exchange.feeds[name]
        if kept and name in kept:             # its inputs come from kept slaves only
            for i, _, source, variable in feeds:
                used[i] = outputs[source][variable]
            continue
        values = {}
        for i, target, source, variable in feeds:
            value = outputs[source][variable] if source in outputs else guess(i)
            used[i] = values[target] = value
        slave = exchange.slaves[name]
        if values:
            slave.set_inputs(values)
        slave.do_step(t, h)
        outputs[name] = exchange.read(name)
    return outputs, used


class IterativeGaussSeidel(GaussSeidel):
    """Gauss-Seidel passes repeated from saved states until the interface residual converges.

    Each step saves every slave's state, runs a pass (the first with linearly extrapolated
    inputs), and restores and repeats while the residual exceeds ``tolerance``, at most
    ``max_iterations`` passes; the last pass is kept and its residual reported. Every slave
    must be able to roll back. A slave whose inputs cannot change between passes (no inputs,
    or only from such slaves before it: the Environment) steps once and is not rolled back.
    The inputs a pass must guess g (those fed by slaves later in the order) are updated from
    the residual r = (pass output − g) by

    - "quasi-newton" (default): g ← g − J⁻¹ r with a Broyden estimate J of ∂r/∂g, started at
      −I (the plain Gauss-Seidel update) and carried over from step to step, so that once the
      coupling's Jacobian is learnt a step takes two or three passes;
    - "aitken": g ← g + ω r with Aitken's dynamic relaxation ω;
    - "none": g ← pass output (plain fixed-point passes).

    Parameters
    ----------
    order : list[str]
        Every slave name exactly once.
    tolerance : float
        Accepted relative interface residual [1].
    max_iterations : int
        Most passes per step.
    relaxation : str
        "quasi-newton", "aitken" or "none".
    """

    RELAXATIONS = ("quasi-newton", "aitken", "none")
    single_pass = False

    def __init__(self, order: list[str], tolerance: float = 1e-10, max_iterations: int = 10,
                 relaxation: str = "quasi-newton"):
        super().__init__(order, "linear")
        if not tolerance > 0.0:
            raise ValueError(f"tolerance = {tolerance!r}: must be > 0")
        if max_iterations < 1:
            raise ValueError(f"max_iterations = {max_iterations!r}: must be >= 1")
        if relaxation not in self.RELAXATIONS:
            raise ValueError(f"relaxation = {relaxation!r}: expected one of {self.RELAXATIONS}")
        self.tolerance, self.max_iterations = tolerance, int(max_iterations)
        self.relaxation = relaxation
        self._jacobian: np.ndarray | None = None     # Broyden estimate of ∂r/∂g

    def check(self, system: System) -> None:
        super().check(system)
        fixed = [name for name, slave in system.slaves.items() if not slave.can_rollback]
        if fixed:
            raise ValueError(f"iterative Gauss-Seidel needs rollback, but slave {fixed[0]!r} "
                             "cannot save and restore its state")

    def _fixed(self, exchange: Exchange) -> set[str]:
        """Slaves whose inputs are the same in every pass: each of their sources is fixed too
        and steps before them (a slave without inputs is fixed). They step once per
        communication step and are neither saved nor restored."""
        fixed: set[str] = set()
        for position, name in enumerate(self._order):
            sources = [exchange.links[i].source_slave for i in exchange.into[name]]
            if all(source in fixed and self._order.index(source) < position
                   for source in sources):
                fixed.add(name)
        return fixed

    def advance(self, exchange: Exchange, t: float, h: float) -> tuple[Outputs, StepReport]:
        fixed = self._fixed(exchange)
        slaves = [exchange.slaves[name] for name in self._order if name not in fixed]
        tokens = [slave.save_state() for slave in slaves]
        guesses: dict[int, Any] = {}          # the guessed inputs of the next pass
        guessed: list[int] = []               # connections guessed in this pass

        def guess(i: int) -> Any:
            guessed.append(i)
            return guesses[i] if i in guesses else exchange.predict(i, "linear")

        iteration, omega, previous = 0, 1.0, None
        kept: Outputs = {}                    # the fixed slaves' outputs, after pass 1
        try:
            while True:
                iteration += 1
                guessed.clear()
                outputs, used = _sequential_pass(exchange, self._order, t, h, guess, kept)
                report = exchange.compare(outputs, used, iteration)
                if report.residual <= self.tolerance or iteration == self.max_iterations:
                    return outputs, report
                for slave, token in zip(slaves, tokens):
                    slave.restore_state(token)
                kept = {name: outputs[name] for name in fixed}
                real = [i for i in guessed if exchange.links[i].real]
                g = np.array([used[i] for i in real], float)
                r = np.array([exchange.source_value(outputs, i) for i in real], float) - g
                step, omega = self._update(g, r, previous, omega)
                previous = (g, r)
                guesses = {i: exchange.source_value(outputs, i) for i in guessed}
                guesses.update({i: gi + si for i, gi, si in zip(real, g, step)})
        finally:
            for slave, token in zip(slaves, tokens):
                slave.free_state(token)

    def _update(self, g, r, previous, omega) -> tuple[np.ndarray, float]:
        """The change of the guessed inputs from the residual r at g, and Aitken's ω."""
        if self.relaxation == "none":
            return r, omega
        if self.relaxation == "aitken":
            if previous is not None:
                dr = r - previous[1]
                if dr @ dr > 0.0:
                    omega = -omega * float(previous[1] @ dr) / float(dr @ dr)
            return omega * r, omega
        if self._jacobian is None or self._jacobian.shape != (r.size, r.size):
            self._jacobian = -np.eye(r.size)
        if previous is not None:
            dg, dr = g - previous[0], r - previous[1]
            if dg @ dg > 0.0:
                self._jacobian += np.outer(dr - self._jacobian @ dg, dg) / float(dg @ dg)
        try:
            return -np.linalg.solve(self._jacobian, r), omega
        except np.linalg.LinAlgError:
            self._jacobian = -np.eye(r.size)
            return r, omega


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


def ctrl_c(exc: BaseException) -> bool:
    """Whether ``exc`` is Ctrl-C: a KeyboardInterrupt, or the SystemError a compiled (numba)
    function turns it into when it lands during the call."""
    return isinstance(exc, KeyboardInterrupt) or (
        isinstance(exc, SystemError)
        and any(isinstance(e, KeyboardInterrupt) for e in (exc.__cause__, exc.__context__)))


@contextlib.contextmanager
def deferred_interrupt():
    """Turn the first Ctrl-C into a flag checked between steps; a second one interrupts now.

    A step is never cut in the middle (an interrupt inside a compiled kernel would surface as
    a SystemError). Only the main thread can own a signal handler; elsewhere a
    KeyboardInterrupt is caught by the loop instead.
    """
    flag = {"set": False}
    if threading.current_thread() is not threading.main_thread():
        yield flag
        return

    def handler(signum, frame):
        if flag["set"]:
            raise KeyboardInterrupt
        flag["set"] = True

    previous = signal.signal(signal.SIGINT, handler)
    try:
        yield flag
    finally:
        signal.signal(signal.SIGINT, previous)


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
        initialised (SystemError / ValueError). A SlaveError or a Ctrl-C stops the run after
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
        self._reads = {o: o.start(self.system) for o in self.observers}
        self._plans: dict[tuple[int, ...], dict[str, list[str]]] = {}
        self._readings: dict[tuple[int, ...], dict[str, tuple[str, ...]]] = {}
        exchange = self._exchange = Exchange(self.system)
        self._used = True
        started = clock.perf_counter()
        times, reports, error, stopped = [], [], None, False
        try:
            with deferred_interrupt() as interrupt:
                try:
                    self._initialize(exchange)
                    self._observe(times, self.t0, exchange.current, self._due(0))
                    for k in range(n):
                        due = self._due(k + 1)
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
            self._terminate()
        return RunResult(
            times=np.array(times), records=self._records(len(times)),
            complete=error is None and not stopped, steps=len(reports),
            residuals=np.array([r.residual for r in reports], float),
            iterations=np.array([r.iterations for r in reports], int),
            interface_defects=np.array([r.defects for r in reports], float).reshape(
                len(reports), len(exchange.links)),
            interface_scale=np.array(exchange.scale, float),
            error=error, wall_time_s=clock.perf_counter() - started)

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

    def _due(self, k: int) -> tuple[int, ...]:
        """The observers due at communication point ``k`` (``Observer.every``)."""
        return tuple(i for i, o in enumerate(self.observers) if k % o.every == 0)

    def _extra(self, exchange: Exchange, due: tuple[int, ...]) -> dict[str, list[str]]:
        """{slave: outputs} that the observers ``due`` read and no connection carries."""
        plan = self._plans.get(due)
        if plan is None:
            wanted: dict[str, dict[str, None]] = {}
            for i in due:
                for slave, variable in self._reads[self.observers[i]]:
                    if variable not in exchange.needed[slave]:
                        wanted.setdefault(slave, {})[variable] = None
            plan = self._plans[due] = {slave: list(names) for slave, names in wanted.items()}
        return plan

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
        for i in due:
            self.observers[i].observe(t, outputs)

    def _records(self, count: int) -> dict[str, np.ndarray]:
        """Every observer's arrays, cut to the ``count`` times recorded completely."""
        records: dict[str, np.ndarray] = {}
        for observer in self.observers:
            records.update({k: v[:count] for k, v in observer.arrays().items()})
        return records

    def _terminate(self) -> None:
        """Terminate every slave, reporting none of their errors over the run's own."""
        for slave in self.system.slaves.values():
            with contextlib.suppress(SlaveError):
                slave.terminate()
