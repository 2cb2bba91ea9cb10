"""Cell-linked-list neighbour search by counting sort + prefix sum (thesis A.2).

Each step: (1) every particle gets the key of its cell (cell size = support 2h / ``reach``, default half the
support, so that a particle's candidates are the 5 x 5 x 5 cells around it: 42 % fewer than 3 x 3 x 3
cells of size 2h); (2) cells are counted
(atomic integer adds, deterministic), (3) an exclusive prefix sum gives each cell's start, (4) a stable
serial scatter gives each particle its new index, and the ParticleSet is permuted so that each cell's
particles are contiguous and in the previous order (deterministic for any thread count); (5) the
neighbour list of every FLUID particle is filled by scanning the 3 x 3 column-ranges of cells around it
and keeping ``r_ij < 2h``, self excluded. Wall and wave-maker particles get no list (nothing sums over
their neighbours); those inside some fluid support are flagged ``active``, and each active wall particle
gets instead the list of all particles within 2h of its SGFGP marker X_J = x_j - d_j n_j, so that the
marker work (wall velocity, wetness, wall pressure) is done once per step and only for the wall band the
fluid touches.

The fluid particles and the active wall and cell particles are also listed (``fluid``, ``marked``, in index
order): the kernels that sum over neighbours loop over these lists, because Taichi's CPU range-for gives each
thread a contiguous share of its range, and the fluid fills a part of the index range only.

Because particles are sorted by cell and the cell ranges are visited in increasing cell id, every
particle's neighbour list is in increasing index order; the PPE assembly relies on this to emit sorted
CSR columns.

Removal: a particle of kind GONE (removed by the virtual wave maker) gets the key of a sentinel cell past
the last one, so the sort moves it behind every live particle; ``update`` then shortens the live count
``ps.n`` by the number of GONE particles before the lists are built. A VWM cell particle (d = 0, so its
"marker" is itself) gets the same all-kinds list as an active wall particle.

Particles outside the grid box are clamped into the edge cells (distances stay exact) and counted in
``n_out_of_grid`` (particles already flagged OUT excepted); the run stops on them as lost particles, or
flags them OUT (``lost_particles="remove"``).
"""

import math

import numpy as np
import taichi as ti

from . import backend
from .kinds import FLUID, GONE, OUT, VWM, WALL


class NeighborOverflow(RuntimeError):
    pass


