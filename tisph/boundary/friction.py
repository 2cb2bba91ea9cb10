"""Turbulent wall friction on slip walls (``wall_friction = "werner_wengle"``): an LES wall model.

The shear stress tau_w = rho0 u_tau^2 against the slip velocity u_t of a fluid particle relative to the wall
follows the power-law wall function of Werner & Wengle (1991): u+ = 8.3 y+^(1/7) above y+ = 11.81 and u+ = y+
below, at the particle's distance y from the surface (at least d0/4).
"""
import taichi as ti

from ..kernels import cubic_w
from ..kinds import WALL


@ti.data_oriented
class WallFriction:
    def __init__(self, ps, prm, walls, bodies):
        self.ps, self.walls, self.bodies = ps, walls, bodies
        self.nu = float(prm.nu)
        self.d0 = float(prm.d0)
        self.h = prm.h
        self.quarter_d0 = 0.25 * prm.d0

    @ti.func
    def acceleration(self, i, j, xij, r):
        """Acceleration of fluid particle i by the wall shear on wall particle j's piece of surface.

        Each wall particle of the first layer (surface distance d_j < d0) stands for d0^2 of wall surface (on
        average for any orientation of the surface against the lattice) and hands its force to the fluid
        neighbours in proportion to V_i W(X_J - x_i), X_J its surface point (the marker), normalised by their
        sum ``wsw`` over the marker's support, but by no less than ``film_sum``, the sum of one lattice layer
        d0/2 above the wall: so a fluid column and a one-layer film alike receive tau_w per unit area, and a
        lone droplet only the share of the surface it covers."""
        # one branch (a first-layer wall neighbour), the rest selects: the neighbour loop that calls this
        # mispredicts nested branches on the neighbour's kind and depth (docs/performance.md)
        acc = ti.Vector([0.0, 0.0, 0.0])
        if (self.ps.kind[j] == WALL) & (self.ps.d[j] < self.d0):
            nn = self.ps.nw[j]
            rel = self.ps.v[i] - self.bodies.velocity(j)
            ut = rel - rel.dot(nn) * nn
            u = ut.norm()
            y = ti.max(-xij.dot(nn) - self.ps.d[j], self.quarter_d0)
            # viscous sublayer below y+ = 11.81 (u y = 139.5 nu, 8.3^(7/3)), the power law above it, whose
            # (u / 8.3)^(7/4) (nu / y)^(1/4) comes from square roots (two pow calls cost 50 ns a pair)
            a = u / 8.3
            ra = ti.sqrt(a)
            ut2 = ti.select(u * y > 139.5 * self.nu, a * ra * ti.sqrt(ra) * ti.sqrt(ti.sqrt(self.nu / y)),
                            self.nu * u / y)
            rJ = (self.walls.marker(j) - self.ps.x[i]).norm()
            wgt = self.d0 * self.d0 * cubic_w(rJ, self.h) / ti.max(self.walls.wsw[j], self.walls.film_sum)
            acc = -ti.select(u > 1e-9, wgt * ut2 / ti.max(u, 1e-9), 0.0) * ut
        return acc
