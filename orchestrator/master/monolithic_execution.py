"""The monolithic solve as a run: the components coupled directly (``components.coupled``),
recorded by the same observers and giving the same ``RunResult`` as the master.

The time loop runs compiled in chunks of ``CHUNK`` steps; Ctrl-C and the progress bar act
between chunks, and a failure keeps the steps before it.
"""
from __future__ import annotations

import time
from typing import Callable

import numpy as np

from components.coupled.monolithic import MonolithicSolver
from orchestrator.master.execution import RunResult, step_count
from orchestrator.safety.interrupts import at_once, ctrl_c, deferred_interrupt
from orchestrator.master.observers import Observer, ObserverPlan
from orchestrator.master.slaves import SlaveError
from orchestrator.master.system import System

CHUNK = 64      # monolithic steps per compiled call


def run_monolithic(system: System, components: Callable[[], dict], step: float, t_end: float,
                   observers: list[Observer],
                   on_step: Callable[[int, int, float], None] | None = None) -> RunResult:
    """Run the components ``components()`` constructs ({name: component}, the system's slaves'
    names) from 0 to ``t_end`` [s] in steps of ``step`` [s], coupled by the ``system``'s
    connections.

    ``system`` gives the observers their ports (in-process slaves: ports only). A component's
    failure — on construction too — ends the run with an ``error`` naming the monolithic
    solve; Ctrl-C with ``complete`` False.
    """
    n = step_count(0.0, t_end, step)
    system.check()
    plan = ObserverPlan(observers, system)
    started, steps, error, complete = time.perf_counter(), 0, None, False
    times: list[float] = []

    def observe(k: int, outputs: dict) -> None:
        times.append(k * step)
        plan.observe(plan.due(k), k * step, outputs)

    try:
        with deferred_interrupt() as interrupt:
            with at_once():                    # no step to keep whole: stop at once
                solver = MonolithicSolver(components(),
                                          [(c.source, c.target) for c in system.connections])
                solver.initialize(0.0)
            observe(0, solver.outputs(plan.wanted(plan.due(0))))
            while steps < n and not interrupt["set"]:
                try:
                    solver.advance(steps, step, min(CHUNK, n - steps))
                finally:                       # the steps done before a failure count
                    for j in range(solver.recorded):
                        k = steps + j + 1
                        observe(k, solver.recorded_outputs(j, plan.wanted(plan.due(k))))
                    steps += solver.recorded
                if on_step:
                    on_step(steps, n, steps * step)
            complete = not interrupt["set"]
    except KeyboardInterrupt:
        pass
    except SystemError as exc:                 # a second Ctrl-C inside a compiled kernel
        if not ctrl_c(exc):
            raise
    except (ValueError, RuntimeError) as exc:
        error = SlaveError("monolithic", steps * step, str(exc))
    return RunResult(
        times=np.array(times), records=plan.records(len(times)), complete=complete, steps=steps,
        residuals=np.zeros(steps), iterations=np.ones(steps, int),
        interface_defects=np.zeros((steps, 0)), interface_scale=np.zeros(0), error=error,
        wall_time_s=time.perf_counter() - started)
