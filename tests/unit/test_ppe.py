"""The assembled PPE as linear algebra: symmetry, definiteness, consistency, solver agreement."""
import numpy as np
import pytest
import scipy.sparse as sp

from cases.hydrostatic import Hydrostatic
from tests.helpers import make_sim
from tisph.ppe import PressureSolver

pytestmark = pytest.mark.unit


@pytest.fixture(scope="module")
def resting_tank(tmp_path_factory):
    """One projection of the d0 = 0.02 tank started from rest (v* = g dt), alpha = 0."""
    sim = make_sim(Hydrostatic, str(tmp_path_factory.mktemp("ppe")), d0=0.02, alpha=0.0)
    sch = sim.scheme
    sch.prepare()
    sch.predictor.predict(sim.ps.n)
    nrows, nnz = sch.ppe.assemble()
    indptr, indices, data, b, x0 = (a.copy() for a in sch.csr(nrows))
    A = sp.csr_matrix((data, indices, indptr), shape=(nrows, nrows))
    cols = sim.ps.to_numpy()
    n = sim.ps.n
    fluid = cols["kind"][:n] == 0
    return dict(sim=sim, A=A, b=b, x0=x0, cols={k: v[:n] for k, v in cols.items()}, fluid=fluid,
                nrows=nrows)


def _row_particles(tank):
    """Particle index of each PPE row (rows follow particle order over fluid particles)."""
    return np.nonzero(tank["fluid"])[0]


def _row_kinds(tank):
    """For each row: has a wall neighbour? has a surface neighbour? is a surface row?"""
    sim = tank["sim"]
    nb = sim.grid.neighbor_lists()
    kind = tank["cols"]["kind"]
    surf = tank["cols"]["surface"]
    rows = _row_particles(tank)
    wall_nb = np.array([np.any(kind[nb[i]] == 1) for i in rows])
    surf_nb = np.array([np.any((kind[nb[i]] == 0) & (surf[nb[i]] == 1)) for i in rows])
    return wall_nb, surf_nb, surf[rows] == 1


def test_columns_sorted_and_diagonal_present(resting_tank):
    A = resting_tank["A"]
    assert A.has_sorted_indices
    assert np.all(A.diagonal() > 0)


def test_level0_matrix_is_symmetric_positive_definite(resting_tank):
    A = resting_tank["A"]
    asym = abs(A - A.T).max()
    assert asym <= 1e-12 * abs(A).max()
    eig = np.linalg.eigvalsh(A.toarray())
    assert eig.min() > 0


def test_interior_rows_sum_to_zero(resting_tank):
    A = resting_tank["A"]
    wall_nb, surf_nb, surf = _row_kinds(resting_tank)
    interior = ~wall_nb & ~surf_nb & ~surf
    assert interior.sum() >= 27
    sums = np.asarray(A.sum(axis=1)).ravel()[interior]
    assert np.max(np.abs(sums)) < 1e-12 * A.diagonal()[interior].max()


def test_laplacian_of_z_squared_is_two(resting_tank):
    A = resting_tank["A"]
    wall_nb, surf_nb, surf = _row_kinds(resting_tank)
    interior = ~wall_nb & ~surf_nb & ~surf
    z = resting_tank["cols"]["x"][_row_particles(resting_tank), 2]
    lap = -(A @ (z ** 2))        # rows were multiplied by -1
    assert np.all(np.abs(lap[interior] - 2.0) < 0.05 * 2.0), lap[interior]


def test_projection_from_rest_gives_hydrostatic_column_row_by_row(resting_tank):
    """METHOD.md step 7 consistency check: one projection of a resting tank (alpha = 0).

    The wall closure is exact for a linear field, so the wall rows (bottom layer, side layers) must carry
    the same error as rows far from any wall: the wall is counted once, not zero times or twice. The only
    inconsistency left is the one-sided stencil of the rows within 2h of the free surface (their missing
    air neighbours), an O(d0) offset of the whole column: bounded by 1 % of rho0 g H at d0 = 0.02.
    """
    A, b = resting_tank["A"], resting_tank["b"]
    p = sp.linalg.spsolve(A.tocsc(), b)
    sim = resting_tank["sim"]
    prm = sim.params
    x = resting_tank["cols"]["x"][_row_particles(resting_tank)]
    z = x[:, 2]
    pth = prm.rho0 * prm.g * (prm.H - z)
    err = p - pth
    scale = prm.rho0 * prm.g * prm.H
    assert np.max(np.abs(err)) < 0.01 * scale
    surf = resting_tank["cols"]["surface"][_row_particles(resting_tank)] == 1
    assert np.max(np.abs(err[surf])) < 1e-3 * scale        # Dirichlet value at the particle depth
    deep = z < prm.H - 2 * sim.cfg.support
    bottom = z < prm.d0
    near_side = (x[:, 0] < prm.d0) & deep
    middle = deep & ~bottom & (np.abs(x[:, 0] - prm.L / 2) < prm.d0) & (np.abs(x[:, 1] - prm.W / 2) < prm.d0)
    ref = np.mean(err[middle])
    assert np.max(np.abs(err[bottom] - ref)) < 1e-3 * scale
    assert np.max(np.abs(err[near_side] - ref)) < 1e-3 * scale


