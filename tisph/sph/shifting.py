"""Particle shifting (Skillen et al. 2013): dr = -A h |v| dt grad C for fluid particles off the free surface.

A = ``shifting`` for all fluid (0 = off); a wave maker of version 1 raises A in its transition layers, whose
prescribed pressure gives no restoring force against clustering. The shift per step is capped at
``shifting_max`` d0. grad C is the colour gradient over fluid, cell and wetted wall neighbours, taken by the
density sum at the step's start (:mod:`tisph.sph.density`); it is zero on the free surface.
"""
import taichi as ti

from .. import backend


@ti.data_oriented
class Shifting:
    def __init__(self, ps, prm, layer_coefficient: float = 0.0):
        """``layer_coefficient``: the largest A a wave maker asks for in its layers (0: none)."""
        f = backend.float_type()
        self.ps = ps
        self.a = float(prm.shifting)
        self.on = self.a > 0.0 or float(layer_coefficient) > 0.0
        self.h = prm.h
        self.cap = float(prm.shifting_max) * prm.d0
        if self.on:
            self.coefficient = ti.field(dtype=f, shape=ps.capacity)   # A per fluid particle (reset each step)
            self.gradc = ti.Vector.field(3, dtype=f, shape=ps.capacity)
            self.coefficient.fill(self.a)

    def reset(self):
        """A back to the global value (before the wave makers raise it in their layers)."""
        if self.on:
            self.coefficient.fill(self.a)

    @ti.func
    def displacement(self, i, dt):
        """The shift of fluid particle i over the step, down the concentration gradient, and its length:
        (dx, dy, dz, |d|)."""
        ds = -self.coefficient[i] * self.h * self.ps.v[i].norm() * dt * self.gradc[i]
        dn = ds.norm()
        if dn > self.cap:
            ds *= self.cap / dn
            dn = self.cap
        return ti.Vector([ds[0], ds[1], ds[2], dn])
