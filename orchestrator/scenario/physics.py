"""The one mapping of a scenario's values onto the physics inputs: the Structure's parameters
(Table 1 and the mesh), the circular orbit and the δT of the statics.

``STRUCTURE_KEYS`` names the dotted key of every ``StructureParams`` field; the registry makes
the Structure's scenario keys from it (with the ports' units and ranges), and
``physics_inputs`` reads the values back through it, so a key and its field are paired once.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

from components.orbit import CircularOrbit
from components.ports import shown
from components.structure.params import StructureParams
from orchestrator.safety import caps
from orchestrator.safety.errors import BadInput

# {dotted scenario key: StructureParams field}: [panel], [bus], [tethers]
STRUCTURE_KEYS = {
    "panel.joints": "joints", "panel.elements_per_subpanel": "elements_per_subpanel",
    "panel.nx": "nx", "panel.ny": "ny", "panel.subpanel_size": "subpanel_size",
    "panel.mass": "panel_mass", "panel.core_height": "core_height",
    "panel.skin_thickness": "skin_thickness", "panel.young_modulus": "young_modulus",
    "panel.poisson_ratio": "poisson_ratio", "panel.thermal_expansion": "thermal_expansion",
    "panel.damping_ratio": "damping_ratio", "bus.mass": "bus_mass",
    "tethers.diameter": "tether_diameter", "tethers.young_modulus": "tether_young_modulus",
    "tethers.vertical_length": "tether_vertical_length"}


@dataclass(frozen=True)
class PhysicsInputs:
    """What the analysis needs: structure parameters, the orbit and δT [K]."""

    params: StructureParams
    orbit: CircularOrbit
    delta_T: float


def physics_inputs(values: Mapping[str, Any], path: Path, dynamic: bool) -> PhysicsInputs:
    """``StructureParams``, the orbit (``orbit.radius`` or ``orbit.altitude``) and δT [K]
    (``delta_T.value``) of validated ``values``; the Structure's memory is
    estimated from its mesh before anything is assembled (``caps.structure_complaint``,
    ``dynamic``: for a time integration). BadInput naming the key otherwise."""
    fields = {field: key for key, field in STRUCTURE_KEYS.items()}
    try:
        params = StructureParams(**{field: values[key] for key, field in STRUCTURE_KEYS.items()
                                    if key in values})
    except ValueError as exc:
        field, _, rest = str(exc).partition(" ")
        raise BadInput(f"{path}: {fields.get(field, field)} {rest}") from None
    complaint = caps.structure_complaint(params, dynamic)
    if complaint:
        raise BadInput(f"{path}: panel.nx = {params.nx}, panel.ny = {params.ny}, "
                       f"panel.elements_per_subpanel = {params.elements_per_subpanel}: "
                       f"{complaint}")
    key = "orbit.radius" if "orbit.radius" in values else "orbit.altitude"
    try:
        orbit = (CircularOrbit(radius=values[key]) if key == "orbit.radius"
                 else CircularOrbit.from_altitude(values[key]))
    except ValueError as exc:
        raise BadInput(f"{path}: {key} = {shown(values[key])}: {exc}") from None
    return PhysicsInputs(params, orbit, values["delta_T.value"])
