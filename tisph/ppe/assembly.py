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
from ..kernels import cubic_dwdr, cubic_w, lattice_neighbor_count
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
        # CSR buffers (host arrays the kernels fill in place): one row per fluid particle, a lattice's
        # neighbour count per row; assemble() grows them when the wave maker adds fluid or a row is longer
        rows = max(1, ps.count(FLUID))
        self._alloc(rows, rows * (lattice_neighbor_count(prm.h_factor) + 1))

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

    # ------------------------------------------------------------------ row sizes
    @ti.func
    def _count_term(self, i, j, acc: ti.template()):
        kj = self.ps.kind[j]
        if kj == FLUID and self.ps.surface[j] == 0:
            acc.nnz += 1
        if ti.static(self.level > 0):
            if kj == WALL:
                acc.nnz += 1 + self.ps.nbr_count[j]        # the diagonal and the marker's fluid neighbours

    @ti.kernel
    def _count(self, n: ti.i32, indptr: ti.types.ndarray(dtype=ti.i32, ndim=1)):
        for k in range(self.grid.n_fluid()):          # the fluid list: balanced over the threads
            i = self.grid.fluid[k]
            if self.ps.kind[i] == FLUID:
                acc = ti.Struct(nnz=1)
                if self.ps.surface[i] == 0:
                    self.grid.for_each_neighbor(i, self._count_term, acc)
                indptr[self.ps.row[i] + 1] = acc.nnz

    # ------------------------------------------------------------------ entries
    @ti.func
    def _entry(self, io: ti.template(), col, val):
        """Append (row, col, val) at the row's next position; io = (row state, I, J, V)."""
        J = ti.static(io[2])
        V = ti.static(io[3])
        if ti.static(self.level > 0):
            I = ti.static(io[1])
            I[io[0].pos] = io[0].r
        J[io[0].pos] = col
        V[io[0].pos] = val
        io[0].pos += 1

    @ti.func
    def _closure(self, i, j, xij, B, io: ti.template()):
        """Level-0 closure p_j = p_i + rho0 f.(x_j - x_i) (3.12)-(3.17): a known term and the eps leak."""
        io[0].rhs += B * self.rho0 * self.walls.neumann(i, j).dot(-xij)
        io[0].diag += self.epsilon * B

    @ti.func
    def _marker_sum(self, j, k, acc: ti.template()):
        if self.ps.kind[k] == FLUID:
            acc.sw += self.marker_weight(acc.i, j, k, acc.XJ)

    @ti.func
    def _marker_term(self, j, k, io: ti.template()):
        """Fluid particle k's share of wall j's pressure in row i (levels 1, 2); io[4] holds i, X_J, the
        weight sum and B_ij."""
        if self.ps.kind[k] == FLUID:
            w = self.marker_weight(io[4].i, j, k, io[4].XJ) / io[4].sw
            if w > 0.0:
                io[0].rhs += io[4].B * w * self.rho0 * self.walls.neumann(k, j).dot(self.ps.x[j] - self.ps.x[k])
                if self.ps.surface[k] == 1:
                    io[0].rhs += io[4].B * w * self.ps.p[k]
                else:
                    self._entry(io, self.ps.row[k], -io[4].B * w)

    @ti.func
    def _fill_term(self, i, j, io: ti.template()):
        """Neighbour j's terms in row i: a fluid coupling, a Dirichlet neighbour, or a wall / cell closure."""
        kj = self.ps.kind[j]
        xij = self.ps.x[i] - self.ps.x[j]
        B = self.laplacian_coeff(i, j)
        if kj == FLUID:
            io[0].diag += B
            if self.ps.surface[j] == 1:
                io[0].rhs += B * self.ps.p[j]              # Dirichlet neighbour
            else:
                if ti.static(self.level == 0):
                    if io[0].pos_diag < 0 and j > i:       # CSR: the diagonal in particle order
                        io[0].pos_diag = io[0].pos
                        self._entry(io, io[0].r, 0.0)
                self._entry(io, self.ps.row[j], -B)
        elif kj == WALL:
            if ti.static(self.level == 0):
                self._closure(i, j, xij, B, io)
            else:
                if B > 0.0:
                    # p_j = sum_k w_k (p_k + rho0 f.(x_j - x_k)) / sum_k w_k   (3.13)-(3.14)
                    m = ti.Struct(i=i, XJ=self.walls.marker(j), sw=0.0, B=B)
                    self.grid.for_each_neighbor(j, self._marker_sum, m)
                    io[0].diag += B + self.epsilon * B
                    if m.sw > 0.0:
                        self.grid.for_each_neighbor(j, self._marker_term, (io[0], io[1], io[2], io[3], m))
                    else:
                        # no fluid at the marker: level-0 closure for this pair
                        io[0].diag -= B
                        io[0].rhs += B * self.rho0 * self.walls.neumann(i, j).dot(-xij)
        elif kj == VWM:
            if ti.static(self.cell_pressure):
                io[0].diag += B                            # version 1: a known neighbour, the Level-0 pressure
                io[0].rhs += B * self.ps.p[j]
            else:
                self._closure(i, j, xij, B, io)

    @ti.kernel
    def _fill(self, n: ti.i32,
              off: ti.types.ndarray(dtype=ti.i32, ndim=1),
              I: ti.types.ndarray(dtype=ti.i32, ndim=1),
              J: ti.types.ndarray(dtype=ti.i32, ndim=1),
              V: ti.types.ndarray(dtype=ti.f64, ndim=1),
              b: ti.types.ndarray(dtype=ti.f64, ndim=1),
              x0: ti.types.ndarray(dtype=ti.f64, ndim=1)):
        for k in range(self.grid.n_fluid()):
            i = self.grid.fluid[k]
            if self.ps.kind[i] == FLUID:
                r_i = self.ps.row[i]
                row = ti.Struct(r=r_i, pos=off[r_i], pos_diag=-1, diag=0.0, rhs=0.0)
                if self.ps.surface[i] == 1:
                    self._entry((row, I, J, V), r_i, 1.0)
                    b[r_i] = self.ps.p[i]
                else:
                    row.rhs = self.ppe_source(i)                  # rows are multiplied by -1
                    self.grid.for_each_neighbor(i, self._fill_term, (row, I, J, V))
                    if ti.static(self.level == 0):
                        if row.pos_diag < 0:
                            row.pos_diag = row.pos
                            J[row.pos] = r_i
                        V[row.pos_diag] = row.diag
                    else:
                        self._entry((row, I, J, V), r_i, row.diag)
                    b[r_i] = row.rhs
                if ti.static(self.level > 0):
                    while row.pos < off[r_i + 1]:    # unused reserved slots: explicit zeros on the diagonal
                        self._entry((row, I, J, V), r_i, 0.0)
                x0[r_i] = self.ps.p[i]

    def assemble(self):
        """Build the (sign-flipped) PPE: CSR at level 0, COO with summed duplicates at levels 1 and 2 (the
        rows' offsets in ``indptr``, the row of each entry in ``coo_i``); returns (n_rows, nnz)."""
        n = self.ps.n
        nrows = self.number_rows(n)
        if nrows + 1 > len(self.indptr):
            self._alloc(int(nrows * 1.3) + 1, len(self.indices))
        self.indptr[: nrows + 1] = 0
        self._count(n, self.indptr)
        np.cumsum(self.indptr[: nrows + 1], out=self.indptr[: nrows + 1])
        nnz = int(self.indptr[nrows])
        if nnz > len(self.indices):
            keep = self.indptr[: nrows + 1].copy()
            self._alloc(len(self.b), int(nnz * 1.3) + 1)
            self.indptr[: nrows + 1] = keep
        self._fill(n, self.indptr, self.coo_i, self.indices, self.data, self.b, self.x0)
        return nrows, nnz

    @ti.kernel
    def scatter_solution(self, n: ti.i32, x: ti.types.ndarray(dtype=ti.f64, ndim=1)):
        for k in range(self.grid.n_fluid()):
            i = self.grid.fluid[k]
            if self.ps.kind[i] == FLUID:
                pi = x[self.ps.row[i]]
                if ti.static(self.clip_negative):
                    pi = ti.max(pi, 0.0)
                self.ps.p[i] = pi

    def csr(self, nrows=None):
        """Views (indptr, indices, data, b, x0) of the last assembled system."""
        if nrows is None:
            nrows = self.number_rows(self.ps.n)
        nnz = int(self.indptr[nrows])
        return (self.indptr[: nrows + 1], self.indices[:nnz], self.data[:nnz], self.b[:nrows], self.x0[:nrows])
