"""Tethers: massless, tension-only springs from each sub-panel corner to the bus.

The bus sits l_v above the panel plane (on the −z side). With the panel flat and unloaded the
tether at (x, y) has its natural length l = √(x² + y² + l_v²). A displacement w (positive
toward the bus) shortens the node–bus distance by w l_v / l to first order, so the elongation
is −w l_v / l: the tether is taut iff w < 0, and its vertical stiffness is k = E A l_v² / l³.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from components.kernel_cache import kernel
from components.structure.params import StructureParams


@kernel
def is_taut(w):
    """Taut iff the elongation −w l_v / l is positive, i.e. w < 0 [m] (compiled: the time
    step resolves the taut set with it)."""
    return w < 0.0


@kernel
def vertical_force(w, stiffness):
    """Vertical pull k (−w) toward the bus [N] of tethers of vertical stiffness k [N/m];
    zero when slack."""
    return np.where(is_taut(w), -stiffness * w, 0.0)


@kernel
def tether_tension(w, stiffness, natural_length, vertical_length: float):
    """Tension along the tether, k (−w) l / l_v = E A elongation / l [N]; zero when slack."""
    return vertical_force(w, stiffness) * natural_length / vertical_length


@dataclass(frozen=True)
class TetherSet:
    """The (nx + 1) × (ny + 1) tethers; arrays indexed [i, j], i along x, j along y."""

    natural_length: np.ndarray   # l_ij [m]
    stiffness: np.ndarray        # vertical k_ij = E A l_v² / l_ij³ [N/m]
    vertical_length: float       # l_v [m]

    def elongation(self, w: np.ndarray) -> np.ndarray:
        """−w l_v / l [m] (negative when the node is closer to the bus than l)."""
        return -w * self.vertical_length / self.natural_length

    def is_taut(self, w: np.ndarray) -> np.ndarray:
        """Taut iff the elongation is positive, i.e. w < 0."""
        return is_taut(np.asarray(w))

    def vertical_force(self, w: np.ndarray) -> np.ndarray:
        """Vertical pull k (−w) toward the bus [N]; zero when slack."""
        return vertical_force(np.asarray(w, dtype=float), self.stiffness)

    def tether_tension(self, w: np.ndarray) -> np.ndarray:
        """Tension along the tether, k (−w) l / l_v = E A elongation / l [N]; zero when slack."""
        return tether_tension(np.asarray(w, dtype=float), self.stiffness, self.natural_length,
                              self.vertical_length)


def build_tethers(params: StructureParams, x: np.ndarray, y: np.ndarray) -> TetherSet:
    """Tethers at the node coordinates ``x`` (nx + 1,) and ``y`` (ny + 1,) [m]."""
    lv = params.tether_vertical_length
    length = np.sqrt(x[:, None] ** 2 + y[None, :] ** 2 + lv ** 2)
    k = params.tether_young_modulus * params.tether_area * lv ** 2 / length ** 3
    return TetherSet(length, k, lv)
