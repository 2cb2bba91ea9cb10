"""PressureSolver: PETSc KSP for the PPE, with code defaults that the command line overrides.

Defaults: CG with an incomplete Cholesky factor (ICC(0)) for the symmetric SGFGP level-0 matrix, relative
tolerance 1e-6 against ||b||, at most 1000 iterations, warm start from the previous pressure. On the dam break
at d0 = 0.01 ICC takes 24 iterations where Jacobi takes 114 and the whole solve costs 45 % less; at 1e-6 the
sensor pressures differ from those at 1e-8 by less than 1 % (docs/performance.md). The KSP is configured
once: code defaults are set on the object, then ``setFromOptions()`` lets ``-ksp_type``, ``-pc_type``,
``-ksp_rtol``, ``-options_file`` ... win. After every solve the converged reason is checked; a negative
reason is returned as ``converged=False`` with PETSc's reason name and the caller stops the run.

Distribution: under ``mpirun -n R`` rank 0 holds every row and ships each other rank a contiguous block of
rows per solve (:mod:`tisph.ppe.ranks`); every rank builds its block of one MPIAIJ matrix and the KSP runs
on all of them. ICC and ILU have no parallel form in PETSc, so there they become block Jacobi with ICC / ILU
on each rank's block (``-sub_pc_type`` names another).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .petsc_options import petsc
from .ranks import root_link, row_blocks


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
        self.ranks = self.comm.getSize()
        # rank 0 starts the same solver on the other ranks (they wait in tisph.ppe.ranks.serve)
        self.link = root_link() if self.ranks > 1 and self.comm.getRank() == 0 else None
        if self.link is not None:
            self.sid = self.link.new_solver(dict(ksp_type=ksp_type, pc_type=pc_type, rtol=rtol, atol=atol,
                                                 max_it=max_it, prefix=prefix))
        self.ksp = PETSc.KSP().create(comm=self.comm)
        if prefix:
            self.ksp.setOptionsPrefix(prefix)
        self.ksp.setType(ksp_type)
        self.ksp.getPC().setType(pc_type)
        self.ksp.setTolerances(rtol=rtol, atol=atol, max_it=max_it)
        self.ksp.setFromOptions()
        self.sub_pc_type = None
        if self.ranks > 1 and self.ksp.getPC().getType() in ("icc", "ilu"):
            # no parallel ICC / ILU in PETSc: block Jacobi with it on each rank's rows
            named = PETSc.Options(prefix).hasName("sub_pc_type")
            self.sub_pc_type = None if named else self.ksp.getPC().getType()
            self.ksp.getPC().setType("bjacobi")
        self.ksp_type = self.ksp.getType()
        self.pc_type = self.ksp.getPC().getType()
        self.warm_start = self.ksp_type != "preonly"
        self.ksp.setInitialGuessNonzero(self.warm_start)
        self._reasons = _reason_names(PETSc)
        self._mat = None
        self._layout = None
        self._keep = None

    @property
    def rtol(self) -> float:
        return float(self.ksp.getTolerances()[0])

    def describe(self) -> dict:
        rtol, atol, _, max_it = self.ksp.getTolerances()
        d = {"type": self.ksp_type, "pc_type": self.pc_type, "rtol": float(rtol), "atol": float(atol),
             "max_it": int(max_it), "warm_start": self.warm_start, "mpi_ranks": self.ranks}
        if self.sub_pc_type:
            d["sub_pc_type"] = self.sub_pc_type
        return d

    def solve(self, indptr, indices, data, b, x, symmetric=False) -> SolveResult:
        """Solve A x = b in place of x (x holds the initial guess); CSR arrays of all rows. Under mpirun rank 0
        sends the other ranks their row blocks, solves with them and gathers x."""
        if self.link is None:
            return self.solve_block(len(b), indptr, indices, data, b, x, symmetric)
        split = row_blocks(indptr, self.ranks)
        self.link.send_blocks(self.sid, indptr, indices, data, b, x, symmetric, split)
        m, e = int(split[1]), int(indptr[split[1]])
        res = self.solve_block(len(b), indptr[:m + 1], indices[:e], data[:e], b[:m], x[:m], symmetric,
                               tuple(split.tolist()))
        self.link.gather(x, split)
        if res.converged and not np.all(np.isfinite(x)):
            res = SolveResult(res.iterations, res.reason, "DIVERGED_NANORINF (non-finite solution)", False,
                              res.residual_norm)
        return res

    def solve_block(self, n, indptr, indices, data, b, x, symmetric=False, layout=None) -> SolveResult:
        """This rank's part of a solve of n unknowns: its rows as CSR (row pointers from 0, global columns),
        its part of b and of x (the initial guess, overwritten with the solution); ``layout``: the first row
        of every rank's block and n (the same on every rank)."""
        PETSc = self.PETSc
        m = len(b)
        indptr = np.ascontiguousarray(indptr, dtype=PETSc.IntType)
        indices = np.ascontiguousarray(indices, dtype=PETSc.IntType)
        data = np.ascontiguousarray(data, dtype=PETSc.ScalarType)
        A = PETSc.Mat().createAIJWithArrays(size=((m, n), (m, n)), csr=(indptr, indices, data), comm=self.comm)
        A.assemble()
        self._keep = (indptr, indices, data)   # PETSc uses these arrays without copying (one process)
        return self._solve(A, b, x, symmetric, layout or (0, n))

    def solve_coo(self, I, J, V, b, x) -> SolveResult:
        """Solve with a matrix given as COO triplets (duplicates are summed), the wide non-symmetric
        stencils of SGFGP levels 1 and 2. Under mpirun rank 0 sums them into CSR rows and distributes those."""
        PETSc = self.PETSc
        if self.link is not None:
            import scipy.sparse as sp
            A = sp.csr_matrix((V, (I, J)), shape=(len(b), len(b)))
            A.sum_duplicates()
            return self.solve(A.indptr, A.indices, A.data, b, x, False)
        n = len(b)
        A = PETSc.Mat().create(comm=self.comm)
        A.setSizes(((n, n), (n, n)))
        A.setType(PETSc.Mat.Type.AIJ)
        A.setPreallocationCOO(np.ascontiguousarray(I, dtype=PETSc.IntType),
                              np.ascontiguousarray(J, dtype=PETSc.IntType))
        A.setValuesCOO(np.ascontiguousarray(V, dtype=PETSc.ScalarType), addv=PETSc.InsertMode.ADD_VALUES)
        A.assemble()
        self._keep = None
        return self._solve(A, b, x, False, (0, n))

    def _solve(self, A, b, x, symmetric, layout) -> SolveResult:
        PETSc = self.PETSc
        A.setOption(PETSc.Mat.Option.SYMMETRIC, bool(symmetric))
        bv = PETSc.Vec().createWithArray(b, comm=self.comm)
        xv = PETSc.Vec().createWithArray(x, comm=self.comm)
        if self._mat is not None and self._layout != layout:
            # the rows changed (particles removed or created, or the ranks' blocks moved): PETSc needs a
            # fresh set-up; every rank decides alike from the same layout
            self.ksp.reset()
        self._layout = layout
        self.ksp.setOperators(A)
        if self.sub_pc_type:
            self.ksp.setUp()
            for sub in self.ksp.getPC().getBJacobiSubKSP():
                if sub.getPC().getType() != self.sub_pc_type:
                    sub.getPC().setType(self.sub_pc_type)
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
