"""PressureSolver: PETSc KSP for the PPE, with code defaults that the command line overrides.

Defaults: CG with an incomplete Cholesky factor (ICC(0)) for the symmetric SGFGP level-0 matrix, relative
tolerance 1e-6 against ||b||, at most 1000 iterations, warm start from the previous pressure. On the dam break
at d0 = 0.01 ICC takes 24 iterations where Jacobi takes 114 and the whole solve costs 45 % less; at 1e-6 the
sensor pressures differ from those at 1e-8 by less than 1 % (docs/performance.md). The KSP is configured
once: code defaults are set on the object, then ``setFromOptions()`` lets ``-ksp_type``, ``-pc_type``,
``-ksp_rtol``, ``-options_file`` ... win. After every solve the converged reason is checked; a negative
reason is returned as ``converged=False`` with PETSc's reason name and the caller stops the run.

Distribution: the matrix is created on the solver's communicator with local row blocks; today's callers
assemble all rows on one process (``comm.size == 1``) and the class refuses more until the particle
arrays are distributed.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .petsc_options import petsc


@dataclass
class SolveResult:
    iterations: int
    reason: int
    reason_name: str
    converged: bool
    residual_norm: float


def _reason_names(PETSc):
    names = {}
    for k in dir(PETSc.KSP.ConvergedReason):
        if k.startswith("_"):
            continue
        v = getattr(PETSc.KSP.ConvergedReason, k)
        if isinstance(v, int):
            names.setdefault(v, k)
    return names


class PressureSolver:
    def __init__(self, ksp_type: str = "cg", pc_type: str = "icc", rtol: float = 1e-6,
                 atol: float = 1e-50, max_it: int = 1000, comm=None, prefix: str | None = None):
        PETSc = petsc()
        self.PETSc = PETSc
        self.comm = comm or PETSc.COMM_WORLD
        if self.comm.getSize() > 1:
            raise RuntimeError("the PPE is assembled on one process; run without mpiexec for now")
        self.ksp = PETSc.KSP().create(comm=self.comm)
        if prefix:
            self.ksp.setOptionsPrefix(prefix)
        self.ksp.setType(ksp_type)
        self.ksp.getPC().setType(pc_type)
        self.ksp.setTolerances(rtol=rtol, atol=atol, max_it=max_it)
        self.ksp.setFromOptions()
        self.ksp_type = self.ksp.getType()
        self.pc_type = self.ksp.getPC().getType()
        self.warm_start = self.ksp_type != "preonly"
        self.ksp.setInitialGuessNonzero(self.warm_start)
        self._reasons = _reason_names(PETSc)
        self._mat = None
        self._keep = None

    @property
    def rtol(self) -> float:
        return float(self.ksp.getTolerances()[0])

    def describe(self) -> dict:
        rtol, atol, _, max_it = self.ksp.getTolerances()
        return {"type": self.ksp_type, "pc_type": self.pc_type, "rtol": float(rtol), "atol": float(atol),
                "max_it": int(max_it), "warm_start": self.warm_start}

    def solve(self, indptr, indices, data, b, x, symmetric=False) -> SolveResult:
        """Solve A x = b in place of x (x holds the initial guess). Arrays are CSR of the local rows."""
        PETSc = self.PETSc
        n = len(b)
        indptr = np.ascontiguousarray(indptr, dtype=PETSc.IntType)
        indices = np.ascontiguousarray(indices, dtype=PETSc.IntType)
        data = np.ascontiguousarray(data, dtype=PETSc.ScalarType)
        A = PETSc.Mat().createAIJWithArrays(size=(n, n), csr=(indptr, indices, data), comm=self.comm)
        A.assemble()
        self._keep = (indptr, indices, data)   # PETSc uses these arrays without copying
        return self._solve(A, b, x, symmetric)

    def solve_coo(self, I, J, V, b, x) -> SolveResult:
        """Solve with a matrix given as COO triplets (duplicates are summed), the wide non-symmetric
        stencils of SGFGP levels 1 and 2. PETSc's MatSetPreallocationCOO keeps this distributable."""
        PETSc = self.PETSc
        n = len(b)
        A = PETSc.Mat().create(comm=self.comm)
        A.setSizes(((n, n), (n, n)))
        A.setType(PETSc.Mat.Type.AIJ)
        A.setPreallocationCOO(np.ascontiguousarray(I, dtype=PETSc.IntType),
                              np.ascontiguousarray(J, dtype=PETSc.IntType))
        A.setValuesCOO(np.ascontiguousarray(V, dtype=PETSc.ScalarType), addv=PETSc.InsertMode.ADD_VALUES)
        A.assemble()
        self._keep = None
        return self._solve(A, b, x, False)

    def _solve(self, A, b, x, symmetric) -> SolveResult:
        PETSc = self.PETSc
        A.setOption(PETSc.Mat.Option.SYMMETRIC, bool(symmetric))
        bv = PETSc.Vec().createWithArray(b, comm=self.comm)
        xv = PETSc.Vec().createWithArray(x, comm=self.comm)
        if self._mat is not None and self._mat.getSize() != A.getSize():
            # the number of unknowns changed (particles removed or created): PETSc needs a fresh set-up
            self.ksp.reset()
        self.ksp.setOperators(A)
        self.ksp.solve(bv, xv)
        reason = int(self.ksp.getConvergedReason())
        its = int(self.ksp.getIterationNumber())
        rnorm = float(self.ksp.getResidualNorm())
        if self._mat is not None:
            self._mat.destroy()
        self._mat = A
        bv.destroy()
        xv.destroy()
        ok = reason > 0 and bool(np.all(np.isfinite(x)))
        name = self._reasons.get(reason, str(reason))
        if reason > 0 and not ok:
            name = "DIVERGED_NANORINF (non-finite solution)"
        return SolveResult(its, reason, name, ok, rnorm)

    def matrix(self):
        """The PETSc matrix of the last solve (tests: symmetry, definiteness)."""
        return self._mat
