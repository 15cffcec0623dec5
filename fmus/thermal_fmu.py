"""FMU script of the Thermal component (unique module name: pythonfmu FMUs share sys.modules)."""
from fmus.host import prepare

prepare(__file__)   # packages of the build's Python, the kernels it carries (fmus.host)

from components.thermal.model import Thermal as ThermalModel  # noqa: E402
from fmus.facade import ComponentSlave, offset_wrapper_decref  # noqa: E402

offset_wrapper_decref(globals())


class Thermal(ComponentSlave):
    """FMI 2.0 co-simulation FMU of ``components.thermal.model.Thermal``."""

    component = ThermalModel
    initial_inputs = ("orbit_rate", "orbit_radius")   # the periodic start needs the orbit
