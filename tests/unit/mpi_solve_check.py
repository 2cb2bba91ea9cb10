"""Run under ``mpirun -n R`` by tests/unit/test_ranks.py: rank 0 solves two systems through PressureSolver
(the CSR path, symmetric, and the COO path with duplicates, non-symmetric) with the other ranks serving, and
prints one JSON line with the errors against scipy's direct solve."""
import json
import sys

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from tisph.ppe.ranks import launched_rank, root_link, serve

if launched_rank():
    sys.exit(serve([]))
link = root_link()
from tisph.ppe import init_petsc  # noqa: E402

init_petsc([])
from tisph.ppe.pressure_solver import PressureSolver  # noqa: E402

# a 3D Poisson matrix with Dirichlet rows: symmetric positive definite, its rows in slabs like the PPE's
m = 14
one = sp.diags([-1.0, 2.0, -1.0], [-1, 0, 1], shape=(m, m))
eye = sp.identity(m)
A = (sp.kron(sp.kron(one, eye), eye) + sp.kron(sp.kron(eye, one), eye) + sp.kron(sp.kron(eye, eye), one)).tocsr()
A.sort_indices()
n = A.shape[0]
rng = np.random.default_rng(3)
b = rng.standard_normal(n)
exact = spla.spsolve(A.tocsc(), b)
out = {}
s = PressureSolver(rtol=1e-10)
x = np.zeros(n)
r = s.solve(A.indptr, A.indices, A.data, b, x, symmetric=True)
out["csr"] = dict(err=float(np.abs(x - exact).max() / np.abs(exact).max()), its=r.iterations, ok=r.converged)
# the solver survives a change of the number of unknowns (particles created / removed)
A2 = A[: n - 37, : n - 37].tocsr()
x2 = np.zeros(n - 37)
r2 = s.solve(A2.indptr, A2.indices, A2.data, b[: n - 37], x2, symmetric=True)
e2 = spla.spsolve(A2.tocsc(), b[: n - 37])
out["resized"] = dict(err=float(np.abs(x2 - e2).max() / np.abs(e2).max()), ok=r2.converged)
# non-symmetric, as COO triplets with duplicates (the SGFGP level 1/2 path)
N = (A + sp.diags(np.full(n - 1, 0.3), 1, shape=(n, n))).tocoo()
I = np.concatenate([N.row, N.row[:50]])
J = np.concatenate([N.col, N.col[:50]])
V = np.concatenate([N.data - np.where(np.arange(N.nnz) < 50, 0.5 * N.data, 0.0), 0.5 * N.data[:50]])
u = PressureSolver(ksp_type="bcgs", pc_type="ilu", rtol=1e-10)
y = np.zeros(n)
ru = u.solve_coo(I, J, V, b, y)
ey = spla.spsolve(N.tocsc(), b)
out["coo"] = dict(err=float(np.abs(y - ey).max() / np.abs(ey).max()), ok=ru.converged)
out["describe"] = s.describe()
if link is not None:
    link.stop()
print(json.dumps(out))
