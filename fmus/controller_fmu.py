"""FMU script of the AttitudeController component (unique module name: pythonfmu FMUs share
sys.modules)."""
from fmus.host import prepare

prepare(__file__)   # packages of the build's Python, the cached components (fmus.host)

from components.controller.model import AttitudeController as AttitudeControllerModel  # noqa: E402
from fmus.facade import ComponentSlave, offset_wrapper_decref  # noqa: E402

offset_wrapper_decref(globals())


class AttitudeController(ComponentSlave):
    """FMI 2.0 co-simulation FMU of ``components.controller.model.AttitudeController``."""

    component = AttitudeControllerModel
