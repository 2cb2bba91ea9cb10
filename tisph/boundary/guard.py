"""The kinematic non-penetration guard.

The thesis' Neumann vector f = g - a_wall (3.6) assumes the fluid already moves with the wall, so nothing in
the PPE sees a particle drifting *into* a wall, and the relaxed density term is too weak to push it back at
coarse d0. After the pressure correction the guard limits the normal speed of a fluid particle toward each
wall neighbour's surface to what keeps it d0/4 off that surface at the end of the step (a resting lattice
sits at d0/2, so hydrostatics are unchanged). It removes only the speed that would penetrate, acts on the
particle that would penetrate and leaves the pressure to the PPE (docs/method.md has what else was tried).
"""
import taichi as ti

from ..kinds import WALL

GAP = 0.25     # the smallest distance to a wall surface after a step, in d0 (a resting lattice sits at 0.5)


@ti.data_oriented
class WallGuard:
    def __init__(self, ps, grid, prm, bodies, dt_f):
        self.ps, self.grid, self.bodies, self.dt_f = ps, grid, bodies, dt_f
        self.gap = GAP * prm.d0

    @ti.func
    def limit(self, i, vnew):
        """vnew with its normal speed toward each wall neighbour's surface limited. A wall neighbour that the
        particle is behind ((x_j - x_i).n_j <= 0: the far side of a part thinner than the kernel, or a wall
        particle shallower than one the particle has already passed) does not hold it: it would stop the
        particle moving away from that thin part."""
        acc = ti.Struct(v=vnew)
        self.grid.for_each_neighbor(i, self._wall, acc)
        return acc.v

    @ti.func
    def _wall(self, i, j, acc: ti.template()):
        if self.ps.kind[j] == WALL:
            dt = self.dt_f[None]
            nn = self.ps.nw[j]
            vw = self.bodies.velocity(j) + 0.5 * dt * self.bodies.acceleration(j)
            un = (acc.v - vw).dot(nn)
            if un > 0.0 and (self.ps.x[j] - self.ps.x[i]).dot(nn) > 0.0:
                gap = (self.ps.x[j] - self.ps.x[i]).dot(nn) - self.ps.d[j]
                lim = ti.max(gap - self.gap, 0.0) / dt
                if un > lim:
                    acc.v -= (un - lim) * nn
