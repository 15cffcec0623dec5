"""What every figure shares: the resolution, the PNG written whole, the rule for a swept key's
logarithmic axis. Light on purpose (numpy, matplotlib's Figure): the figure worker
(``figure_worker``) imports the dynamics figures through it without the scenario schema and
the components behind ``figures``."""
from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from orchestrator.safety import atomic

DPI = 120


def log_spaced(values) -> bool:
    """Whether a swept key's values are drawn on a logarithmic axis: all positive, spanning at
    least a decade, and spaced more evenly in log than in value (diameters 1e-4…1e-2 m,
    conductances 2…200 W/(m² K); not Fig. 17's even amplitudes 0.1…1)."""
    x = np.unique(np.asarray(values, dtype=float))
    if x.size == 0 or x[0] <= 0 or x[-1] < 10 * x[0]:
        return False

    def spread(steps):                          # coefficient of variation of the steps
        return np.std(steps) / np.mean(steps)
    return x.size < 3 or bool(spread(np.diff(np.log(x))) < spread(np.diff(x)))


def save(fig: Figure, path: Path, tight: bool = True) -> None:
    """``fig`` as the PNG ``path``, written whole (``orchestrator.safety.atomic``); ``tight``:
    cropped to what is drawn, which draws the figure twice (once to measure it)."""
    bbox = {"bbox_inches": "tight"} if tight else {}
    atomic.write_with(path, lambda f: fig.savefig(f, format="png", dpi=DPI, **bbox))
