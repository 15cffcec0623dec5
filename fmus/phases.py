"""The FMI 2.0 co-simulation state machine of one FMU instance, as our facade enforces it.

``instantiated`` → (``fmi2SetupExperiment``) → ``fmi2EnterInitializationMode`` →
``initializationMode`` → ``fmi2ExitInitializationMode`` → ``stepComplete`` ⇄ ``fmi2DoStep``
→ ``fmi2Terminate`` → ``terminated``. A ``doStep`` that fails leaves the instance in
``error``, from which ``fmi2SetFMUstate`` (back to ``stepComplete``), ``fmi2Terminate``,
``fmi2Reset`` and ``fmi2FreeInstance`` lead out. ``fmi2Reset`` creates a new Python instance
(pythonfmu), so it returns to ``instantiated`` by construction. Gets are allowed in every
state (pythonfmu's build reads start values from an instantiated slave).

``check_step`` and ``check_substeps`` are the one check of a ``fmi2DoStep``'s communication
point and step size that every FMU of ours makes before its model sees them (a step of 1e308 s asked the Structure for
2e307 sub-steps and hung the host; a NaN point passed the Environment and the Attitude).
"""
from __future__ import annotations

import math

from components.ports import MAGNITUDE_LIMIT, MAX_SUBSTEPS_PER_STEP

INSTANTIATED = "instantiated"
INITIALIZATION = "initializationMode"
STEP_COMPLETE = "stepComplete"
ERROR = "error"
TERMINATED = "terminated"

# FMI call -> the states it is allowed in
ALLOWED: dict[str, frozenset[str]] = {
    "fmi2SetupExperiment": frozenset({INSTANTIATED}),
    "fmi2EnterInitializationMode": frozenset({INSTANTIATED}),
    "fmi2ExitInitializationMode": frozenset({INITIALIZATION}),
    "fmi2DoStep": frozenset({STEP_COMPLETE}),
    "fmi2Terminate": frozenset({STEP_COMPLETE, ERROR}),
    "set parameter": frozenset({INSTANTIATED, INITIALIZATION}),
    "set input": frozenset({INSTANTIATED, INITIALIZATION, STEP_COMPLETE}),
    "fmi2SetFMUstate": frozenset({STEP_COMPLETE, ERROR, TERMINATED}),
}

_HINTS = {
    INSTANTIATED: "call fmi2EnterInitializationMode and fmi2ExitInitializationMode first",
    INITIALIZATION: "call fmi2ExitInitializationMode first",
    STEP_COMPLETE: "the instance is past initialisation: fmi2Reset it to start again",
    ERROR: "an earlier call failed: fmi2SetFMUstate to a saved state, or fmi2Reset",
    TERMINATED: "the instance was terminated: fmi2Reset it or free it",
}


class PhaseError(RuntimeError):
    """A call out of the FMI 2.0 state machine."""


def check(call: str, state: str) -> None:
    """PhaseError naming ``call``, the state and what to do, if ``call`` is not allowed."""
    if state not in ALLOWED[call]:
        raise PhaseError(f"{call} is not allowed in the state {state!r} (FMI 2.0): "
                         f"{_HINTS[state]}")


class StepError(ValueError):
    """A communication point or step size that no step of the model can take."""


def check_step(t: float, h: float, t0: float) -> None:
    """StepError naming the value and the rule, unless a step of ``h`` [s] from the
    communication point ``t`` [s] can be taken: both finite, ``t`` not before the start time
    ``t0`` [s], ``t + h`` within MAGNITUDE_LIMIT (the bound of every number of ours) and later
    than ``t`` in double precision."""
    if not math.isfinite(t) or not t0 <= t <= MAGNITUDE_LIMIT:
        raise StepError(f"currentCommunicationPoint = {t!r} s: must be finite, not before the "
                        f"start time {t0!r} s and at most {MAGNITUDE_LIMIT:g} s")
    if not (math.isfinite(h) and h > 0.0):
        raise StepError(f"communicationStepSize = {h!r} s: must be finite and > 0")
    if not t + h <= MAGNITUDE_LIMIT:
        raise StepError(f"communicationStepSize = {h!r} s from t = {t!r} s: the step must end "
                        f"by {MAGNITUDE_LIMIT:g} s")
    if not t + h > t:
        raise StepError(f"communicationStepSize = {h!r} s is below the resolution of t = "
                        f"{t!r} s in double precision: the step would not advance the time")


def check_substeps(h: float, max_substep: float | None) -> None:
    """StepError unless a step of ``h`` [s] is at most MAX_SUBSTEPS_PER_STEP sub-steps of the
    model's longest sub-step ``max_substep`` [s] (None: the model takes a step whole)."""
    if max_substep is not None and h > MAX_SUBSTEPS_PER_STEP * max_substep:
        raise StepError(f"communicationStepSize = {h!r} s is more than "
                        f"{MAX_SUBSTEPS_PER_STEP} sub-steps of max_substep = {max_substep!r} s: "
                        f"take shorter steps or set a longer max_substep")
