"""FMU script of the Attitude component (unique module name: pythonfmu FMUs share sys.modules)."""
from fmus.host import prepare

prepare(__file__)   # packages of the build's Python, the kernels it carries (fmus.host)

from components.attitude.model import Attitude as AttitudeModel
from fmus.facade import ComponentSlave, offset_wrapper_decref

offset_wrapper_decref(globals())


class Attitude(ComponentSlave):
    """FMI 2.0 co-simulation FMU of ``components.attitude.model.Attitude``."""

    component = AttitudeModel
    initial_inputs = ("orbit_rate",)   # the initial state is built at this rate
