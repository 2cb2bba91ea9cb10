"""Probes sampled into probes.csv (SI units): wall pressure sensors, water-level gauges, velocity probes.

* ``pressure`` (Pa) at a point in the fluid (no ``normal``): normalised (Shepard) SPH interpolation over
  fluid particles, wall particles with their SGFGP-mapped pressure (3.13) (only walls inside some
  fluid support carry one) and wave-maker cells with theirs.
  A **wall sensor** (a ``normal`` given: the wall's outward normal seen from the fluid; a point, or a disk of
  ``radius``) reads the pressure at the wall surface itself with the SGFGP mapping (3.13): the fluid
  pressures within 2h carried to the sensor point with the Neumann vector f of the nearest wall particle,
  p(X) = sum_k W_k (p_k + rho0 f.(X - x_k)) / sum_k W_k. Interpolating the wall particles instead would mix
  in values extrapolated up to 3 layers deep into the wall, which during an impact (large f) overshoots.
  A disk is averaged over 19 points on a sunflower spiral (equal area per point); a sensor face smaller
  than the particle spacing is a point.
* ``elevation`` (m): free-surface height z_s at (x, y): the fluid fraction phi(z) = sum_j V_j W(x - x_j)
  over fluid particles is sampled every d0/4 along the vertical from ``z_range[0]`` to ``z_range[1]``;
  z_s is the highest upward crossing of phi = 1/2 (linear between samples), z_range[0] when the column is
  dry. phi = 1/2 on a flat surface at the particles' top face, and an isolated droplet has phi <= 0.18,
  so spray above the surface is not read as water. With ``layer = "bed"`` z_s is the first crossing above
  the water standing on the bed instead (its lowest wet sample within 2h of the bed), not a sheet above an
  air gap (under a lid).
  The column name carries the height; a case may report depth h = z_s - z_bed in its metrics.
* ``velocity`` (m/s): Shepard interpolation of the fluid velocity; three columns NAME_u, NAME_v, NAME_w.
"""

import math

import numpy as np
import taichi as ti

from .. import backend
from ..kernels import cubic_w
from ..kinds import FLUID, VWM, WALL
from ..sph.density import surface_height  # noqa: F401  (probes read levels with it)

KINDS = ("pressure", "elevation", "velocity")      # sampled here; the others elsewhere in the simulation
ALL_KINDS = KINDS + ("box", "runup", "inundation", "vwm_recorder")


