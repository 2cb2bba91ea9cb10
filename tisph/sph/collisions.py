"""Pair collisions of fluid particles (MPS style).

Two fluid particles closer than ``collision_distance`` d0 that approach each other lose their relative normal
speed (restitution 0): each takes half of it, which conserves momentum and only removes kinetic energy. On a
lattice (nearest neighbour d0) it never acts. It resists *pairing* (two particles closing to 0.3-0.6 d0 with
one pressure between them, which the difference gradient cannot separate). A collision must not throw a
particle into a wall: for a particle whose velocity a collision changed, the step's displacement uses that
velocity limited by the wall guard (:mod:`tisph.boundary.guard`), while the velocity itself is left to the next
step's guard (a jet at 5 m/s into a box's corner or onto a block's edge put 1-11 particles behind the wall
surface at d0 = 0.01 without it, `tests/regression/test_jets.py`; limiting the velocity as well moved the dam
break's sensor-2 peak from 3.1 to 3.8 at d0 = 0.01).
"""
import taichi as ti

from ..kinds import FLUID


@ti.data_oriented
class PairCollisions:
    def __init__(self, ps, grid, prm, dt_f, scratch, guard):
        """``scratch``: a vector field of the particle capacity the kernel may overwrite (the predictor's v*,
        no longer needed after the correction); after :meth:`apply` it holds each fluid particle's velocity for
        the step's displacement. ``guard``: the scheme's :class:`tisph.boundary.WallGuard`."""
        self.ps, self.grid, self.dt_f, self.vc, self.guard = ps, grid, dt_f, scratch, guard
        self.h = prm.h
        self.r = float(prm.collision_distance) * prm.d0
        self.on = self.r > 0.0

    @ti.func
    def _pair(self, i, j, acc: ti.template()):
        if self.ps.kind[j] == FLUID:
            xij = self.ps.x[i] - self.ps.x[j]
            r = xij.norm()
            if r < self.r and r > 1e-12 * self.h:
                nn = xij / r
                un = (self.ps.v[i] - self.ps.v[j]).dot(nn)
                if un < 0.0:
                    acc.dv -= 0.5 * un * nn

    @ti.kernel
    def apply(self, n: ti.i32):
        dt = self.dt_f[None]
        for k in range(self.grid.n_fluid()):          # the fluid list: balanced over the threads
            i = self.grid.fluid[k]
            if self.ps.kind[i] == FLUID:
                acc = ti.Struct(dv=ti.Vector([0.0, 0.0, 0.0]))
                self.grid.for_each_neighbor(i, self._pair, acc)
                self.vc[i] = self.ps.v[i] + acc.dv
        for k in range(self.grid.n_fluid()):
            i = self.grid.fluid[k]
            if self.ps.kind[i] == FLUID:
                vc = self.vc[i]
                moved = (vc - self.ps.v[i]).norm() > 0.0
                self.ps.a[i] += (vc - self.ps.v[i]) / dt
                self.ps.v[i] = vc
                if moved:
                    self.vc[i] = self.guard.limit(i, vc)     # the velocity this step's displacement uses
