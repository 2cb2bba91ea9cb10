"""SGFGP walls (thesis 3.1-3.2): wall velocity, the non-homogeneous Neumann vector and the wall pressure.

Each wall particle j sits at x_j, a distance d_j behind the wall surface along its normal n_j (from the fluid
into the solid); its marker X_J = x_j - d_j n_j (3.9) lies on the surface. Per step:

* :meth:`SGFGPWalls.wall_velocity`: the Shepard mean of the fluid velocity at the marker, mapped to the wall
  particle as slip (3.10) or no-slip (3.11) relative to the wall's own velocity; the same sum marks the wall
  particle *wet* when the kernel weight of fluid plus solid at its marker is at least 0.75 (air below 1/4:
  a submerged marker sees 1.0 on flat walls, edges and corners alike, one level with the top fluid layer
  0.90, the first dry row 0.60), and sets the Neumann vector f_J = g - a_wall (3.6). Wave-maker cells
  (thesis chapter 4) are boundary particles with a prescribed velocity: f = g - a_cell, always wet.
* :meth:`SGFGPWalls.neumann`: f for the pair (fluid k, wall j), so that p_j = p_k + rho0 f.(x_j - x_k)
  (3.12); next to wave-maker cells it adds the projection's normal-velocity term ``follow`` (v_k - v_j).n / dt,
  which lets the fluid move with the cells instead of drifting into or away from them; its pull on lagging
  fluid is at most g.
* :meth:`SGFGPWalls.wall_pressure`: p_j = <p_k + rho0 f.(x_j - x_k)>_J, the kernel mean at the marker (3.13).
"""
import numpy as np
import taichi as ti

from .. import backend
from ..kernels import cubic_w, cubic_w_np
from ..kinds import FLUID, VWM, WALL


