"""Probes sampled into probes.csv.

Pressure probe: normalised (Shepard) SPH interpolation at the probe point over fluid particles and wall
particles with their SGFGP-mapped pressure (3.13) (only walls inside some fluid support carry one). On a wall surface this is the wall pressure a sensor
reads: fluid above and wall particles below carry the same Neumann-consistent field.
"""

import numpy as np
import taichi as ti

from .. import backend
from ..kernels import cubic_w
from ..kinds import FLUID, WALL


@ti.data_oriented
class PressureProbes:
    def __init__(self, ps, grid, h, points):
        self.ps, self.grid, self.h = ps, grid, float(h)
        self.n = len(points)
        f = backend.float_type()
        self.pts = ti.Vector.field(3, dtype=f, shape=max(1, self.n))
        self.val = ti.field(dtype=f, shape=max(1, self.n))
        if self.n:
            self.pts.from_numpy(np.asarray(points, dtype=np.float64).reshape(-1, 3))

    @ti.kernel
    def _sample(self, m: ti.i32):
        h = self.h
        for q in range(m):
            xq = self.pts[q]
            c = self.grid.cell_of(xq)
            sw = 0.0
            sp = 0.0
            for dx in ti.static(range(-self.grid.R, self.grid.R + 1)):
                for dy in ti.static(range(-self.grid.R, self.grid.R + 1)):
                    rng = self.grid.column_range(c, dx, dy)
                    for k in range(rng[0], rng[1]):
                        kk = self.ps.kind[k]
                        if kk == FLUID or (kk == WALL and self.grid.active[k] == 1):
                            r = (xq - self.ps.x[k]).norm()
                            if r < 2.0 * h:
                                w = cubic_w(r, h)
                                sw += w
                                sp += w * self.ps.p[k]
            v = 0.0
            if sw > 0:
                v = sp / sw
            self.val[q] = v

    def sample(self) -> np.ndarray:
        if not self.n:
            return np.zeros(0)
        self._sample(self.n)
        return self.val.to_numpy()[: self.n].copy()
