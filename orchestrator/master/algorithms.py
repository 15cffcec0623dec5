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


# the interface of the strongly coupled scheme (docs/strong_coupling.md): the attitude's
# preview of the coming step and its answer to the torque, the panel's solved attitude
SIGNALS = tuple(f"{a}{s}" for a in ("roll", "pitch", "yaw")
                for s in ("", "_rate", "_acceleration"))
TORQUES = tuple(f"torque_{ax}" for ax in "xyz")
_RESPONSE = tuple(f"acceleration_per_torque[{i},{j}]" for i in range(3) for j in range(3))
PREVIEW_OUTPUTS = (tuple(f"preview.{s}" for s in SIGNALS)
                   + tuple(f"preview.{t}" for t in TORQUES)
                   + tuple(f"preview.{r}" for r in _RESPONSE) + ("preview.step",))
RESPONSE_INPUTS = (tuple(f"attitude_response[{i},{j}]" for i in range(3) for j in range(3))
                   + tuple(f"previewed_{t}" for t in TORQUES))
SOLVED_OUTPUTS = tuple(f"solved_{s}" for s in SIGNALS)


def interface_pair(system: System) -> tuple[str, str] | str:
    """(attitude, panel): the slave that previews its step and answers the torque, and the
    slave that takes that answer and solves the attitude with its own step, connected as
    the paper's pair (the 9 attitude signals one way, the 3 torques back); or why there is
    none, as a sentence."""
    def has(slave, names, causality):
        ports = slave.ports()
        return all(n in ports and ports[n].causality == causality for n in names)

    attitudes = [n for n, s in system.slaves.items() if has(s, PREVIEW_OUTPUTS, "output")]
    panels = [n for n, s in system.slaves.items()
              if has(s, RESPONSE_INPUTS, "input") and has(s, SOLVED_OUTPUTS, "output")]
    if len(attitudes) != 1 or len(panels) != 1:
        return (f"{len(attitudes)} slaves give the attitude's preview and answer to a torque "
                f"(outputs preview.*) and {len(panels)} take it (inputs attitude_response"
                "[i,j]): the scheme needs one of each")
    attitude, panel = attitudes[0], panels[0]
    links = {(c.source, c.target) for c in system.connections}
    wanted = ({(f"{attitude}.{s}", f"{panel}.{s}") for s in SIGNALS}
              | {(f"{panel}.{t}", f"{attitude}.{t}") for t in TORQUES})
    missing = sorted(wanted - links)
    if missing:
        return (f"the connection {missing[0][0]} -> {missing[0][1]} between {attitude!r} "
                f"and {panel!r} is missing")
    return attitude, panel


