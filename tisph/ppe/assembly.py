"""The pressure Poisson equation (thesis 2.47) with SGFGP walls, assembled for petsc4py.

lap(p)_i = rho0/dt div(v*)_i + alpha (rho0 - <rho^n>_i)/dt^2, with the Laplacian (3.15) over fluid
neighbours; rows are multiplied by -1 so that the level-0 matrix is symmetric positive definite. Free-surface
rows are Dirichlet (p = the surface value of :mod:`tisph.sph.density`). A wall neighbour j of row i enters by
its SGFGP level:

* level 0 (3.12): p_j = p_i + rho0 f_J.(x_j - x_i), so the pair A_ij (p_i - p_j) is fully known and moves to
  the right-hand side; the matrix keeps the fluid-fluid couplings and stays symmetric (CSR, CG). A resting
  column is an exact discrete solution (the Laplacian of a linear field vanishes on the lattice). The
  thesis' safety term epsilon A_ij per wall neighbour on the diagonal is a leak toward p = 0.
* levels 1 and 2 (3.13)-(3.14): p_j is the mean over the fluid particles k at the marker (level 1: those in
  the supports of both the marker and i; level 2: Shepard weights) of p_k + rho0 f.(x_j - x_k): the
  matrix is not symmetric (COO with summed duplicates, BiCGStab + ILU by default).

Wave-maker cells of version 2 take the level-0 closure; those of version 1 carry the Level-0 pressure, a known
neighbour. ``alpha_share`` scales alpha per particle: the wave maker's layers A and B (4.4)-(4.5) set it.
"""
import numpy as np
import taichi as ti

from .. import backend
from ..kernels import cubic_dwdr, cubic_w
from ..kinds import FLUID, VWM, WALL


