"""The strongly coupled scheme (docs/strong_coupling.md): Gauss-Seidel in one pass a step,
the panel–attitude loop closed inside the panel's step with the attitude's preview of the step
and its answer to the torque; ``interface_pair`` finds the pair in a system, and the system
without one runs as iterative Gauss-Seidel (``algorithms.IterativeGaussSeidel``)."""
from __future__ import annotations

from typing import Any

from orchestrator.master.algorithms import Algorithm, IterativeGaussSeidel
from orchestrator.master.exchange import Exchange, Outputs, StepReport
from orchestrator.master.system import System, SystemStructureError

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