def test_cg_matches_lu(resting_tank):
    A, b = resting_tank["A"], resting_tank["b"]
    cg = PressureSolver("cg", "jacobi", rtol=1e-13, prefix="cgtest_")
    lu = PressureSolver("preonly", "lu", prefix="lutest_")
    sols = []
    for s in (cg, lu):
        x = np.zeros_like(b)
        r = s.solve(A.indptr, A.indices, A.data, b.copy(), x)
        assert r.converged, r.reason_name
        sols.append(x)
    assert np.linalg.norm(sols[0] - sols[1]) <= 1e-8 * np.linalg.norm(sols[1])


def test_nonconverged_solve_is_reported(resting_tank):
    A, b = resting_tank["A"], resting_tank["b"]
    s = PressureSolver("cg", "none", rtol=1e-14, max_it=2, prefix="fail_")
    x = np.zeros_like(b)
    r = s.solve(A.indptr, A.indices, A.data, b.copy(), x)
    assert not r.converged
    assert r.reason_name.startswith("DIVERGED")


@pytest.mark.parametrize("level", [1, 2])
def test_levels_1_2_are_non_symmetric_and_consistent(tmp_path, level):
    sim = make_sim(Hydrostatic, str(tmp_path / f"l{level}"), d0=0.02, alpha=0.0, sgfgp_level=level)
    assert sim.solver.ksp_type == "bcgs"                 # non-symmetric default
    sch = sim.scheme
    sch.prepare()
    sch.predictor.predict(sim.ps.n)
    nrows, nnz = sch.ppe.assemble()
    A = sp.coo_matrix((sch.ppe.data[:nnz], (sch.ppe.coo_i[:nnz], sch.ppe.indices[:nnz])), shape=(nrows, nrows)).tocsr()
    A.sum_duplicates()
    asym = abs(A - A.T).max() / abs(A).max()
    assert asym > 1e-3
    cols = sim.ps.to_numpy()
    # where the wall neighbours' pressures come from: level 2 (Shepard) takes the fluid in the marker's own
    # support, so a row reaches beyond the particle's support; level 1 takes the fluid in the supports shared
    # by the marker and the particle (3.14), so a row stays within the particle's support
    n = sim.ps.n
    fluid = cols["kind"][:n] == 0
    x_row = np.full((nrows, 3), np.nan)
    x_row[sim.ps.row.to_numpy()[:n][fluid]] = cols["x"][:n][fluid]
    C = A.tocoo()
    nz = C.data != 0.0
    reach = np.linalg.norm(x_row[C.row[nz]] - x_row[C.col[nz]], axis=1)
    support = 2.0 * sim.params.h_factor * sim.params.d0
    assert np.isfinite(reach).all()
    if level == 2:
        assert reach.max() > 1.2 * support
    else:
        assert reach.max() < support
    p = sp.linalg.spsolve(A.tocsc(), sch.ppe.b[:nrows].copy())
    z = cols["x"][: sim.ps.n][cols["kind"][: sim.ps.n] == 0][:, 2]
    prm = sim.params
    err = p - prm.rho0 * prm.g * (prm.H - z)
    assert np.max(np.abs(err)) < 0.01 * prm.rho0 * prm.g * prm.H


def test_solver_follows_a_change_in_the_number_of_unknowns():
    """Particles leaving (or entering) the domain change the PPE size between steps."""
    s = PressureSolver()
    for n in (6, 5, 7):
        indptr = np.arange(n + 1, dtype=np.int32)
        x = np.zeros(n)
        r = s.solve(indptr, np.arange(n, dtype=np.int32), np.full(n, 2.0), np.ones(n), x, symmetric=True)
        assert r.converged and np.allclose(x, 0.5)


def test_blas_libraries_run_on_one_thread():
    """PETSc's vector operations go to OpenBLAS, whose pthread build splits long vectors over every core and
    spins between calls; init_petsc (conftest) limits every loaded BLAS to TISPH_BLAS_THREADS = 1 thread.
    Measured on the dam break at d0 = 0.01 beside another run: solve 35.5 s against 66.6 s (README)."""
    import os

    from threadpoolctl import threadpool_info
    if os.environ.get("TISPH_BLAS_THREADS", "1") != "1":
        pytest.skip("TISPH_BLAS_THREADS is set")
    blas = [i for i in threadpool_info() if i["user_api"] == "blas"]
    assert blas, "no BLAS library loaded"
    assert all(i["num_threads"] == 1 for i in blas), blas
