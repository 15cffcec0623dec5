"""FMU script of the Environment component (unique module name: pythonfmu FMUs share sys.modules)."""
from fmus.host import prepare

prepare(__file__)   # packages of the build's Python, the kernels it carries (fmus.host)

from components.environment.model import Environment as EnvironmentModel
from fmus.facade import ComponentSlave, offset_wrapper_decref

offset_wrapper_decref(globals())


class Environment(ComponentSlave):
    """FMI 2.0 co-simulation FMU of ``components.environment.model.Environment``."""

    component = EnvironmentModel