@ti.data_oriented
class SGFGPWalls:
    def __init__(self, ps, grid, prm, bodies, dt_f, follow: float = 0.0, cell_pressure: bool = False):
        """``follow``: the wave-maker cells' normal-velocity term (0: none); ``cell_pressure``: the cells carry
        the Level-0 pressure (wave maker version 1) instead of the level-0 closure."""
        f = backend.float_type()
        cap = ps.capacity
        self.ps, self.grid, self.bodies, self.dt_f = ps, grid, bodies, dt_f
        self.h = prm.h
        self.rho0 = prm.rho0
        self.g = ti.Vector(list(prm.gravity), dt=f)
        self.gnorm = float(prm.g)
        self.noslip = 1 if prm.wall_velocity == "no_slip" else 0
        self.follow = float(follow)
        self.cell_pressure = bool(cell_pressure)
        self.wet = ti.field(dtype=ti.i32, shape=cap)           # WALL: marker inside the fluid
        self.fw = ti.Vector.field(3, dtype=f, shape=cap)       # WALL, VWM: Neumann vector f_J (p_j - p_i = rho0 f.dx)
        self.friction = prm.wall_friction == "werner_wengle"
        self.film_sum = 0.0
        if self.friction:
            self.wsw = ti.field(dtype=f, shape=cap)            # WALL: fluid kernel sum at the marker (friction)
            # the kernel sum at a wall's surface of one lattice layer of fluid d0/2 above it (0.452 at h = 1.2
            # d0): a wall piece with at least this much fluid over it is fully covered
            ab = np.arange(-3, 4) * prm.d0
            rr = np.sqrt(ab[:, None] ** 2 + ab[None, :] ** 2 + (0.5 * prm.d0) ** 2)
            self.film_sum = float(np.sum(cubic_w_np(rr, prm.h)) * prm.d0 ** 3)

    @ti.func
    def marker(self, j):
        return self.ps.x[j] - self.ps.d[j] * self.ps.nw[j]          # (3.9)

    @ti.func
    def is_closure(self, kj):
        """A neighbour of this kind takes the level-0 closure: a wall, or a wave-maker cell of version 2."""
        return kj == WALL or (kj == VWM and not ti.static(self.cell_pressure))

    @ti.func
    def neumann(self, k, j):
        """Neumann vector f for fluid particle k and wall particle j, p_j = p_k + rho0 f.(x_j - x_k) (3.12)."""
        f = self.fw[j]
        if ti.static(self.follow > 0.0):
            if self.ps.kind[j] == VWM:
                nn = self.ps.nw[j]
                un = (self.ps.v[k] - self.ps.v[j]).dot(nn)
                # the push on fluid running into the cells is the projection's; the pull on fluid that lags
                # behind retreating cells is at most g (one cell's hydrostatic head between fluid and cells):
                # beyond it the pull is a tension, which in the Monai zone's 4 cm of water drove the pressure in
                # front of the cells to -10 kPa and threw particles out at 3 m/s
                f += ti.max(self.follow * un / self.dt_f[None], -self.gnorm) * nn
        return f

    @ti.func
    def _marker_velocity(self, j, k, acc: ti.template()):
        """Neighbour k's kernel weight at wall j's marker: fluid (with its velocity) or solid."""
        r = (acc.XJ - self.ps.x[k]).norm()
        w = self.ps.m[k] / self.rho0 * cubic_w(r, self.h)
        if self.ps.kind[k] == FLUID:
            acc.sw += w
            acc.sv += w * self.ps.v[k]
        else:
            acc.ss += w

    @ti.func
    def _marker_pressure(self, j, k, acc: ti.template()):
        """Fluid neighbour k's pressure carried to wall j with the Neumann gradient, weighted at the marker."""
        if self.ps.kind[k] == FLUID:
            w = cubic_w((acc.XJ - self.ps.x[k]).norm(), self.h)
            acc.sw += w
            acc.sp += w * (self.ps.p[k] + self.rho0 * self.neumann(k, j).dot(self.ps.x[j] - self.ps.x[k]))

    @ti.func
    def _near_pressure(self, k, xjk, r, acc: ti.template()):
        """The same around the wall particle itself (no fluid at the marker)."""
        if self.ps.kind[k] == FLUID:
            if r < 2.0 * self.h:
                w = cubic_w(r, self.h)
                acc.sw += w
                acc.sp += w * (self.ps.p[k] + self.rho0 * self.neumann(k, acc.j).dot(xjk))

    @ti.kernel
    def wall_velocity(self, n: ti.i32):
        for j in range(n):
            if self.ps.kind[j] == WALL and self.grid.active[j] == 0:
                self.wet[j] = 0
                self.ps.v[j] = self.bodies.velocity(j)
                self.fw[j] = self.g - self.bodies.acceleration(j)
            elif self.ps.kind[j] == VWM:
                # a wave-maker cell moves with the Level-0 velocity its maker gave it (ps.v, ps.a)
                self.fw[j] = self.g - self.ps.a[j]
                self.wet[j] = 1
        for k in range(self.grid.n_marked()):        # the active walls' list: balanced over the threads
            j = self.grid.marked[k]
            if self.ps.kind[j] == WALL:
                acc = ti.Struct(XJ=self.marker(j), sw=0.0, ss=0.0, sv=ti.Vector([0.0, 0.0, 0.0]))
                self.grid.for_each_neighbor(j, self._marker_velocity, acc)   # marker list (all kinds within 2h)
                sw, ss, sv = acc.sw, acc.ss, acc.sv
                # wet: the marker's support is filled by fluid and solid, not by air
                self.wet[j] = 1 if (sw + ss >= 0.75 and sw > 0.0) else 0
                if ti.static(self.friction):
                    self.wsw[j] = sw
                vb = self.bodies.velocity(j)
                vJ = vb
                if sw > 0:
                    vJ = sv / sw                                      # Shepard (3.2)-(3.3)
                nn = self.ps.nw[j]
                rel = vJ - vb
                tang = rel - rel.dot(nn) * nn
                self.fw[j] = self.g - self.bodies.acceleration(j)
                if ti.static(self.noslip == 1):
                    self.ps.v[j] = vb - tang                          # (3.11)
                else:
                    self.ps.v[j] = vb + tang                          # (3.10)

    @ti.kernel
    def wall_pressure(self, n: ti.i32):
        for j in range(n):
            if self.is_closure(self.ps.kind[j]) and self.grid.active[j] == 0:
                self.ps.p[j] = 0.0
        for k in range(self.grid.n_marked()):        # the active walls' list: balanced over the threads
            j = self.grid.marked[k]
            if self.is_closure(self.ps.kind[j]):
                # each fluid pressure carried to x_j with the Neumann gradient (3.13), weighted at the marker
                acc = ti.Struct(XJ=self.marker(j), j=j, sw=0.0, sp=0.0)
                self.grid.for_each_neighbor(j, self._marker_pressure, acc)
                if acc.sw == 0.0:
                    # no fluid at the marker (a crevice narrower than the lattice): carry the fluid
                    # pressures around the wall particle itself, still consistent with (3.12)
                    self.grid.for_each_point_neighbor(self.ps.x[j], self._near_pressure, acc)
                pj = 0.0
                if acc.sw > 0:
                    pj = acc.sp / acc.sw
                self.ps.p[j] = pj