@ti.data_oriented
class PPEAssembly:
    def __init__(self, ps, grid, prm, dt_f, walls, predictor):
        self.ps, self.grid, self.dt_f, self.walls, self.predictor = ps, grid, dt_f, walls, predictor
        self.level = prm.sgfgp_level
        self.h = prm.h
        self.rho0 = prm.rho0
        self.alpha = float(prm.alpha)
        self.epsilon = float(prm.epsilon)
        self.eta2 = 1.0e-4 * prm.h ** 2
        self.clip_negative = bool(prm.clip_negative_pressure)
        self.cell_pressure = walls.cell_pressure
        self.alpha_share = ti.field(dtype=backend.float_type(), shape=ps.capacity)
        self.alpha_share.fill(1.0)
        # CSR buffers (host arrays the kernels fill in place; grown on demand)
        self._alloc(max(1, ps.capacity), max(1, ps.capacity) * 60)

    def _alloc(self, nrows, nnz):
        self.indptr = np.zeros(nrows + 1, dtype=np.int32)
        self.indices = np.zeros(nnz, dtype=np.int32)
        self.coo_i = np.zeros(nnz if self.level > 0 else 0, dtype=np.int32)
        self.data = np.zeros(nnz, dtype=np.float64)
        self.b = np.zeros(nrows, dtype=np.float64)
        self.x0 = np.zeros(nrows, dtype=np.float64)

    @ti.kernel
    def number_rows(self, n: ti.i32) -> ti.i32:
        cnt = 0
        ti.loop_config(serialize=True)
        for i in range(n):
            if self.ps.kind[i] == FLUID:
                self.ps.row[i] = cnt
                cnt += 1
            else:
                self.ps.row[i] = -1
        return cnt

    @ti.func
    def laplacian_coeff(self, i, j):
        """B_ij = -A_ij > 0 of the Laplacian (3.15) with rho_i = rho_j = rho0 (rows multiplied by -1)."""
        r = (self.ps.x[i] - self.ps.x[j]).norm()
        return -self.ps.m[j] * (2.0 / self.rho0) * r * cubic_dwdr(r, self.h) / (r * r + self.eta2)

    @ti.func
    def ppe_source(self, i):
        """-(right-hand side of (2.47)): -(rho0/dt div(v*)_i + alpha (rho0 - <rho^n>_i)/dt^2)."""
        dt = self.dt_f[None]
        return -(self.rho0 / dt * self.predictor.div[i]
                 + self.alpha * self.alpha_share[i] * (self.rho0 - self.ps.rho[i]) / (dt * dt))

    @ti.kernel
    def count_nnz(self, n: ti.i32, indptr: ti.types.ndarray(dtype=ti.i32, ndim=1)):
        for i in range(n):
            if self.ps.kind[i] == FLUID:
                nnz = 1
                if self.ps.surface[i] == 0:
                    for k in range(self.ps.nbr_count[i]):
                        j = self.grid.nbr[i, k]
                        if self.ps.kind[j] == FLUID and self.ps.surface[j] == 0:
                            nnz += 1
                indptr[self.ps.row[i] + 1] = nnz

    @ti.kernel
    def fill(self, n: ti.i32, eps: ti.f64,
             indptr: ti.types.ndarray(dtype=ti.i32, ndim=1),
             indices: ti.types.ndarray(dtype=ti.i32, ndim=1),
             data: ti.types.ndarray(dtype=ti.f64, ndim=1),
             b: ti.types.ndarray(dtype=ti.f64, ndim=1),
             x0: ti.types.ndarray(dtype=ti.f64, ndim=1)):
        h = self.h
        dt = self.dt_f[None]
        for i in range(n):
            if self.ps.kind[i] == FLUID:
                r_i = self.ps.row[i]
                pos = indptr[r_i]
                if self.ps.surface[i] == 1:
                    indices[pos] = r_i
                    data[pos] = 1.0
                    b[r_i] = self.ps.p[i]
                else:
                    diag = 0.0
                    rhs = self.ppe_source(i)                  # rows are multiplied by -1
                    pos_diag = -1
                    for k in range(self.ps.nbr_count[i]):
                        j = self.grid.nbr[i, k]
                        kj = self.ps.kind[j]
                        xij = self.ps.x[i] - self.ps.x[j]
                        B = self.laplacian_coeff(i, j)
                        if kj == FLUID:
                            diag += B
                            if self.ps.surface[j] == 1:
                                rhs += B * self.ps.p[j]              # Dirichlet neighbour
                            else:
                                if pos_diag < 0 and j > i:
                                    pos_diag = pos
                                    indices[pos] = r_i
                                    pos += 1
                                indices[pos] = self.ps.row[j]
                                data[pos] = -B
                                pos += 1
                        elif self.walls.is_closure(kj):
                            # SGFGP level 0 with the marker offset: p_j = p_i + rho0 f.(x_j - x_i) (3.12)-(3.17)
                            fJ = self.walls.neumann(i, j)
                            rhs += B * self.rho0 * fJ.dot(-xij)
                            diag += eps * B
                        elif kj == VWM:
                            # version 1: the cell particle carries the Level-0 pressure (a known neighbour)
                            diag += B
                            rhs += B * self.ps.p[j]
                    if pos_diag < 0:
                        pos_diag = pos
                        indices[pos] = r_i
                    data[pos_diag] = diag
                    b[r_i] = rhs
                x0[r_i] = self.ps.p[i]

    @ti.func
    def marker_weight(self, i, j, k, XJ):
        """Weight of fluid particle k in p_J for the pair (i, j): level 2 Shepard kernel weight at the
        marker, level 1 an indicator of the supports shared by the marker and particle i (3.14)."""
        w = 0.0
        if ti.static(self.level == 2):
            w = self.ps.m[k] / self.rho0 * cubic_w((XJ - self.ps.x[k]).norm(), self.h)
        else:
            if (XJ - self.ps.x[k]).norm() < 2.0 * self.h and (self.ps.x[i] - self.ps.x[k]).norm() < 2.0 * self.h:
                w = 1.0
        return w

    @ti.kernel
    def count_coo(self, n: ti.i32, cnt: ti.types.ndarray(dtype=ti.i32, ndim=1)):
        for i in range(n):
            if self.ps.kind[i] == FLUID:
                c = 1
                if self.ps.surface[i] == 0:
                    for q in range(self.ps.nbr_count[i]):
                        j = self.grid.nbr[i, q]
                        if self.ps.kind[j] == FLUID and self.ps.surface[j] == 0:
                            c += 1
                        elif self.ps.kind[j] == WALL:
                            c += 1 + self.ps.nbr_count[j]
                cnt[self.ps.row[i] + 1] = c

    @ti.kernel
    def fill_coo(self, n: ti.i32, eps: ti.f64,
                 off: ti.types.ndarray(dtype=ti.i32, ndim=1),
                 I: ti.types.ndarray(dtype=ti.i32, ndim=1),
                 J: ti.types.ndarray(dtype=ti.i32, ndim=1),
                 V: ti.types.ndarray(dtype=ti.f64, ndim=1),
                 b: ti.types.ndarray(dtype=ti.f64, ndim=1),
                 x0: ti.types.ndarray(dtype=ti.f64, ndim=1)):
        h = self.h
        dt = self.dt_f[None]
        for i in range(n):
            if self.ps.kind[i] == FLUID:
                r_i = self.ps.row[i]
                pos = off[r_i]
                end = off[r_i + 1]
                if self.ps.surface[i] == 1:
                    I[pos] = r_i
                    J[pos] = r_i
                    V[pos] = 1.0
                    pos += 1
                    b[r_i] = self.ps.p[i]
                else:
                    diag = 0.0
                    rhs = self.ppe_source(i)
                    for q in range(self.ps.nbr_count[i]):
                        j = self.grid.nbr[i, q]
                        kj = self.ps.kind[j]
                        xij = self.ps.x[i] - self.ps.x[j]
                        B = self.laplacian_coeff(i, j)
                        if kj == FLUID:
                            diag += B
                            if self.ps.surface[j] == 1:
                                rhs += B * self.ps.p[j]
                            else:
                                I[pos] = r_i
                                J[pos] = self.ps.row[j]
                                V[pos] = -B
                                pos += 1
                        elif kj == VWM:
                            # wave-maker cells: level-0 closure (version 2) or Level-0 pressure (version 1)
                            if ti.static(self.cell_pressure):
                                diag += B
                                rhs += B * self.ps.p[j]
                            else:
                                rhs += B * self.rho0 * self.walls.neumann(i, j).dot(-xij)
                                diag += eps * B
                        elif kj == WALL and B > 0.0:
                            # p_j = sum_k w_k (p_k + rho0 f.(x_j - x_k)) / sum_k w_k   (3.13)-(3.14)
                            XJ = self.walls.marker(j)
                            sw = 0.0
                            for qq in range(self.ps.nbr_count[j]):
                                k = self.grid.nbr[j, qq]
                                if self.ps.kind[k] == FLUID:
                                    sw += self.marker_weight(i, j, k, XJ)
                            diag += B + eps * B
                            if sw > 0.0:
                                for qq in range(self.ps.nbr_count[j]):
                                    k = self.grid.nbr[j, qq]
                                    if self.ps.kind[k] == FLUID:
                                        w = self.marker_weight(i, j, k, XJ) / sw
                                        if w > 0.0:
                                            rhs += B * w * self.rho0 * self.walls.neumann(k, j).dot(self.ps.x[j] - self.ps.x[k])
                                            if self.ps.surface[k] == 1:
                                                rhs += B * w * self.ps.p[k]
                                            else:
                                                I[pos] = r_i
                                                J[pos] = self.ps.row[k]
                                                V[pos] = -B * w
                                                pos += 1
                            else:
                                # no fluid at the marker: level-0 closure for this pair
                                diag -= B
                                rhs += B * self.rho0 * self.walls.neumann(i, j).dot(-xij)
                    I[pos] = r_i
                    J[pos] = r_i
                    V[pos] = diag
                    pos += 1
                    b[r_i] = rhs
                while pos < end:            # unused reserved slots: explicit zeros on the diagonal
                    I[pos] = r_i
                    J[pos] = r_i
                    V[pos] = 0.0
                    pos += 1
                x0[r_i] = self.ps.p[i]

    def assemble_coo(self):
        n = self.ps.n
        nrows = self.number_rows(n)
        if nrows + 1 > len(self.indptr):
            self._alloc(int(nrows * 1.3) + 1, len(self.indices))
        self.indptr[: nrows + 1] = 0
        self.count_coo(n, self.indptr)
        np.cumsum(self.indptr[: nrows + 1], out=self.indptr[: nrows + 1])
        nnz = int(self.indptr[nrows])
        if nnz > len(self.indices) or len(self.coo_i) < nnz:
            keep = self.indptr[: nrows + 1].copy()
            self._alloc(len(self.b), max(len(self.indices), int(nnz * 1.3) + 1))
            self.indptr[: nrows + 1] = keep
        self.fill_coo(n, self.epsilon, self.indptr, self.coo_i, self.indices, self.data, self.b, self.x0)
        return nrows, nnz

    @ti.kernel
    def scatter_solution(self, n: ti.i32, x: ti.types.ndarray(dtype=ti.f64, ndim=1)):
        for i in range(n):
            if self.ps.kind[i] == FLUID:
                pi = x[self.ps.row[i]]
                if ti.static(self.clip_negative):
                    pi = ti.max(pi, 0.0)
                self.ps.p[i] = pi

    def assemble(self):
        """Build the CSR arrays of the (sign-flipped) PPE; returns (n_rows, nnz)."""
        n = self.ps.n
        nrows = self.number_rows(n)
        if nrows + 1 > len(self.indptr):
            self._alloc(int(nrows * 1.3) + 1, len(self.indices))
        self.indptr[: nrows + 1] = 0
        self.count_nnz(n, self.indptr)
        np.cumsum(self.indptr[: nrows + 1], out=self.indptr[: nrows + 1])
        nnz = int(self.indptr[nrows])
        if nnz > len(self.indices):
            keep = self.indptr[: nrows + 1].copy()
            self._alloc(len(self.b), int(nnz * 1.3) + 1)
            self.indptr[: nrows + 1] = keep
        self.fill(n, self.epsilon, self.indptr, self.indices, self.data, self.b, self.x0)
        return nrows, nnz

    def csr(self, nrows=None):
        """Views (indptr, indices, data, b, x0) of the last assembled system."""
        if nrows is None:
            nrows = self.number_rows(self.ps.n)
        nnz = int(self.indptr[nrows])
        return (self.indptr[: nrows + 1], self.indices[:nnz], self.data[:nnz], self.b[:nrows], self.x0[:nrows])
