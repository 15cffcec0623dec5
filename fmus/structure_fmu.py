"""FMU script of the Structure component (unique module name: pythonfmu FMUs share sys.modules)."""
from fmus.host import prepare

prepare(__file__)   # packages of the build's Python, the kernels it carries (fmus.host)

from components.structure.dynamics import PanelState
from components.structure.model import Structure as StructureModel
from fmus.facade import ComponentSlave, offset_wrapper_decref

offset_wrapper_decref(globals())


class Structure(ComponentSlave):
    """FMI 2.0 co-simulation FMU of ``components.structure.model.Structure``."""

    component = StructureModel
    initial_inputs = ("orbit_rate",)   # the initial state is built at this rate
    state_records = (PanelState,)
