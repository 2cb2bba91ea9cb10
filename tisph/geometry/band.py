"""Wall and fluid particles on the regular d0 lattice from a solid (model only what the scene needs).

``wall_band(solid, d0, lo, hi, thickness, wet_box)`` keeps the lattice points inside the solid
(sdf <= 0) that lie within ``thickness`` of its surface (at least the kernel support 2h, so every
fluid particle and every SGFGP marker sees a full solid side) and whose closest surface point lies in
the region the fluid can reach (``wet_box``, e.g. the tank interior up to the highest water level plus
a margin). It also reports how many points a full fill of the solid inside [lo, hi] would need, for
``metrics.wall_band_fraction``.

**Parts thinner than the lattice** (a bunny's ears, a thin plate or crown wall): a solid thinner than d0
may hold no lattice point, so it would have no wall particle and the fluid would flow through it. The band
also takes the lattice points *outside* the solid within d0 of such a part (``thin=True``, the default): a point
closer than d0 to the surface whose closest surface point c has the solid's far side within d0 behind it
(sdf sampled at c - u k d0/8, k = 1..8, along the inward normal; any sample outside the solid means thin);
only closest points on the surface, at the point's distance, count (outside a CSG difference the deciding
part's closest point can lie in a notch, where the solid looks thin but is not there), and only where the
solid is there just behind c (some sample at k d0/64 or k d0/8 inside it: two coincident CSG faces make a
zero-thickness membrane with no solid on either side).
Such a point becomes a wall particle with its surface at itself (d = 0, normal toward the part), so the
part is represented dilated to the lattice, by less than d0 on each side, and the fluid stays off that
dilated surface. ``WallBand.n_thin`` counts them; thick walls get none, so the band elsewhere is unchanged.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .box import lattice_box
from .solids import GeometryError


@dataclass
class WallBand:
    x: np.ndarray
    d: np.ndarray
    n: np.ndarray
    n_full: int
    n_thin: int = 0

    @property
    def fraction(self) -> float:
        return len(self.x) / max(1, self.n_full)


def wall_band(solid, d0, lo, hi, thickness, wet_box=None, chunk=200_000, thin=True) -> WallBand:
    pts = lattice_box(lo, hi, d0)
    if len(pts) == 0:
        raise GeometryError("the domain box holds no lattice points")
    _set_refine_depth(solid, 1.5 * thickness)
    keep_x, keep_d, keep_n = [], [], []
    n_full = n_thin = 0
    for k in range(0, len(pts), chunk):
        x = pts[k:k + chunk]
        s, c = solid.sdf_closest(x)
        inside = s <= 1e-6 * d0          # a lattice point on the surface belongs to the solid
        n_full += int(inside.sum())
        band = inside & (s >= -thickness)
        wet = np.ones(len(x), bool)
        if wet_box is not None:
            wlo, whi = (np.asarray(v, float) for v in wet_box)
            tol = 1e-9 + 1e-6 * d0
            wet = np.all((c >= wlo - tol) & (c <= whi + tol), axis=1)
            band &= wet
        if thin:
            tx, tn = _thin_points(solid, d0, x, s, c, wet)
            if len(tx):
                keep_x.append(tx)
                keep_d.append(np.zeros(len(tx)))
                keep_n.append(tn)
                n_thin += len(tx)
        xb, cb = x[band], c[band]
        delta = xb - cb
        d = np.linalg.norm(delta, axis=1)
        ok = d > 1e-12 * d0
        if not np.all(ok):
            # a lattice point exactly on the surface: push its marker by a hair along the solid normal
            d[~ok] = 1e-9 * d0
        n = np.zeros_like(delta)
        n[ok] = delta[ok] / d[ok, None]
        if not np.all(ok):
            n[~ok] = _fd_normal(solid, xb[~ok], 1e-4 * d0)
        keep_x.append(xb)
        keep_d.append(d)
        keep_n.append(n)
    return WallBand(np.concatenate(keep_x), np.concatenate(keep_d), np.concatenate(keep_n), n_full, n_thin)


def _thin_points(solid, d0, x, s, c, wet):
    """Lattice points outside the solid within d0 of a part thinner than d0 (module notes): positions and
    their normals (into the part)."""
    cand = (s > 1e-6 * d0) & (s < d0) & wet
    if not cand.any():
        return np.zeros((0, 3)), np.zeros((0, 3))
    xc, cc, sc = x[cand], c[cand], s[cand]
    # outside a CSG difference or intersection the distance is the max formula's lower bound and the point
    # the deciding part's own closest point, which may lie off the solid's surface (in a notch cut from a
    # block, on a face's plane beyond a pyramid's apex); behind such a point the sdf is outside and the part
    # would look thin. Only closest points on the surface at the reported distance take part.
    ok = (np.abs(solid.sdf(cc)) <= 1e-6 * d0) & (np.abs(np.linalg.norm(xc - cc, axis=1) - sc) <= 1e-6 * d0)
    if not ok.any():
        return np.zeros((0, 3)), np.zeros((0, 3))
    xc, cc, sc = xc[ok], cc[ok], sc[ok]
    u = (xc - cc) / sc[:, None]                       # outward normal at the closest surface point
    # depths behind c: k d0/8 (k = 1..8) find the far side; k d0/64 (k = 1..7) also check that there is solid
    # just behind c, which a zero-thickness membrane (two CSG faces that coincide, e.g. a slot cut exactly at a
    # lid's face: the sdf's zero with no solid on either side) does not have. One sdf call for all of them.
    depth = np.concatenate([np.arange(1, 9) / 8.0, np.arange(1, 8) / 64.0]) * d0
    sk = solid.sdf((cc[None, :, :] - depth[:, None, None] * u[None, :, :]).reshape(-1, 3)).reshape(len(depth), -1)
    thin = np.any(sk[:8] > 1e-6 * d0, axis=0) & np.any(sk < -1e-6 * d0, axis=0)
    return xc[thin], -u[thin]


def _fd_normal(solid, x, eps):
    g = np.zeros_like(x)
    for a in range(3):
        e = np.zeros(3)
        e[a] = eps
        g[:, a] = (solid.sdf(x + e) - solid.sdf(x - e)) / (2 * eps)
    nrm = np.linalg.norm(g, axis=1, keepdims=True)
    return -g / np.maximum(nrm, 1e-300)


def fluid_lattice(solid, d0, fill_lo, fill_hi, keep=None, connected=True):
    """Lattice points of the box [fill_lo, fill_hi] outside the solid (and where ``keep(x)`` is true).

    With ``connected`` (default), only the water connected (through face-neighbouring lattice points) to
    the top layer of the fill box is kept: pockets the solids enclose (a hole under a scanned object's
    base, a closed cavity) would form fluid regions without a free surface, whose pressure is defined
    only up to a constant. ``fluid_lattice.last_removed`` tells how many points were dropped.
    """
    from .box import _axis
    ax = [_axis(fill_lo[k], fill_hi[k], d0) for k in range(3)]
    shape = tuple(len(a) for a in ax)
    pts = np.stack(np.meshgrid(*ax, indexing="ij"), -1).reshape(-1, 3)
    _set_refine_depth(solid, 2.0 * d0)     # only the sign matters here
    s = solid.sdf(pts) if len(pts) else np.zeros(0)
    mask = s > 1e-6 * d0
    if keep is not None:
        mask &= keep(pts)
    removed = 0
    if connected and mask.any():
        from scipy import ndimage
        grid = mask.reshape(shape)
        lab, nlab = ndimage.label(grid)
        top = np.unique(lab[:, :, -1])
        top = top[top > 0]
        if len(top):
            ok = np.isin(lab, top)
            removed = int(grid.sum() - ok.sum())
            mask = ok.reshape(-1)
    fluid_lattice.last_removed = removed
    return pts[mask]


fluid_lattice.last_removed = 0


def _set_refine_depth(solid, depth):
    """Tell every CSG node how deep a wall band reaches, so it refines only the points that matter."""
    if hasattr(solid, "near"):          # meshes: exact distances only within the band's reach
        solid.near = depth
    if hasattr(solid, "parts"):
        solid.refine_depth = depth
        for p in solid.parts:
            _set_refine_depth(p, depth)
    for attr in ("solid", "a", "b"):
        if hasattr(solid, attr) and isinstance(getattr(solid, attr), object) and hasattr(getattr(solid, attr), "sdf_closest"):
            _set_refine_depth(getattr(solid, attr), depth)
