"""Co-simulation algorithms: how the slaves are stepped and the values transferred over one
communication step — Jacobi, Gauss-Seidel and iterative Gauss-Seidel with rollback
(``orchestrator.master.exchange`` has the timing convention and the interface defects)."""
from __future__ import annotations

import abc
from typing import Any, Callable

import numpy as np

from orchestrator.master.exchange import Exchange, Outputs, StepReport
from orchestrator.master.system import System, SystemStructureError

EXTRAPOLATIONS = ("zoh", "linear")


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

    def reads(self) -> dict[str, tuple[str, ...]]:
        """{slave: outputs} this algorithm reads at every point besides the connected ones
        (valid after ``check``)."""
        return {}

    @property
    def note(self) -> str | None:
        """What a user should know of how the algorithm ran the system (a fallback), or
        None."""
        return None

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
            raise SystemStructureError(f"Gauss-Seidel order {self._order} must name every slave of "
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
