"""The toy component of known growth (tests/toy/growth_source: an oscillator, a saddle, a
constant) registered in this process, for the ensemble and step-convergence tests."""
from __future__ import annotations

import contextlib
import sys
from pathlib import Path

from orchestrator.scenario import registry

TOY = Path(__file__).resolve().parents[1] / "toy"


@contextlib.contextmanager
def growth_toy():
    """The toy registered inside the block; yields its ensemble scenario file."""
    sys.path.insert(0, str(TOY))
    from growth_entry import ENTRY

    registry.register(ENTRY)
    try:
        yield TOY / "growth_ensemble.toml"
    finally:
        registry.unregister(ENTRY.name)
        sys.path.remove(str(TOY))
