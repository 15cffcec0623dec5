"""FMU script of the toy growth source (unique module name)."""
from fmus.host import prepare

prepare(__file__)   # packages of the build's Python, the cached components (fmus.host)

from fmus.facade import ComponentSlave, offset_wrapper_decref  # noqa: E402
from growth_source import GrowthSource as GrowthSourceModel  # noqa: E402

offset_wrapper_decref(globals())


class GrowthSource(ComponentSlave):
    """FMI 2.0 co-simulation FMU of the toy ``GrowthSource``."""

    component = GrowthSourceModel