@ti.data_oriented
class NeighborGrid:
    def __init__(self, ps, lo, hi, support: float, max_neighbors: int = 96, reach: int = 2):
        self.ps = ps
        self.support = float(support)
        self.R = int(reach)
        self.cell = self.support / self.R
        self.lo_np = np.asarray(lo, dtype=np.float64)
        hi = np.asarray(hi, dtype=np.float64)
        dims = np.maximum(1, np.ceil((hi - self.lo_np) / self.cell).astype(int))
        self.dims_np = dims
        self.n_cells = int(np.prod(dims))
        if self.n_cells > 200_000_000:
            raise ValueError(f"neighbour grid of {self.n_cells} cells is too large; shrink the domain box")
        self.max_neighbors = int(max_neighbors)
        f = backend.float_type()
        cap = ps.capacity
        self.lo = ti.Vector(self.lo_np.tolist(), dt=f)
        self.dims = ti.Vector(dims.tolist(), dt=ti.i32)
        self.key = ti.field(ti.i32, shape=cap)
        self.new_index = ti.field(ti.i32, shape=cap)
        self.cell_count = ti.field(ti.i32, shape=self.n_cells + 1)     # + the GONE sentinel cell
        self.cell_start = ti.field(ti.i32, shape=self.n_cells + 2)
        self.nbr = ti.field(ti.i32, shape=(cap, self.max_neighbors))
        self.active = ti.field(ti.i32, shape=cap)   # non-fluid particle inside some fluid support
        # the fluid particles and the active wall / cell particles, in index order: the parallel loops run over
        # these lists, because Taichi's CPU range-for hands each thread one contiguous share of the range, and
        # the fluid fills a part of a scene's index range only (a dam break on 2 threads ran as on one)
        self.fluid = ti.field(ti.i32, shape=cap)
        self.marked = ti.field(ti.i32, shape=cap)
        self.n_list = ti.field(ti.i32, shape=2)      # 0: fluid, 1: active wall and cell particles
        self.stats = ti.field(ti.i32, shape=4)  # 0 overflow count, 1 max neighbours, 2 out of grid, 3 GONE
        self.n_gone = 0
        self.max_count_seen = 0     # the most neighbours any particle had in a step of the run

    # ------------------------------------------------------------------ kernels
    @ti.func
    def cell_of(self, xi):
        c = ti.Vector([0, 0, 0])
        for d in ti.static(range(3)):
            c[d] = ti.min(ti.max(int(ti.floor((xi[d] - self.lo[d]) / self.cell)), 0), self.dims[d] - 1)
        return c

    @ti.func
    def cell_id(self, c):
        return (c[0] * self.dims[1] + c[1]) * self.dims[2] + c[2]

    @ti.kernel
    def _count(self, n: ti.i32):
        for c in range(self.n_cells + 1):
            self.cell_count[c] = 0
        self.stats[2] = 0
        self.stats[3] = 0
        for i in range(n):
            xi = self.ps.x[i]
            out = 0
            for d in ti.static(range(3)):
                s = (xi[d] - self.lo[d]) / self.cell
                if s < 0 or s >= self.dims[d] or s != s:
                    out = 1
            if out and self.ps.kind[i] != OUT and self.ps.kind[i] != GONE:
                ti.atomic_add(self.stats[2], 1)
            k = self.cell_id(self.cell_of(xi))
            if self.ps.kind[i] == GONE:
                k = self.n_cells
                ti.atomic_add(self.stats[3], 1)
            self.key[i] = k
            ti.atomic_add(self.cell_count[k], 1)

    @ti.kernel
    def _scan_scatter(self, n: ti.i32):
        ti.loop_config(serialize=True)
        for c in range(self.n_cells + 1):
            if c == 0:
                self.cell_start[0] = 0
            self.cell_start[c + 1] = self.cell_start[c] + self.cell_count[c]
        for c in range(self.n_cells + 1):
            self.cell_count[c] = 0
        ti.loop_config(serialize=True)
        for i in range(n):
            k = self.key[i]
            self.new_index[i] = self.cell_start[k] + self.cell_count[k]
            self.cell_count[k] += 1

    @ti.kernel
    def _fill(self, n: ti.i32) -> ti.types.vector(3, ti.i32):
        self.stats[0] = 0
        self.stats[1] = 0
        self.n_list[0] = 0
        self.n_list[1] = 0
        ti.loop_config(serialize=True)
        for i in range(n):
            if self.ps.kind[i] == FLUID:
                self.fluid[self.n_list[0]] = i
                self.n_list[0] += 1
        for i in range(n):
            self.active[i] = 0
            if self.ps.kind[i] != FLUID:
                self.ps.nbr_count[i] = 0
        for k in range(self.n_list[0]):
            i = self.fluid[k]
            self._list_around(i, self.ps.x[i], True)
        # SGFGP markers X_J = x_j - d_j n_j (3.9) of the active wall particles: list of every particle
        # within 2h of the marker (fluid and solid), so the wall mapping needs no second grid search.
        ti.loop_config(serialize=True)
        for i in range(n):
            if (self.ps.kind[i] == WALL or self.ps.kind[i] == VWM) and self.active[i] == 1:
                self.marked[self.n_list[1]] = i
                self.n_list[1] += 1
        for k in range(self.n_list[1]):
            i = self.marked[k]
            self._list_around(i, self.ps.x[i] - self.ps.d[i] * self.ps.nw[i], False)
        return ti.Vector([self.stats[0], self.stats[1], self.stats[2]])

    @ti.func
    def n_fluid(self):
        """The length of the fluid list: ``for k in range(grid.n_fluid()): i = grid.fluid[k]``."""
        return self.n_list[0]

    @ti.func
    def n_marked(self):
        """The length of the list of active wall and cell particles (``grid.marked``)."""
        return self.n_list[1]

    @ti.func
    def _list_around(self, i, xq, fluid: ti.template()):
        """Particle i's list: every particle within 2h of the point xq, in index order. For a fluid particle
        (xq = x_i) itself left out and the non-fluid neighbours flagged active; for an active wall or cell
        particle xq is its marker and every kind is kept."""
        r2max = self.support * self.support
        c = self.cell_of(xq)
        cnt = 0
        for dx in ti.static(range(-self.R, self.R + 1)):
            for dy in ti.static(range(-self.R, self.R + 1)):
                rng = self.column_range(c, dx, dy)
                for j in range(rng[0], rng[1]):
                    xqj = xq - self.ps.x[j]
                    keep = xqj.dot(xqj) < r2max
                    if ti.static(fluid):
                        keep = keep & (j != i)
                    if keep:
                        if cnt < self.max_neighbors:
                            self.nbr[i, cnt] = j
                        cnt += 1
                        if ti.static(fluid):
                            if self.ps.kind[j] != FLUID:
                                self.active[j] = 1
        if cnt > self.max_neighbors:
            ti.atomic_add(self.stats[0], 1)
        ti.atomic_max(self.stats[1], cnt)
        self.ps.nbr_count[i] = ti.min(cnt, self.max_neighbors)

    @ti.func
    def column_range(self, c, dx, dy):
        """Index range [start, end) of the particles in the cells (c+dx, c+dy, c_z-R .. c_z+R)."""
        cx = c[0] + dx
        cy = c[1] + dy
        rng = ti.Vector([0, 0])
        if 0 <= cx < self.dims[0] and 0 <= cy < self.dims[1]:
            z0 = ti.max(c[2] - self.R, 0)
            z1 = ti.min(c[2] + self.R, self.dims[2] - 1)
            base = (cx * self.dims[1] + cy) * self.dims[2]
            rng = ti.Vector([self.cell_start[base + z0], self.cell_start[base + z1 + 1]])
        return rng

    @ti.func
    def for_each_neighbor(self, i, task: ti.template(), ret: ti.template()):
        """Call ``task(i, j, ret)`` for every neighbour j of particle i (r_ij < 2h, j != i)."""
        for k in range(self.ps.nbr_count[i]):
            task(i, self.nbr[i, k], ret)

    @ti.func
    def for_each_point_neighbor(self, xq, task: ti.template(), ret: ti.template()):
        """Call ``task(j, x_qj, r_qj, ret)`` for every particle j within 2h of the point xq.

        The columns of cells are a loop, not unrolled as in the list build: ``task`` is then compiled once
        per call site instead of once per column (the probes' kernel, with three call sites, took 4.8-6.0 s
        to load from Taichi's cache and 10 s to compile; the list build, run every step, keeps its unrolled
        columns)."""
        c = self.cell_of(xq)
        r2max = self.support * self.support
        w = 2 * self.R + 1
        for col in range(w * w):
            rng = self.column_range(c, col // w - self.R, col % w - self.R)
            for j in range(rng[0], rng[1]):
                xqj = xq - self.ps.x[j]
                r2 = xqj.dot(xqj)
                if r2 < r2max:
                    task(j, xqj, ti.sqrt(r2), ret)

    # ------------------------------------------------------------------ driver
    def update(self):
        """Sort particles by cell (permuting the ParticleSet) and rebuild the neighbour lists."""
        n = self.ps.n
        self._count(n)
        self._scan_scatter(n)
        self.ps.permute(self.new_index)       # the lists and the CSR columns rely on cell-sorted particles
        gone = int(self.stats[3])
        if gone:
            n -= gone                         # GONE particles now sit behind the live ones: drop them
            self.ps.n = n
            self.n_gone += gone
        st = self._fill(n)
        self.n_out_of_grid = int(st[2])
        self.max_count = int(st[1])
        self.max_count_seen = max(self.max_count_seen, self.max_count)
        if st[0] > 0:
            raise NeighborOverflow(
                f"{st[0]} particles have more than max_neighbors={self.max_neighbors} neighbours "
                f"(max {st[1]}); the particles are clustering (check the time step, or raise --set max_neighbors=N)")

    def neighbor_lists(self):
        """Host copy of the lists (tests): list of arrays of neighbour indices."""
        cnt = self.ps.nbr_count.to_numpy()[: self.ps.n]
        nb = self.nbr.to_numpy()[: self.ps.n]
        return [nb[i, : cnt[i]] for i in range(self.ps.n)]


def default_max_neighbors(h_over_d0: float) -> int:
    """1.6 times a lattice's neighbour count: the most any particle had in the dam break at three resolutions
    (impact included) was 76 of 92 slots at h = 1.2 d0, and the list is a third of a run's memory."""
    from .kernels import lattice_neighbor_count
    return int(math.ceil(1.6 * lattice_neighbor_count(h_over_d0)))

