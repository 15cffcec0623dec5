"""Thermal parameters of the panel per unit area, validated, with their defaults; ``PARAMETERS``
gives each its unit, description and range once (the ports, the FMU and the scenario keys).

Defaults (docs/thermal.md gives each source and the arithmetic): the top face carries GaAs
solar cells, the bottom face is polished aluminium (optical properties from Fortescue, Swinerd &
Stark 2011, Table 11.3); 0.5 mm aluminium skins, a 0.1 m core of 16 kg/m³ 5052 aluminium
honeycomb and 0.70 kg/m² of cells, cover glass and adhesive make the panel's 5.0 kg/m²; the
core conducts through its cell walls, k = (ρ_core / ρ_Al) k_Al.
"""
from __future__ import annotations

from dataclasses import dataclass

from components.ports import NONNEGATIVE, POSITIVE, Parameter, Range, check_fields

from components.sun import SOLAR_IRRADIANCE

STEFAN_BOLTZMANN = 5.670374419e-8      # σ [W/(m² K⁴)] (exact in the 2019 SI)

_ALUMINIUM_SPECIFIC_HEAT = 900.0       # [J/(kg K)], 5052 and 6061 near 300 K
_CELL_SPECIFIC_HEAT = 710.0            # [J/(kg K)], silicon 712, fused-silica cover glass ~740
_SKIN_AREAL_MASS = 0.5e-3 * 2700.0     # 0.5 mm of aluminium [kg/m²]
_CELL_AREAL_MASS = 0.70                # cells, cover glass, adhesive [kg/m²]
_CORE_AREAL_MASS = 0.1 * 16.0          # 0.1 m of 16 kg/m³ honeycomb [kg/m²]
_CORE_CONDUCTIVITY = 16.0 / 2680.0 * 138.0   # wall fraction × k of 5052 [W/(m K)]

_UNIT = Range(0.0, 1.0)
# No real surface emits below ~0.02 (polished gold or silver); below 1e-3 the radiative
# equilibrium (q / εσ)^¼ overflowed and the steady state divided by zero.
_EMISSIVITY = Range(1e-3, 1.0)
# G = k / L of the core: 2370 W/(m² K) for 0.1 m of solid aluminium; at 1e6 the skins differ by
# ~1 mK under the full Sun (δT ≈ q / G). Beyond, G h / C swamps the skins' capacities in the
# tridiagonal solve (1e30 ended in a division by zero): an isothermal panel is δT = 0.
_CONDUCTANCE = Range(0.0, 1e6, low_open=True)
# Core slices: 4–8 converge δT to 0.01 K (docs/thermal.md §2); 100 are 1 mm slices of the
# 0.1 m core, finer than a honeycomb cell, and each slice is a node of every sub-step (5 µs).
_CORE_LAYERS = Range(0.0, 100.0)


PARAMETERS = {
    "top_absorptance": Parameter("1", "Solar absorptance of the top face (faces the bus, -z_B)",
                                 _UNIT),
    "top_emissivity": Parameter("1", "Infrared hemispherical emissivity of the top face",
                                _EMISSIVITY),
    "bottom_absorptance": Parameter("1", "Solar absorptance of the bottom face (faces nadir, "
                                    "+z_B)", _UNIT),
    "bottom_emissivity": Parameter("1", "Infrared hemispherical emissivity of the bottom face",
                                   _EMISSIVITY),
    "top_heat_capacity": Parameter("J/(m2 K)", "Heat capacity of the top skin and the cells",
                                   POSITIVE),
    "bottom_heat_capacity": Parameter("J/(m2 K)", "Heat capacity of the bottom skin", POSITIVE),
    "core_heat_capacity": Parameter("J/(m2 K)", "Heat capacity of the core", POSITIVE),
    "core_conductance": Parameter("W/(m2 K)", "Through-thickness conductance of the core, skin "
                                  "to skin", _CONDUCTANCE),
    "core_layers": Parameter("1", "Core slices between the skin nodes (0: core capacity split "
                             "between the skins)", _CORE_LAYERS),
    "solar_irradiance": Parameter("W/m2", "Solar irradiance S at the orbit", POSITIVE),
    "earth_infrared_flux": Parameter("W/m2", "Earth's outgoing infrared flux at its surface "
                                     "radius", NONNEGATIVE),
    "earth_albedo": Parameter("1", "Earth's mean albedo", _UNIT),
}


@dataclass(frozen=True)
class ThermalParams:
    """Optical, thermal and environmental parameters of a unit area of the panel.

    Absorptances are solar (0.2–3 µm), emissivities hemispherical infrared; a grey face
    absorbs the Earth's infrared with its emissivity. Heat capacities [J/(m² K)], the core's
    through-thickness conductance [W/(m² K)], fluxes [W/m²].
    """

    top_absorptance: float = 0.88      # GaAs cells (faces the bus, −z_B)
    top_emissivity: float = 0.80
    bottom_absorptance: float = 0.24   # polished aluminium (faces nadir, +z_B)
    bottom_emissivity: float = 0.08
    top_heat_capacity: float = (_SKIN_AREAL_MASS * _ALUMINIUM_SPECIFIC_HEAT
                                + _CELL_AREAL_MASS * _CELL_SPECIFIC_HEAT)
    bottom_heat_capacity: float = _SKIN_AREAL_MASS * _ALUMINIUM_SPECIFIC_HEAT
    core_heat_capacity: float = _CORE_AREAL_MASS * _ALUMINIUM_SPECIFIC_HEAT
    core_conductance: float = _CORE_CONDUCTIVITY / 0.1
    core_layers: int = 2
    solar_irradiance: float = SOLAR_IRRADIANCE
    earth_infrared_flux: float = 238.5
    earth_albedo: float = 0.30

    def __post_init__(self):
        check_fields(self, PARAMETERS)

    @property
    def heat_capacity(self) -> float:
        """Total C = C_top + C_core + C_bottom [J/(m² K)]."""
        return self.top_heat_capacity + self.core_heat_capacity + self.bottom_heat_capacity
