"""FMU script of the Structure component (unique module name: pythonfmu FMUs share sys.modules)."""
from components.structure.model import Structure as StructureModel
from fmus.facade import ComponentSlave, offset_wrapper_decref

offset_wrapper_decref(globals())


class Structure(ComponentSlave):
    """FMI 2.0 co-simulation FMU of ``components.structure.model.Structure``."""

    component = StructureModel
