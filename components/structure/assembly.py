"""Assembly of element matrices and vectors over the mesh's index arrays (scipy.sparse)."""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from components.structure.mesh import PanelMesh


def assemble_matrix(mesh: PanelMesh, element_matrix: np.ndarray) -> sp.csr_matrix:
    """Σ_e Lᵀ K_e L for one element matrix shared by all (equal) elements; (n_dofs, n_dofs)."""
    dofs = mesh.element_dofs
    rows = np.repeat(dofs, 12, axis=1).ravel()
    cols = np.tile(dofs, (1, 12)).ravel()
    data = np.tile(element_matrix.ravel(), mesh.n_elements)
    return sp.csr_matrix((data, (rows, cols)), shape=(mesh.n_dofs, mesh.n_dofs))


def assemble_vector(mesh: PanelMesh, element_vectors: np.ndarray) -> np.ndarray:
    """Σ_e Lᵀ f_e; ``element_vectors`` is (12,) shared or (n_elem, 12) per element."""
    vals = np.broadcast_to(element_vectors, mesh.element_dofs.shape)
    return np.bincount(mesh.element_dofs.ravel(), weights=vals.ravel(), minlength=mesh.n_dofs)
