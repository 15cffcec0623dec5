"""FMU script of the toy constant torque source (unique module name)."""
from fmus.host import prepare

prepare(__file__)   # packages of the build's Python, the kernels it carries (fmus.host)

from fmus.facade import ComponentSlave, offset_wrapper_decref  # noqa: E402
from torque_source import ConstantTorque as ConstantTorqueModel  # noqa: E402

offset_wrapper_decref(globals())


class ConstantTorque(ComponentSlave):
    """FMI 2.0 co-simulation FMU of the toy ``ConstantTorque``."""

    component = ConstantTorqueModel
