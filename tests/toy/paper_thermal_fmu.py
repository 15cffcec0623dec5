"""FMU script of the toy paper-profile thermal model (unique module name)."""
from fmus.host import prepare

prepare(__file__)   # packages of the build's Python, the kernels it carries (fmus.host)

from fmus.facade import ComponentSlave, offset_wrapper_decref  # noqa: E402
from paper_thermal import PaperThermal as PaperThermalModel  # noqa: E402

offset_wrapper_decref(globals())


class PaperThermal(ComponentSlave):
    """FMI 2.0 co-simulation FMU of the toy ``PaperThermal``."""

    component = PaperThermalModel
