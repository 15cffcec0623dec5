"""Large meshes stay sparse from assembly to solve, and the mesh converges (issue 5).

Observed (LEO, Table 1 tethers, δT = 0), relative change e = 1 → 2 and 2 → 4:
bending1 −6.5e-3, −9.3e-4 (ratio 7.0, order ≈ 2.8); max tension −9.5e-4, −2.1e-4 (ratio 4.6,
order ≈ 2.2); the attitude frequencies move by < 2e-5. The tests ask for a ratio > 3.
"""
import math
import tracemalloc

import numpy as np
import pytest

from components.structure.equilibrium import solve_equilibrium
from components.structure.floating_frame import FloatingFrameModel
from components.structure.modes import natural_modes
from components.structure.params import StructureParams
from orchestrator.report.convergence import mesh_convergence, render_convergence

LEO_RATE = math.sqrt(3.986004418e14 / (6378.137e3 + 500e3) ** 3)


@pytest.mark.parametrize("params", [dict(elements_per_subpanel=4),
                                    dict(elements_per_subpanel=2, nx=30, ny=28)],
                         ids=["e4_15x14", "e2_30x28"])
def test_large_mesh_equilibrium_and_modes_stay_sparse(params):
    tracemalloc.start()
    try:
        model = FloatingFrameModel(StructureParams(**params), LEO_RATE)
        eq = solve_equilibrium(model)
        modes = natural_modes(model, eq, "undamped", 20)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    n = model.n_dofs
    assert n > 10_000
    assert len(modes) == 20 and all(m.frequency_Hz > 0 for m in modes)
    assert eq.taut.all() and eq.summary()["max_tension_N"] > 0
    # no dense n × n array (870 MB at n = 10,434): the numpy peak (64 MiB observed, ARPACK
    # work arrays and mode vectors) stays a small fraction of one
    assert peak < 0.12 * 8 * n * n, f"peak {peak / 2**20:.0f} MiB"
    # the shared symmetric LDLᵀ was used (not the partial-pivoting fallback) and its fill is
    # a small multiple of nnz(K) (5.6 × at n = 10k, 7.2 × at 41k; COLAMD with the dense
    # attitude rows: 11.6 ×, 24.6 ×)
    stiffness = model.stiffness(eq.taut)
    lu = stiffness._symmetric_lu
    assert lu is not None
    fill = lu.L.nnz + lu.U.nnz
    assert fill < 8.0 * stiffness.sparse.nnz, (fill, stiffness.sparse.nnz)
    assert fill < 250 * n


def test_mesh_convergence_e_1_2_4():
    rows = mesh_convergence((1, 2, 4))
    assert [r["e"] for r in rows] == [1, 2, 4]
    for key in ("bending1", "max_tension_N"):
        v = np.array([r[key] for r in rows])
        d1, d2 = abs(v[1] - v[0]), abs(v[2] - v[1])
        assert d2 < d1 / 3.0, (key, v)          # observed ratio 7.0 (bending1), 4.6 (tension)
        assert d2 / abs(v[2]) < 2e-3, (key, v)  # e = 4 within 0.2 % of e = 2
    for key in ("yaw", "pitch", "roll", "bending2"):
        assert all(r[key] is not None for r in rows)
        assert abs(rows[2][key] / rows[0][key] - 1.0) < 2e-2
    table = render_convergence(rows)
    assert table[0].startswith("| e | DOFs | yaw [Hz]") and len(table) == 2 + 3 + 5 + 2


@pytest.mark.parametrize("params, bound", [
    (dict(), 3 * 17), (dict(joints="pinned"), 9 * 16),
    (dict(elements_per_subpanel=2, joints="pinned"), 9 * 31)],
    ids=["continuous", "pinned", "pinned_e2"])
def test_time_step_band_is_a_node_row_wide(params, bound):
    """The time step factors a band: its half-bandwidth is about the DOFs of one row of nodes
    (3 per node continuous; a pinned node holds the shared w and the corner rotations of up
    to four sub-panels, 9 DOFs), whatever the DOF numbering (the pinned model numbers its
    shared w's first: by that numbering alone the band would be 1,696 wide at 1,920 DOFs)."""
    from components.structure.dynamics import PanelDynamics

    model = FloatingFrameModel(StructureParams(**params), LEO_RATE)
    dynamics = PanelDynamics(model, 0.01)
    mesh = model.mesh
    for element, (i, j) in zip(mesh.element_dofs, mesh.element_origin):
        nodes = mesh.dof_node[element]
        assert np.allclose(mesh.x_nodes[nodes[:, 0]].min(), i) and \
            np.allclose(mesh.y_nodes[nodes[:, 1]].min(), j), "each DOF sits at its node"
    width = dynamics.step_data(5.0).rows.shape[1] - 1
    assert width <= bound, f"half-bandwidth {width} > {bound}"


def test_the_dense_inertia_fallback_is_refused_beyond_its_size(monkeypatch):
    """Without a stable symmetric LDLᵀ the inertia fell back to a dense eigendecomposition of
    any size (panel.nx = 10000: 1.5 TiB, a MemoryError after a minute): beyond
    ``DENSE_INERTIA_MAX`` it is a RuntimeError saying why, before anything is allocated."""
    import scipy.sparse as sp

    from components import linalg

    monkeypatch.setattr(linalg, "DENSE_INERTIA_MAX", 50)
    singular = linalg.RankOneUpdated(sp.csr_matrix((60, 60)), 0.0, np.zeros(60))
    with pytest.raises(RuntimeError, match="60-DOF matrix has no stable symmetric LDLᵀ"):
        singular.negative_eigenvalue_count()
    small = linalg.RankOneUpdated(sp.csr_matrix((40, 40)), 0.0, np.zeros(40))
    assert small.negative_eigenvalue_count() == 0, "within the size: the dense route"
