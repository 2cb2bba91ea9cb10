"""The ground of an elevation model as a solid for SGFGP walls.

``Terrain(grid, crop, d0)`` takes any grid the Level-0 reader gives (``tisph.swe.bathymetry.read``: ESRI
ASCII, xyz, NetCDF, GeoTIFF; ``depth`` positive down, so the ground is at z = -depth in the frame both levels
share: x, y as in the grid, z up from the still-water level). Inside the crop (x0, x1, y0, y1) the surface is
the grid's nodes joined by two triangles per cell (the diagonal from (i, j) to (i+1, j+1)); below it the
solid is closed by vertical sides on the crop's edges and a flat base, so the distance, the closest point and
the sign are the exact ones of a watertight triangle mesh (libigl, :class:`tisph.geometry.Mesh`). Between
nodes the triangles differ from the grid's bilinear surface by at most dx^2/8 times the surface's twist.

The sides and the base are not ground: the crop must reach past the region the fluid can reach by the wall
band's thickness (a few d0), so that no wall particle under the wetted ground takes its marker on them
(the margin of :meth:`Terrain.read` and of the scene's crop).

**Grid spacing against d0.** Wall particles sample the ground every d0, so relief shorter than about 2 d0 is
not seen by the fluid, while every grid cell costs two triangles in the distance search: a grid finer than
d0/4 is refused (coarsen it, e.g. the reader's ``coarsen = k``). A grid coarser than 8 d0 is refused as
well: the ground would then be planar facets eight particle spacings wide with kinks between them, and the
run-up and inundation of the 3D zone would measure the grid's facets rather than the site (use a finer
elevation model or a larger d0).
"""
from __future__ import annotations

import numpy as np

from .mesh import Mesh
from .solids import GeometryError

FINEST_DX_PER_D0 = 0.25      # finer grids: relief below the wall lattice's resolution at two triangles a cell
COARSEST_DX_PER_D0 = 8.0     # coarser grids: facets many particle spacings wide decide the run-up


def _crop_indices(v, lo, hi, what, source):
    tol = 1e-9 * max(1.0, abs(float(v[-1])), abs(float(v[0])))
    if lo >= hi:
        raise GeometryError(f"terrain crop: {what}0 = {lo:g} is not below {what}1 = {hi:g}")
    if lo < v[0] - tol or hi > v[-1] + tol:
        raise GeometryError(f"terrain crop {what} {lo:g}..{hi:g} lies outside the grid {source}, which covers "
                            f"{what} {v[0]:g}..{v[-1]:g}")
    # the nodes inside the crop plus one beyond each side, so that the triangulated surface covers it
    i0 = max(0, int(np.searchsorted(v, lo + tol, side="right")) - 1)
    i1 = min(len(v) - 1, int(np.searchsorted(v, hi - tol, side="left")))
    return i0, i1 + 1


