"""Panel FEM, tethers and the floating-frame terms of the paper's Eq. (2)."""
