"""Monolithic analyses on the components: static equilibrium with slack, natural modes."""
from components.analysis.equilibrium import Equilibrium, NoStableEquilibrium, solve_equilibrium
from components.analysis.modes import Mode, natural_modes, rayleigh_beta
from components.structure.floating_frame import FloatingFrameModel as build_model

__all__ = ["Equilibrium", "Mode", "NoStableEquilibrium", "build_model", "natural_modes",
           "rayleigh_beta", "solve_equilibrium"]