def disk_points(center, normal, radius, n=19):
    """n points of equal area on the disk (Vogel's sunflower spiral), centre first."""
    c = np.asarray(center, float)
    if radius <= 0:
        return c[None, :]
    nn = np.asarray(normal, float)
    nn = nn / np.linalg.norm(nn)
    a = np.array([1.0, 0.0, 0.0]) if abs(nn[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(nn, a)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(nn, e1)
    k = np.arange(n)
    r = radius * np.sqrt((k + 0.5) / n)
    th = k * math.pi * (3.0 - math.sqrt(5.0))
    return c + r[:, None] * (np.cos(th)[:, None] * e1 + np.sin(th)[:, None] * e2)


@ti.data_oriented
class ProbeSet:
    """All probes of a case, sampled by one kernel over their sample points."""

    def __init__(self, ps, grid, h, d0, rho0, probes, walls=None, points=None):
        self.ps, self.grid, self.h, self.rho0 = ps, grid, float(h), float(rho0)
        self.walls = walls                 # SGFGP walls: their Neumann vector f(k, j) carries pressures to sensors
        self.has_walls = walls is not None
        self.probes = list(probes)
        pts, self.slices = [], []
        start = 0
        for pr in self.probes:
            if pr.kind not in KINDS:
                raise ValueError(f"probe {pr.name}: unknown kind {pr.kind!r} (valid: {', '.join(ALL_KINDS)})")
            if pr.kind == "pressure":
                if pr.radius > 0 and pr.normal is None:
                    raise ValueError(f"probe {pr.name}: a disk sensor needs its normal")
                q = disk_points(pr.point, pr.normal, pr.radius)
            elif pr.kind == "velocity":
                q = np.asarray(pr.point, float)[None, :]
            else:
                if pr.z_range is None:
                    raise ValueError(f"probe {pr.name}: an elevation gauge needs z_range = (z_bed, z_top)")
                if pr.layer not in ("top", "bed"):
                    raise ValueError(f"probe {pr.name}: layer must be 'top' or 'bed' (got {pr.layer!r})")
                z0, z1 = (float(v) for v in pr.z_range)
                if not z1 > z0:
                    raise ValueError(f"probe {pr.name}: z_range must increase")
                nz = int(math.ceil((z1 - z0) / (0.25 * d0))) + 1
                zz = np.linspace(z0, z1, nz)
                q = np.column_stack([np.full(nz, pr.point[0]), np.full(nz, pr.point[1]), zz])
            pts.append(q)
            self.slices.append(slice(start, start + len(q)))
            start += len(q)
        self.raw = slice(start, start)
        if points is not None:                 # raw sample points (wave-maker recorder): see sample_raw
            q = np.asarray(points, float).reshape(-1, 3)
            pts.append(q)
            self.raw = slice(start, start + len(q))
            start += len(q)
        self.m = start
        f = backend.float_type()
        self.pts = ti.Vector.field(3, dtype=f, shape=max(1, self.m))
        self.pval = ti.field(dtype=f, shape=max(1, self.m))
        self.phi = ti.field(dtype=f, shape=max(1, self.m))
        self.vel = ti.Vector.field(3, dtype=f, shape=max(1, self.m))
        self.wallmode = ti.field(dtype=ti.i32, shape=max(1, self.m))
        wm = np.zeros(max(1, self.m), dtype=np.int32)
        for pr, sl in zip(self.probes, self.slices):
            if pr.kind == "pressure" and pr.normal is not None and walls is not None:
                wm[sl] = 1
        self.wallmode.from_numpy(wm)
        allpts = np.concatenate(pts).astype(np.float64) if pts else np.zeros((0, 3))
        self.z = allpts[:, 2].copy()
        if self.m:
            self.pts.from_numpy(allpts)
        self.columns = []
        for pr in self.probes:
            if pr.kind == "velocity":
                self.columns += [f"{pr.name}_u", f"{pr.name}_v", f"{pr.name}_w"]
            else:
                self.columns.append(pr.name)

    @ti.func
    def _near(self, k, xqk, r, acc: ti.template()):
        """Particle k's kernel weight at the point: pressure (fluid and wall particles with fluid in reach),
        velocity and fluid fraction (fluid only)."""
        kk = self.ps.kind[k]
        if kk == FLUID or ((kk == WALL or kk == VWM) and self.grid.active[k] == 1):
            if r < 2.0 * self.h:
                w = cubic_w(r, self.h)
                acc.sw += w
                acc.sp += w * self.ps.p[k]
                if kk == FLUID:
                    acc.swf += w
                    acc.sv += w * self.ps.v[k]
                    acc.phi += self.ps.m[k] / self.rho0 * w

    @ti.func
    def _nearest_wall(self, k, xqk, r, acc: ti.template()):
        if self.ps.kind[k] == WALL and self.grid.active[k] == 1:
            r2 = xqk.norm_sqr()
            if r2 < acc.best:
                acc.best = r2
                acc.jn = k

    @ti.func
    def _on_wall(self, k, xqk, r, acc: ti.template()):
        if self.ps.kind[k] == FLUID:
            if r < 2.0 * self.h:
                fJ = self.walls.neumann(k, acc.jn)
                acc.s2 += cubic_w(r, self.h) * (self.ps.p[k] + self.rho0 * fJ.dot(xqk))

    @ti.kernel
    def _sample(self, m: ti.i32):
        h = self.h
        for q in range(m):
            xq = self.pts[q]
            acc = ti.Struct(sw=0.0, sp=0.0, swf=0.0, phi=0.0, sv=ti.Vector([0.0, 0.0, 0.0]))
            self.grid.for_each_point_neighbor(xq, self._near, acc)
            sw, sp, swf, phi, sv = acc.sw, acc.sp, acc.swf, acc.phi, acc.sv
            pq = sp / sw if sw > 0 else 0.0
            if self.wallmode[q] == 1:
                # a sensor on a wall: fluid pressures carried to the sensor point with the Neumann vector
                # of the nearest wall particle, p(X) = <p_k + rho0 f.(X - x_k)> (3.13) at the surface itself
                near = ti.Struct(best=4.0 * h * h, jn=-1, s2=0.0)
                self.grid.for_each_point_neighbor(xq, self._nearest_wall, near)
                pq = 0.0
                if ti.static(self.has_walls):
                    if near.jn >= 0 and swf > 0:
                        self.grid.for_each_point_neighbor(xq, self._on_wall, near)
                        pq = near.s2 / swf
            self.pval[q] = pq
            self.vel[q] = sv / swf if swf > 0 else ti.Vector([0.0, 0.0, 0.0])
            self.phi[q] = phi

    def sample_raw(self):
        """(pressure, velocity, fluid fraction) at the raw points given as ``points``."""
        self._sample(self.m)
        sl = self.raw
        return self.pval.to_numpy()[sl], self.vel.to_numpy()[sl], self.phi.to_numpy()[sl]

    def sample(self) -> np.ndarray:
        """One row of probes.csv (in ``columns`` order)."""
        if not self.probes:
            return np.zeros(0)
        self._sample(self.m)
        pv, phi, vel = self.pval.to_numpy(), self.phi.to_numpy(), self.vel.to_numpy()
        row = []
        for pr, sl in zip(self.probes, self.slices):
            if pr.kind == "pressure":
                row.append(float(np.mean(pv[sl])))
            elif pr.kind == "velocity":
                row += [float(v) for v in vel[sl][0]]
            else:
                row.append(surface_height(self.z[sl], phi[sl], layer=pr.layer, bed_gap=2.0 * self.h))
        return np.array(row)
