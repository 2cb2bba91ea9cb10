"""Turbulent wall friction on slip walls (``wall_friction = "werner_wengle"``): an LES wall model.

The shear stress tau_w = rho0 u_tau^2 against the slip velocity u_t of a fluid particle relative to the wall
follows the power-law wall function of Werner & Wengle (1991): u+ = 8.3 y+^(1/7) above y+ = 11.81 and u+ = y+
below, at the particle's distance y from the surface (at least d0/4).
"""
import taichi as ti

from ..kernels import cubic_w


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
        acc = ti.Vector([0.0, 0.0, 0.0])
        if self.ps.d[j] < self.d0:
            nn = self.ps.nw[j]
            rel = self.ps.v[i] - self.bodies.velocity(j)
            ut = rel - rel.dot(nn) * nn
            u = ut.norm()
            if u > 1e-9:
                y = ti.max(-xij.dot(nn) - self.ps.d[j], self.quarter_d0)
                ut2 = self.nu * u / y                          # viscous sublayer, y+ <= 11.81
                if u * y > 139.5 * self.nu:                    # 8.3^(7/3): the power law beyond it
                    ut2 = ti.pow(u / 8.3, 1.75) * ti.pow(self.nu / y, 0.25)
                rJ = (self.walls.marker(j) - self.ps.x[i]).norm()
                wgt = self.d0 * self.d0 * cubic_w(rJ, self.h) / ti.max(self.walls.wsw[j], self.walls.film_sum)
                acc = -(wgt * ut2 / u) * ut
        return acc
