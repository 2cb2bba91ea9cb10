"""ParticleSet: one Taichi field per property, a capacity and a live count.

Particles ``0 .. n-1`` are live; the order is free (the neighbour grid sorts them by cell each step
through a stable permutation, :meth:`permute`), so code must never assume fluid particles come first.
``pid`` is a stable particle id that survives reordering, creation and removal (ids are never reused).

Creation and removal without reallocation (the virtual wave maker): the set has a fixed ``capacity``
sized by whoever builds it (the wave maker computes an upper bound of what it can create); kernels
append with :meth:`init_particle` at ``n + k``; a particle is removed by setting its kind to ``GONE``,
and the next neighbour sort moves every GONE particle behind the live ones and shortens ``n``
(:meth:`tisph.neighbors.NeighborGrid.update`), so removal costs nothing extra and the lists stay right.

Glossary (DESIGN/STYLE): x position, v velocity, a last acceleration (v^{n+1}-v^n)/dt, p pressure,
rho numerical density <rho>_i = sum_j m_j W_ij, m mass, kind (:class:`tisph.kinds.Kind`),
d / nw wall distance and unit normal from the fluid into the solid (WALL only), body (moving-wall id),
surface 1 for free-surface particles (Dirichlet), row = PPE unknown index of a fluid particle or -1,
cell = wave-maker slot (row * 3 + column) of a VWM particle or -1.
"""

import numpy as np
import taichi as ti

from .. import backend
from ..kinds import FLUID


@ti.data_oriented
class ParticleSet:
    VEC_FIELDS = ("x", "v", "a", "nw")
    SCALAR_FIELDS = ("p", "rho", "m", "d")
    INT_FIELDS = ("kind", "body", "surface", "pid", "row", "nbr_count", "cell")

    def __init__(self, capacity: int):
        if capacity <= 0:
            raise ValueError("ParticleSet capacity must be positive")
        f = backend.float_type()
        self.capacity = int(capacity)
        self.n = 0
        self.next_pid = 0
        for name in self.VEC_FIELDS:
            setattr(self, name, ti.Vector.field(3, dtype=f, shape=self.capacity))
        for name in self.SCALAR_FIELDS:
            setattr(self, name, ti.field(dtype=f, shape=self.capacity))
        for name in self.INT_FIELDS:
            setattr(self, name, ti.field(dtype=ti.i32, shape=self.capacity))
        self._vec_list = [getattr(self, nm) for nm in self.VEC_FIELDS]
        self._scalar_list = [getattr(self, nm) for nm in self.SCALAR_FIELDS]
        self._int_list = [getattr(self, nm) for nm in self.INT_FIELDS]
        self._tmp_vec = ti.Vector.field(3, dtype=f, shape=self.capacity)
        self._tmp_scalar = ti.field(dtype=f, shape=self.capacity)
        self._tmp_int = ti.field(dtype=ti.i32, shape=self.capacity)

    # ----------------------------------------------------------------- creation
    def add(self, x: np.ndarray, kind: int, m: float, v: np.ndarray | None = None,
            d: np.ndarray | None = None, nw: np.ndarray | None = None, body: int = -1) -> slice:
        """Append particles (host arrays); returns the slice of live indices they occupy."""
        x = np.ascontiguousarray(x, dtype=np.float64).reshape(-1, 3)
        k = len(x)
        if self.n + k > self.capacity:
            raise ValueError(f"ParticleSet capacity {self.capacity} exceeded (need {self.n + k})")
        sl = slice(self.n, self.n + k)
        cols = self.to_numpy()
        cols["x"][sl] = x
        cols["v"][sl] = 0.0 if v is None else np.asarray(v, dtype=np.float64).reshape(-1, 3)
        cols["a"][sl] = 0.0
        cols["nw"][sl] = 0.0 if nw is None else np.asarray(nw, dtype=np.float64).reshape(-1, 3)
        cols["d"][sl] = 0.0 if d is None else np.asarray(d, dtype=np.float64).reshape(-1)
        cols["p"][sl] = 0.0
        cols["rho"][sl] = 0.0
        cols["m"][sl] = m
        cols["kind"][sl] = kind
        cols["body"][sl] = body
        cols["surface"][sl] = 0
        cols["pid"][sl] = np.arange(self.next_pid, self.next_pid + k)
        cols["row"][sl] = -1
        cols["nbr_count"][sl] = 0
        cols["cell"][sl] = -1
        self.n += k
        self.next_pid += k
        self.from_numpy(cols)
        return sl

    @ti.func
    def init_particle(self, i, x, v, kind, m, cell, pid):
        """Fill slot i (a kernel appending at n + k; the caller counts and raises n)."""
        self.x[i] = x
        self.v[i] = v
        self.a[i] = ti.Vector([0.0, 0.0, 0.0])
        self.nw[i] = ti.Vector([0.0, 0.0, 0.0])
        self.p[i] = 0.0
        self.rho[i] = 0.0
        self.m[i] = m
        self.d[i] = 0.0
        self.kind[i] = kind
        self.body[i] = -1
        self.surface[i] = 0
        self.pid[i] = pid
        self.row[i] = -1
        self.nbr_count[i] = 0
        self.cell[i] = cell

    # ----------------------------------------------------------------- host views
    def to_numpy(self, names=None) -> dict:
        names = names or (self.VEC_FIELDS + self.SCALAR_FIELDS + self.INT_FIELDS)
        return {name: getattr(self, name).to_numpy() for name in names}

    def live(self, name: str) -> np.ndarray:
        """Host copy of one property for the live particles."""
        return getattr(self, name).to_numpy()[: self.n]

    def from_numpy(self, cols: dict):
        for name, arr in cols.items():
            getattr(self, name).from_numpy(arr)

    def count(self, kind: int) -> int:
        return int(np.count_nonzero(self.live("kind") == kind))

    def n_fluid(self) -> int:
        return self.count(FLUID)

    # ----------------------------------------------------------------- reordering
    def permute(self, new_index):
        """Move particle i to position new_index[i] (a permutation of 0..n-1, a Taichi field)."""
        self._permute_all(new_index, self.n)

    @ti.kernel
    def _permute_all(self, new_index: ti.template(), n: ti.i32):
        for f in ti.static(self._vec_list):
            for i in range(n):
                self._tmp_vec[new_index[i]] = f[i]
            for i in range(n):
                f[i] = self._tmp_vec[i]
        for f in ti.static(self._scalar_list):
            for i in range(n):
                self._tmp_scalar[new_index[i]] = f[i]
            for i in range(n):
                f[i] = self._tmp_scalar[i]
        for f in ti.static(self._int_list):
            for i in range(n):
                self._tmp_int[new_index[i]] = f[i]
            for i in range(n):
                f[i] = self._tmp_int[i]

    def nbytes_per_particle(self) -> float:
        per = 3 * 8 * (len(self.VEC_FIELDS) + 1) + 8 * (len(self.SCALAR_FIELDS) + 1) \
            + 4 * (len(self.INT_FIELDS) + 1)
        if backend.settings()["precision"] == "f32":
            per = 3 * 4 * (len(self.VEC_FIELDS) + 1) + 4 * (len(self.SCALAR_FIELDS) + 1) \
                + 4 * (len(self.INT_FIELDS) + 1)
        return float(per)
