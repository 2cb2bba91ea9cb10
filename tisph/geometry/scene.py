"""Build a particle scene from a solid: fluid lattice outside it, wall band inside it."""
from __future__ import annotations

import math

import numpy as np

from ..scene import Scene
from .band import fluid_lattice, wall_band
from .solids import GeometryError, Union


class SignGrid:
    """Which points lie outside a solid (sdf > -1e-9), for the lost-fluid check at every probe sample.

    The solid's sdf is taken once, when first needed, at the centres of cells of size ``cell`` (at least d0,
    coarser where the box would need more than ``max_cells``) over [lo, hi], and of the eight half-size
    sub-cells of each cell a surface may cross. A point in a cell whose centre is farther from the surface
    than the cell's half-diagonal has the centre's sign, since the sdf is exact
    or a lower bound of the distance (CSG formulas, a mesh far from its box) and changes by at most the
    distance moved; only the points in the other cells get the exact sdf. A mesh's exact sdf (a winding
    number per point) cost 0.3 s a step for the 18,000 particles around the bunny at d0 = 0.01."""

    def __init__(self, solid, lo, hi, cell, max_cells=2_000_000):
        self.solid = solid
        self.lo = np.asarray(lo, float)
        ext = np.maximum(np.asarray(hi, float) - self.lo, 1e-12)
        cell = max(float(cell), float(np.prod(ext) / max_cells) ** (1.0 / 3.0))
        self.cell = cell
        self.n = np.maximum(1, np.ceil(ext / cell - 1e-9)).astype(np.int64)
        self.state = None
        # a union is outside where every part is: one grid per part, so that a point near the tank's walls
        # does not need the exact sdf of a mesh standing in the tank
        self.parts = ([SignGrid(q, lo, hi, cell, max_cells) for q in solid.parts] if isinstance(solid, Union)
                      else None)
        self._n_exact = 0

    @property
    def n_exact(self):
        """Exact sdf evaluations so far (for tests and profiling)."""
        return self._n_exact if self.parts is None else sum(g.n_exact for g in self.parts)

    def _states(self, centres, half):
        r = math.sqrt(3.0) * half * (1.0 + 1e-6)
        # the CSG formula alone (a lower bound of the distance inside a composite) is enough for the cells
        sdf = getattr(self.solid, "_sdf_only", self.solid.sdf)
        state = np.zeros(len(centres), np.int8)
        for k in range(0, len(centres), 200_000):
            v = sdf(centres[k:k + 200_000])
            state[k:k + 200_000] = np.where(v > r, 1, np.where(v < -r, -1, 0))
        return state

    def _build(self):
        ii = np.indices(self.n).reshape(3, -1).T
        state = self._states(self.lo + (ii + 0.5) * self.cell, 0.5 * self.cell)
        # the cells a surface crosses are split in 2 x 2 x 2: fluid particles half a spacing from a wall then
        # mostly fall in sub-cells clear of it
        near = np.nonzero(state == 0)[0]
        self.sub_id = np.full(len(state), -1, np.int32)
        self.sub_id[near] = np.arange(len(near))
        off = (np.indices((2, 2, 2)).reshape(3, -1).T + 0.5) * (0.5 * self.cell)
        sc = (self.lo + ii[near] * self.cell)[:, None, :] + off[None, :, :]
        self.sub_state = self._states(sc.reshape(-1, 3), 0.25 * self.cell).reshape(len(near), 8)
        self.state = state.reshape(tuple(self.n))
        self.sub_id = self.sub_id.reshape(tuple(self.n))

    def outside(self, x):
        if self.parts is not None:
            out = np.ones(len(x), bool)
            for g in self.parts:
                if np.any(out):
                    out[out] = g.outside(x[out])
            return out
        if self.state is None:
            self._build()
        f = (x - self.lo) / self.cell
        idx = np.clip(np.floor(f).astype(np.int64), 0, self.n - 1)
        st = self.state[idx[:, 0], idx[:, 1], idx[:, 2]]
        k = np.nonzero(st == 0)[0]
        if len(k):
            sub = np.clip(np.floor(2.0 * (f[k] - idx[k])).astype(np.int64), 0, 1)
            sid = self.sub_id[idx[k, 0], idx[k, 1], idx[k, 2]]
            st[k] = self.sub_state[sid, 4 * sub[:, 0] + 2 * sub[:, 1] + sub[:, 2]]
        out = st == 1
        near = st == 0
        if np.any(near):
            self._n_exact += int(near.sum())
            out[near] = self.solid.sdf(x[near]) > -1e-9
        return out


