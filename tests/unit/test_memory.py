"""The memory accounting of a run (tisph.io.memory): PETSc's own allocations."""
import numpy as np
import pytest
import scipy.sparse as sp

from tisph.io.memory import petsc_matrix_bytes
from tisph.ppe import PressureSolver

pytestmark = pytest.mark.unit


def test_petsc_bytes_before_the_first_solve_and_after_it():
    """A run can stop before its first solve (a neighbour overflow at step 0): the KSP has no operator
    then, and the summary must still be written."""
    s = PressureSolver("cg", "icc", prefix="mem_")
    assert petsc_matrix_bytes(s.ksp) == 0
    n = 50
    A = sp.diags([-1.0, 2.5, -1.0], [-1, 0, 1], shape=(n, n)).tocsr()
    x = np.zeros(n)
    assert s.solve(A.indptr, A.indices, A.data, np.ones(n), x, symmetric=True).converged
    # the ICC(0) factor: at least 12 bytes per stored non-zero of the triangle
    assert petsc_matrix_bytes(s.ksp) >= 12 * (2 * n - 1)
