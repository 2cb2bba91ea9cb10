"""Numerical density and the neighbour-count free surface (thesis 2.46, 3.1.1), with the free-surface value.

<rho>_i = sum_j m_j W_ij over all kinds (2.46). A fluid particle with fewer than ``n_fs`` neighbours (self
included; fluid, cells and wet wall particles) is a Dirichlet row of the PPE. Dry wall particles (above the
water line) do not count: counting them, as a literal reading of 3.1.1 does, makes the top fluid particles
next to a wall interior rows, and the level-0 closure then extrapolates hydrostatic pressure into the dry
wall (twice the correct pressure in the corner particles, 0.5 % error in the whole column at d0 = 0.02).
A particle with fewer than ``N_FLUID_MIN`` fluid neighbours (a droplet against a wall, a film thinner than
d0 among wall and wave-maker particles) is Dirichlet as well: its PPE rows would have no Dirichlet neighbour.

Free-surface value: p = 0 at surface-particle *centres* puts the free surface d0/2 too low and costs
rho0 g d0/2 everywhere below. The Dirichlet value is the one the momentum equation gives a distance delta =
``surface_offset`` d0 inside the surface: p_s = rho0 delta max(0, -(g - a_i).n_i), n_i the outward unit
normal from the kernel colour gradient over fluid and wet wall neighbours (dry walls left out, so that a
corner particle sees the same half-space of air as one in the middle), a_i the particle's last acceleration
(zero in hydrostatics, about g in free fall, so splashes get p_s ~ 0), capped at 4 rho0 |g| delta and 0
where the normal is undefined.
"""
import numpy as np
import taichi as ti

from .. import backend
from ..kernels import cubic_dwdr, cubic_w
from ..kinds import FLUID, WALL

# fewer fluid neighbours than half the 16 of a particle in a tank's corner: a pocket among wall and wave-maker
# particles, whose PPE rows have no Dirichlet neighbour (its pressure is undetermined; it ran away to -50 kPa
# in 1 cm of water beside a wave maker in outflow); such particles are surface rows
N_FLUID_MIN = 8


@ti.data_oriented
class DensityAndSurface:
    def __init__(self, ps, grid, prm, walls, shifting):
        self.ps, self.grid, self.walls, self.shifting = ps, grid, walls, shifting
        self.h = prm.h
        self.rho0 = prm.rho0
        self.g = ti.Vector(list(prm.gravity), dt=backend.float_type())
        self.gnorm = float(prm.g)
        self.n_fs = prm.n_fs_value()
        self.delta = prm.surface_offset * prm.d0

    @ti.func
    def _sum(self, i, j, acc: ti.template()):
        """Neighbour j's share of the density, the neighbour counts and the colour gradient of particle i."""
        h = self.h
        xij = self.ps.x[i] - self.ps.x[j]
        r = xij.norm()
        kj = self.ps.kind[j]
        acc.rho += self.ps.m[j] * cubic_w(r, h)
        # selects, not branches, on the neighbour's kind (a neighbour loop mispredicts them; docs/performance.md)
        acc.nfl += ti.select(kj == FLUID, 1, 0)
        counts = (kj != WALL) | (self.walls.wet[j] == 1)
        acc.count += ti.select(counts, 1, 0)
        acc.c += ti.select(counts & (r > 1e-12 * h),
                           self.ps.m[j] / self.rho0 * cubic_dwdr(r, h) / ti.max(r, 1e-12 * h), 0.0) * xij

    @ti.kernel
    def update(self, n: ti.i32):
        h = self.h
        for i in range(n):
            if self.ps.kind[i] != FLUID:
                self.ps.surface[i] = 0
        for k in range(self.grid.n_fluid()):          # the fluid list: balanced over the threads
            i = self.grid.fluid[k]
            acc = ti.Struct(rho=self.ps.m[i] * cubic_w(0.0, h), c=ti.Vector([0.0, 0.0, 0.0]), count=1, nfl=0)
            self.grid.for_each_neighbor(i, self._sum, acc)
            rho, c, count, nfl = acc.rho, acc.c, acc.count, acc.nfl
            self.ps.rho[i] = rho
            if self.ps.kind[i] == FLUID:
                surf = 0
                if count < self.n_fs or nfl < N_FLUID_MIN:
                    surf = 1
                self.ps.surface[i] = surf
                if ti.static(self.shifting.on):
                    # grad C over fluid, cell and wetted wall neighbours; none on the free surface (the
                    # layer-I known rows of version 1 are flagged later and keep theirs)
                    self.shifting.gradc[i] = c * (1 - surf)
                if surf == 1:
                    ps_val = 0.0
                    cn = c.norm()
                    if ti.static(self.delta > 0) and cn * h > 0.05:
                        nout = -c / cn
                        fn = -(self.g - self.ps.a[i]).dot(nout)
                        ps_val = self.rho0 * self.delta * ti.min(ti.max(fn, 0.0), 4.0 * self.gnorm)
                    self.ps.p[i] = ps_val
            else:
                self.ps.surface[i] = 0


def surface_height(z, phi, threshold=0.5, layer="top", bed_gap=0.0):
    """Height where phi falls through ``threshold`` (water below, air above); z[0] when dry.

    ``layer = "top"``: the highest such crossing (the surface seen from above); ``"bed"``: the first one
    above the water standing on the bed, so that water separated from it by air (a sheet running along a
    lid) is not read as the level. The water stands on the bed when its lowest wet sample is within
    ``bed_gap`` of z[0] (phi is below 1 next to the bed, where the kernel reaches into the wall); otherwise
    the bed is dry and the result is z[0]."""
    wet = phi >= threshold
    if not wet.any():
        return float(z[0])
    if layer == "bed":
        k0 = int(np.nonzero(wet)[0][0])
        if z[k0] - z[0] > bed_gap + 1e-12:
            return float(z[0])
        dry = np.nonzero(~wet[k0:])[0]
        k = k0 + int(dry[0]) - 1 if len(dry) else len(z) - 1
    else:
        k = int(np.nonzero(wet)[0][-1])
    if k == len(z) - 1:
        return float(z[-1])
    f0, f1 = phi[k], phi[k + 1]
    s = (f0 - threshold) / (f0 - f1) if f0 != f1 else 0.0
    return float(z[k] + s * (z[k + 1] - z[k]))
