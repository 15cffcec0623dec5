"""FMU script of the AttitudeQuaternion variant (unique module name: pythonfmu FMUs share
sys.modules). Its model identifier is ``AttitudeQuaternion``; a system instantiates it under
its own slave name (``Attitude``), so it replaces the default Attitude FMU port for port."""
from fmus.host import prepare

prepare(__file__)   # packages of the build's Python, the kernels it carries (fmus.host)

from components.attitude.quaternion import AttitudeQuaternion as AttitudeQuaternionModel
from fmus.facade import ComponentSlave, offset_wrapper_decref

offset_wrapper_decref(globals())


class AttitudeQuaternion(ComponentSlave):
    """FMI 2.0 co-simulation FMU of ``components.attitude.quaternion.AttitudeQuaternion``."""

    component = AttitudeQuaternionModel
    initial_inputs = ("orbit_rate",)   # the initial state is built at this rate