class Terrain(Mesh):
    """The solid ground below an elevation grid, inside a crop box.

    Parameters
    ----------
    grid : an object with ``x`` (nx,), ``y`` (ny,) and ``depth`` (nx, ny), positive down (a
        ``tisph.swe.bathymetry.Bathymetry``)
    crop : (x0, x1, y0, y1), the part of the grid to keep (the nodes covering it)
    d0 : the particle spacing, for the grid-spacing limits
    base : z of the solid's flat bottom; default: the lowest ground in the crop minus ``depth_below``
    depth_below : thickness of the solid under its lowest point (default 12 d0: three times the thickest wall
        band, 4 d0, so that every wall particle is nearer the ground than the base)
    """

    def __init__(self, grid, crop, d0, base=None, depth_below=None):
        source = getattr(grid, "source", "") or "(in memory)"
        x = np.asarray(grid.x, float)
        y = np.asarray(grid.y, float)
        depth = np.asarray(grid.depth, float)
        if depth.shape != (len(x), len(y)):
            raise GeometryError(f"terrain grid {source}: depth has shape {depth.shape}, expected ({len(x)}, {len(y)})")
        if len(x) < 2 or len(y) < 2:
            raise GeometryError(f"terrain grid {source} has fewer than 2 x 2 nodes")
        d0 = float(d0)
        if not d0 > 0:
            raise GeometryError(f"terrain: d0 = {d0:g} must be positive")
        x0, x1, y0, y1 = (float(c) for c in crop)
        i0, i1 = _crop_indices(x, x0, x1, "x", source)
        j0, j1 = _crop_indices(y, y0, y1, "y", source)
        x, y, z = x[i0:i1], y[j0:j1], -depth[i0:i1, j0:j1]
        bad = ~np.isfinite(z)
        if bad.any():
            i, j = np.argwhere(bad)[0]
            raise GeometryError(f"terrain grid {source}: {int(bad.sum())} nodes inside the crop have no value "
                                f"(NaN or no-data), the first at x = {x[i]:g}, y = {y[j]:g}; fill them or crop "
                                "them out")
        dx = float(max(np.max(np.diff(x)), np.max(np.diff(y))))
        dmin = float(min(np.min(np.diff(x)), np.min(np.diff(y))))
        if dmin < FINEST_DX_PER_D0 * d0:
            k = int(np.ceil(FINEST_DX_PER_D0 * d0 / dmin))
            raise GeometryError(f"terrain grid {source}: spacing {dmin:g} is finer than d0/4 = "
                                f"{FINEST_DX_PER_D0 * d0:g}: the wall particles cannot follow relief that fine; "
                                f"coarsen the grid by {k} (the reader's coarsen = {k})")
        if dx > COARSEST_DX_PER_D0 * d0:
            raise GeometryError(f"terrain grid {source}: spacing {dx:g} is coarser than 8 d0 = "
                                f"{COARSEST_DX_PER_D0 * d0:g}: the ground would be planar facets many particle "
                                "spacings wide; use a finer elevation model or a larger d0")
        below = 12.0 * d0 if depth_below is None else float(depth_below)
        zb = float(z.min()) - below if base is None else float(base)
        if zb >= float(z.min()):
            raise GeometryError(f"terrain: base z = {zb:g} is not below the lowest ground {float(z.min()):g}")
        self.x, self.y, self.z, self.base = x, y, z, zb
        self.crop = (x0, x1, y0, y1)
        V, F = _closed_heightfield(x, y, z, zb)
        super().__init__(V=V, F=F, holes="refuse")

    @classmethod
    def read(cls, path, crop, d0, margin=0.0, fmt=None, z_positive=None, coarsen=1, **kw):
        """Read an elevation grid with the Level-0 reader (cropped to ``crop`` grown by ``margin``, so that
        no-data cells farther out do not matter) and build the terrain."""
        from ..swe.bathymetry import read
        x0, x1, y0, y1 = (float(c) for c in crop)
        m = float(margin)
        grid = read(path, fmt=fmt, z_positive=z_positive, crop=(x0 - m, x1 + m, y0 - m, y1 + m),
                    coarsen=coarsen)
        return cls(grid, crop, d0, **kw)

    def surface(self):
        """(V, F) of the ground surface alone (the block's top), e.g. for ``Scene.surfaces``."""
        nx, ny = len(self.x), len(self.y)
        X, Y = np.meshgrid(self.x, self.y, indexing="ij")
        V = np.column_stack([X.ravel(), Y.ravel(), self.z.ravel()])
        return V, self.F[: 2 * (nx - 1) * (ny - 1)]

    def _winding(self, q):
        """Inside the block (1) or not (0): under the ground, above the base, within the crop. Exact for the
        heightfield and about a hundred times cheaper than the mesh's generalised winding number."""
        q = np.asarray(q, float)
        inside = ((q[:, 0] >= self.x[0]) & (q[:, 0] <= self.x[-1]) & (q[:, 1] >= self.y[0])
                  & (q[:, 1] <= self.y[-1]) & (q[:, 2] > self.base))
        inside &= q[:, 2] < self.elevation(q[:, 0], q[:, 1])
        return inside.astype(float)

    def elevation(self, px, py):
        """Ground elevation at points (px, py), on the same two triangles per cell as the solid."""
        px = np.asarray(px, float)
        py = np.asarray(py, float)
        x, y, z = self.x, self.y, self.z
        i = np.clip(np.searchsorted(x, px, side="right") - 1, 0, len(x) - 2)
        j = np.clip(np.searchsorted(y, py, side="right") - 1, 0, len(y) - 2)
        u = np.clip((px - x[i]) / (x[i + 1] - x[i]), 0.0, 1.0)
        v = np.clip((py - y[j]) / (y[j + 1] - y[j]), 0.0, 1.0)
        z00, z10, z01, z11 = z[i, j], z[i + 1, j], z[i, j + 1], z[i + 1, j + 1]
        lower = u >= v                 # triangle (00, 10, 11) below the diagonal, (00, 11, 01) above it
        return np.where(lower, z00 + u * (z10 - z00) + v * (z11 - z10),
                        z00 + v * (z01 - z00) + u * (z11 - z01))


def _closed_heightfield(x, y, z, zb):
    """Vertices and triangles of the block between the surface z(x, y) and the plane z = zb."""
    nx, ny = len(x), len(y)
    X, Y = np.meshgrid(x, y, indexing="ij")
    top = np.column_stack([X.ravel(), Y.ravel(), z.ravel()])
    idx = np.arange(nx * ny).reshape(nx, ny)
    a, b = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel()          # (i, j), (i+1, j)
    c, d = idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()            # (i+1, j+1), (i, j+1)
    tris = [np.column_stack([a, b, c]), np.column_stack([a, c, d])]
    # the perimeter, counter-clockwise seen from above
    ring = np.concatenate([idx[:, 0], idx[-1, 1:], idx[-2::-1, -1], idx[0, -2:0:-1]])
    nb = len(top)
    bottom = top[ring].copy()
    bottom[:, 2] = zb
    centre = np.array([[0.5 * (x[0] + x[-1]), 0.5 * (y[0] + y[-1]), zb]])
    V = np.vstack([top, bottom, centre])
    m = len(ring)
    k = np.arange(m)
    k1 = (k + 1) % m
    bring = nb + k
    # sides: the quad (top k, top k+1, bottom k+1, bottom k), facing out of the block
    tris.append(np.column_stack([ring[k], bring[k1], ring[k1]]))
    tris.append(np.column_stack([ring[k], bring[k], bring[k1]]))
    # the base: a fan about its centre, facing down
    tris.append(np.column_stack([np.full(m, nb + m), bring[k1], bring[k]]))
    return V, np.concatenate(tris).astype(np.int64)