def band_thickness(d0: float, h_factor: float) -> float:
    """Wall band thickness behind the wetted surface: the kernel support 2h plus half a spacing, rounded up
    to whole lattice layers (3 layers at h = 1.2 d0)."""
    return math.ceil(2.0 * h_factor + 0.5) * d0


def solid_scene(solid, d0, h_factor, fill_lo, fill_hi, domain_lo, domain_hi, wet_box=None, fluid_keep=None):
    """Scene with fluid on the lattice of [fill_lo, fill_hi] outside ``solid`` and SGFGP walls in the band.

    ``domain_lo/hi`` bound every particle (neighbour grid); ``wet_box`` is the region the fluid can reach
    (the band only covers surfaces inside it); parts thinner than d0 get wall particles of their own
    (band.py). Returns (scene, band).
    """
    thick = band_thickness(d0, h_factor)
    fluid = fluid_lattice(solid, d0, fill_lo, fill_hi, fluid_keep)
    n_enclosed = fluid_lattice.last_removed
    band = wall_band(solid, d0, np.asarray(domain_lo, float), np.asarray(domain_hi, float), thick, wet_box)
    fluid = _without_thin(fluid, band, d0)    # lattice points next to a thin part are wall particles
    if len(fluid) == 0:
        raise GeometryError("no fluid particle lies outside the solids inside the fill box")
    dlo, dhi = np.asarray(domain_lo, float), np.asarray(domain_hi, float)
    signs = SignGrid(solid, dlo, dhi, d0)

    def region(x):
        inside = np.all((x >= dlo) & (x <= dhi), axis=1)
        out = np.zeros(len(x), bool)
        if np.any(inside):
            out[inside] = signs.outside(x[inside])
        return out

    sc = Scene(fluid, band.x, band.d, band.n, box_lo=dlo, box_hi=dhi, fluid_region=region)
    sc.notes["n_fluid_enclosed_removed"] = n_enclosed
    sc.notes["n_wall_thin"] = band.n_thin          # wall particles standing for parts thinner than d0
    sc.notes["wall_band_fraction"] = band.fraction
    sc.notes["n_wall_full_fill"] = band.n_full
    return sc, band


def append_body(scene, solid, body, d0, h_factor, lo, hi, wet_box=None):
    """Add a moving wall body (:class:`tisph.motion.Body`): the wall band of ``solid`` on the lattice of
    [lo, hi] (within ``wet_box`` if given), tagged with the body's index in ``scene.bodies``. The band is
    built from this solid alone, so its faces that touch other walls at t = 0 (a gate standing on the
    floor) get their own normals, which is what they need once they move apart. Returns the band."""
    thick = band_thickness(d0, h_factor)
    band = wall_band(solid, d0, np.asarray(lo, float), np.asarray(hi, float), thick, wet_box)
    if len(band.x) == 0:
        raise GeometryError(f"body {body.name!r} has no wall particle inside its box")
    k = len(scene.bodies)
    old = scene.wall_body if scene.wall_body is not None else -np.ones(len(scene.wall_x), dtype=np.int32)
    scene.wall_x = np.concatenate([scene.wall_x, band.x])
    scene.wall_d = np.concatenate([scene.wall_d, band.d])
    scene.wall_n = np.concatenate([scene.wall_n, band.n])
    scene.wall_body = np.concatenate([old, np.full(len(band.x), k, dtype=np.int32)])
    scene.bodies.append(body)
    if band.n_thin:
        scene.notes["n_wall_thin"] = scene.notes.get("n_wall_thin", 0) + band.n_thin
        scene.fluid_x = _without_thin(scene.fluid_x, band, d0)
    return band


def _without_thin(fluid, band, d0):
    """The fluid lattice points that are not a thin-part wall particle of ``band`` (band.py: d = 0)."""
    if not band.n_thin or not len(fluid):
        return fluid
    from scipy.spatial import cKDTree
    dist, _ = cKDTree(band.x[band.d == 0.0]).query(fluid, distance_upper_bound=0.5 * d0)
    return fluid[~np.isfinite(dist)]
