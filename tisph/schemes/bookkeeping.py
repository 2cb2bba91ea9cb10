"""Per-step bookkeeping of the fluid: particles that leave the domain box, and the fluid's energy and momentum."""
import numpy as np
import taichi as ti

from .. import backend
from ..errors import StepFailure
from ..kinds import FLUID, OUT


@ti.data_oriented
class FluidBookkeeping:
    def __init__(self, ps, grid, prm):
        self.ps, self.grid, self.prm = ps, grid, prm
        self.g = ti.Vector(list(prm.gravity), dt=backend.float_type())
        self.n_removed = 0                                     # fluid particles flagged OUT
        self.n_fluid0 = ps.n_fluid() if ps.n else 0

    @ti.kernel
    def _flag_outside(self, n: ti.i32, lo: ti.types.vector(3, float), hi: ti.types.vector(3, float)) -> ti.i32:
        """Flag fluid particles outside the grid box OUT (frozen where they left; no kernel sums them)."""
        cnt = 0
        for i in range(n):
            if self.ps.kind[i] == FLUID:
                out = 0
                for d in ti.static(range(3)):
                    xd = self.ps.x[i][d]
                    if xd < lo[d] or xd > hi[d] or xd != xd:
                        out = 1
                if out == 1:
                    self.ps.kind[i] = OUT
                    self.ps.v[i] = ti.Vector([0.0, 0.0, 0.0])
                    self.ps.p[i] = 0.0
                    cnt += 1
        return cnt

    def handle_out_of_grid(self, t: float):
        """After the neighbour sort: particles outside the grid box are removed (``lost_particles = remove``,
        up to ``lost_fraction_max`` of the fluid) or stop the run, naming where one of them went."""
        grid, prm = self.grid, self.prm
        if grid.n_out_of_grid == 0:
            return
        lo, hi = grid.lo_np, grid.lo_np + grid.dims_np * grid.cell
        if prm.lost_particles == "remove":
            k = self._flag_outside(self.ps.n, ti.Vector(lo.tolist()), ti.Vector(hi.tolist()))
            self.n_removed += int(k)
            if self.n_removed > prm.lost_fraction_max * max(1, self.n_fluid0):
                raise StepFailure(f"{self.n_removed} fluid particles left the domain box by t = {t:.6g} s, "
                                  f"more than lost_fraction_max = {prm.lost_fraction_max:g} of the fluid")
            return
        x = self.ps.x.to_numpy()[: self.ps.n]
        v = self.ps.v.to_numpy()[: self.ps.n]
        out = np.nonzero(np.any((x < lo) | (x > hi), axis=1))[0]
        where = ""
        if len(out):
            k = out[0]
            where = (f"; e.g. at x = ({x[k, 0]:.3f}, {x[k, 1]:.3f}, {x[k, 2]:.3f}) m with "
                     f"v = ({v[k, 0]:.2f}, {v[k, 1]:.2f}, {v[k, 2]:.2f}) m/s")
        raise StepFailure(f"{grid.n_out_of_grid} particles left the domain box at t = {t:.6g} s "
                          f"(the flow is unstable or the box is too small){where}")

    @ti.kernel
    def fluid_totals(self, n: ti.i32) -> ti.types.vector(5, float):
        """The fluid's kinetic and potential energy (J), sum m v^2/2 and -sum m g.x, and its momentum sum m v
        (kg m/s): the stability and conservation diagnostics."""
        ke = 0.0
        pe = 0.0
        px = 0.0
        py = 0.0
        pz = 0.0
        for i in range(n):
            if self.ps.kind[i] == FLUID:
                m = self.ps.m[i]
                v = self.ps.v[i]
                ke += 0.5 * m * v.norm_sqr()
                pe -= m * self.g.dot(self.ps.x[i])
                px += m * v[0]
                py += m * v[1]
                pz += m * v[2]
        return ti.Vector([ke, pe, px, py, pz])