class StrongCoupling(Algorithm):
    """Gauss-Seidel in one pass a step with the panel–attitude loop closed inside the panel's
    step (docs/strong_coupling.md).

    Before the step the attitude slave has previewed it — its end state with the coupling
    torque held, and S = ∂θ̈/∂τ, its answer to a change of that torque. The panel slave steps
    first with the preview as its attitude inputs and S as ``attitude_response``: inside its
    taut-set iteration it solves the attitude's correction with its own torque, as the
    monolithic solve does. The attitude then steps with the panel's torque and lands where the
    panel assumed, to the preview's linearisation (second order in the torque's change over a
    step). The interface defect compares the attitude's outputs with the panel's
    ``solved_*``. The other slaves step as in Gauss-Seidel (``order``, linear extrapolation).

    The preview holds for one Newmark step of h: a step whose ``preview.step`` differs (an
    attitude that takes shorter sub-steps, or the first step of one whose ``max_substep``
    exceeds h) runs as ``IterativeGaussSeidel`` (quasi-Newton), and so does the whole run of a
    system without such a pair (a foreign FMU that gives no preview); ``note`` says so.
    """

    def __init__(self, order: list[str], tolerance: float = 1e-9, max_iterations: int = 30):
        self._order = list(order)
        self._fallback = IterativeGaussSeidel(order, tolerance, max_iterations)
        self._pair: tuple[str, str] | None = None
        self._note: str | None = None
        self._stepping: list[str] = []        # the strong pass: the panel before the attitude
        self._iterated: dict[float, int] = {}  # {sub-step of a preview not for h [s]: steps}

    def check(self, system: System) -> None:
        if sorted(self._order) != sorted(system.slaves):
            raise SystemStructureError(f"order {self._order} must name every slave of the "
                                       f"system once: {list(system.slaves)}")
        pair = interface_pair(system)
        if isinstance(pair, str):
            self._pair, self._note = None, (f"strong coupling not possible: {pair}; "
                                            "iterative Gauss-Seidel (quasi-Newton) instead")
            self._fallback.check(system)
            return
        self._pair, self._note = pair, None
        attitude, panel = pair
        others = [n for n in self._order if n not in pair]
        first = [n for n in others if self._order.index(n) < self._order.index(attitude)]
        self._stepping = first + [panel, attitude] + [n for n in others if n not in first]
        if all(slave.can_rollback for slave in system.slaves.values()):
            self._fallback.check(system)      # for the steps the preview is not for

    @property
    def single_pass(self) -> bool:
        return self._pair is not None

    @property
    def note(self) -> str | None:
        if self._note or not self._iterated:
            return self._note
        counts = ", ".join(f"{n} steps whose preview's sub-step was {h!r} s"
                           for h, n in self._iterated.items())
        return f"strong coupling iterated (quasi-Newton) {counts}, not the step"

    def order(self, system: System) -> list[str]:
        return list(self._order)

    def reads(self) -> dict[str, tuple[str, ...]]:
        if self._pair is None:
            return {}
        attitude, panel = self._pair
        return {attitude: PREVIEW_OUTPUTS, panel: SOLVED_OUTPUTS}

    def advance(self, exchange: Exchange, t: float, h: float) -> tuple[Outputs, StepReport]:
        if self._pair is None:
            return self._fallback.advance(exchange, t, h)
        attitude, panel = self._pair
        preview = exchange.current[attitude]
        if preview["preview.step"] != h:      # not the step the panel would solve it with
            sub = preview["preview.step"]
            self._iterated[sub] = self._iterated.get(sub, 0) + 1
            exchange.slaves[panel].set_inputs(dict.fromkeys(RESPONSE_INPUTS, 0.0))
            return self._fallback.advance(exchange, t, h)
        outputs: Outputs = {}
        used: dict[int, Any] = {}
        for name in self._stepping:
            values = {}
            for i, target, source, variable in exchange.feeds[name]:
                if name == panel and source == attitude and variable in SIGNALS:
                    value = preview[f"preview.{variable}"]
                elif source in outputs:
                    value = outputs[source][variable]
                else:
                    value = exchange.predict(i, "linear")
                used[i] = values[target] = value
            if name == panel:
                values.update(zip(RESPONSE_INPUTS, (preview[f"preview.{r}"] for r in
                                                    _RESPONSE + TORQUES)))
            slave = exchange.slaves[name]
            slave.set_inputs(values)
            slave.do_step(t, h)
            outputs[name] = exchange.read(name)
            if name == panel:     # the attitude it solved: what the attitude must end at
                for i, target, source, variable in exchange.feeds[panel]:
                    if source == attitude and variable in SIGNALS:
                        used[i] = outputs[panel][f"solved_{variable}"]
        return outputs, exchange.compare(outputs, used, 1)


ALGORITHMS = ("jacobi", "gauss-seidel", "iterative", "strong")
# "auto" extrapolation: linear extrapolation in Jacobi destabilises the SSPS's added-mass
# coupling (θ̈ ↔ torque, gain μ ≈ 0.15 = panel / rigid rotary inertia): both connections are
# extrapolated and delayed, so the loop z² = μ (2 − 1/z)² has a root beyond −1 (9μ > 1 at
# z = −1); with zero-order hold z² = μ, |z| ≈ 0.4. Gauss-Seidel closes the loop once:
# z² + 2μz − μ = 0, stable, and linear extrapolation makes it second order.
AUTO_EXTRAPOLATION = {"jacobi": "zoh", "gauss-seidel": "linear"}


def algorithm_for(name: str, order: list[str], extrapolation: str = "auto",
                  tolerance: float = 1e-9, max_iterations: int = 30) -> Algorithm:
    """The algorithm ``name`` (one of ``ALGORITHMS``) over the slaves in ``order``, its
    extrapolation ``"auto"`` resolved (``AUTO_EXTRAPOLATION``)."""
    if name not in ALGORITHMS:
        raise ValueError(f"algorithm {name!r} not in {ALGORITHMS}")
    if extrapolation == "auto":
        extrapolation = AUTO_EXTRAPOLATION.get(name, "linear")
    if name == "jacobi":
        return Jacobi(extrapolation)
    if name == "gauss-seidel":
        return GaussSeidel(order, extrapolation)
    if name == "strong":
        return StrongCoupling(order, tolerance, max_iterations)
    return IterativeGaussSeidel(order, tolerance, max_iterations)
