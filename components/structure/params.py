"""Model parameters (the paper's Table 1) and the mass properties derived from them.

All values SI. ``StructureParams`` validates on construction: a non-physical value raises
ValueError naming the field and the value.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

JOINT_MODELS = ("continuous", "pinned")


@dataclass(frozen=True)
class StructureParams:
    """Panel, bus and tethers (Table 1). Lengths [m], masses [kg], moduli [Pa], α [1/K]."""

    bus_mass: float = 3.3e5
    panel_mass: float = 1.05e7
    subpanel_size: float = 100.0           # edge of one square sub-panel [m]
    nx: int = 15                           # sub-panels along x (roll), 1.5 km
    ny: int = 14                           # sub-panels along y (pitch), 1.4 km
    core_height: float = 0.1               # distance between the skins h [m]
    skin_thickness: float = 0.5e-3         # each skin t [m]
    young_modulus: float = 70e9            # skins [Pa]
    poisson_ratio: float = 0.3
    thermal_expansion: float = 2.3e-5      # skins [1/K]
    tether_diameter: float = 2.8e-3
    tether_vertical_length: float = 5.8e3  # l_v [m]
    tether_young_modulus: float = 70e9
    joints: str = "continuous"             # "continuous" (original) | "pinned" (Section 5)
    elements_per_subpanel: int = 1         # mesh refinement; tethers stay at sub-panel corners
    damping_ratio: float = 0.005           # ζ1 of the first panel-bending mode

    def __post_init__(self):
        positive = ("bus_mass", "panel_mass", "subpanel_size", "core_height", "skin_thickness",
                    "young_modulus", "tether_diameter", "tether_vertical_length",
                    "tether_young_modulus")
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name == "joints":
                if v not in JOINT_MODELS:
                    raise ValueError(f"joints = {v!r}: expected one of {JOINT_MODELS}")
                continue
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ValueError(f"{f.name} = {v!r}: expected a finite number")
            if f.name in positive and v <= 0:
                raise ValueError(f"{f.name} = {v!r}: must be > 0")
        for name in ("nx", "ny", "elements_per_subpanel"):
            v = getattr(self, name)
            if int(v) != v or v < 1:
                raise ValueError(f"{name} = {v!r}: must be an integer >= 1")
        if not 0.0 <= self.poisson_ratio < 0.5:
            raise ValueError(f"poisson_ratio = {self.poisson_ratio!r}: must be in [0, 0.5)")
        if not 0.0 <= self.damping_ratio < 1.0:
            raise ValueError(f"damping_ratio = {self.damping_ratio!r}: must be in [0, 1)")

    def with_(self, **changes) -> "StructureParams":
        return replace(self, **changes)

    # --- derived geometry and mass properties -------------------------------------------
    @property
    def size_x(self) -> float:
        """Panel edge along x (roll) [m]."""
        return self.nx * self.subpanel_size

    @property
    def size_y(self) -> float:
        """Panel edge along y (pitch) [m]."""
        return self.ny * self.subpanel_size

    @property
    def areal_density(self) -> float:
        """ρ = m_p / (Lx Ly) [kg/m²]."""
        return self.panel_mass / (self.size_x * self.size_y)

    @property
    def bending_stiffness(self) -> float:
        """Thin-skin sandwich D = E t h² / (2 (1 − ν²)) [N m]."""
        return sandwich_bending_stiffness(self.young_modulus, self.poisson_ratio,
                                          self.skin_thickness, self.core_height)

    @property
    def tether_area(self) -> float:
        """Cross-section A_t = π d² / 4 [m²]."""
        return math.pi * self.tether_diameter ** 2 / 4.0

    @property
    def total_mass(self) -> float:
        """M = m_b + m_p [kg]."""
        return self.bus_mass + self.panel_mass

    @property
    def reduced_mass(self) -> float:
        """μ_r = m_b m_p / M [kg]."""
        return self.bus_mass * self.panel_mass / self.total_mass

    def thermal_curvature(self, delta_T: float) -> float:
        """Free thermal curvature of the sandwich in w, κ_T = −α δT / h [1/m] (PHYSICS.md)."""
        return -self.thermal_expansion * delta_T / self.core_height

    @property
    def rigid_inertia(self) -> tuple[float, float, float]:
        """(Ix, Iy, Iz) of the flat, aligned system about its mass centre [kg m²].

        Ix = m_p Ly²/12 + μ_r l_v², Iy = m_p Lx²/12 + μ_r l_v², Iz = m_p (Lx² + Ly²)/12.
        """
        ipx = self.panel_mass * self.size_y ** 2 / 12.0
        ipy = self.panel_mass * self.size_x ** 2 / 12.0
        tether_arm = self.reduced_mass * self.tether_vertical_length ** 2
        return ipx + tether_arm, ipy + tether_arm, ipx + ipy


def sandwich_bending_stiffness(young_modulus: float, poisson_ratio: float,
                               skin_thickness: float, core_height: float) -> float:
    """D = E t h² / (2 (1 − ν²)) [N m] of two thin skins t apart by h (core carries no bending)."""
    return young_modulus * skin_thickness * core_height ** 2 / (2.0 * (1.0 - poisson_ratio ** 2))
