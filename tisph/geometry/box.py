"""Particles on the regular d0 lattice for boxes and axis-aligned open-top tanks.

Lattice convention: particle centres at (i + 1/2) d0 from the origin of the lattice, so that a box
[lo, hi] with extents that are multiples of d0 holds exactly its volume / d0^3 particles and a wall surface
lies half a spacing from the first fluid layer.
"""
from __future__ import annotations

import numpy as np


def _axis(lo, hi, d0):
    i0 = int(np.floor(lo / d0 + 1e-9))
    i1 = int(np.ceil(hi / d0 - 1e-9))
    c = (np.arange(i0, i1) + 0.5) * d0
    return c[(c > lo - 1e-12) & (c < hi + 1e-12)]


def lattice_box(lo, hi, d0) -> np.ndarray:
    """Lattice points with centres inside the box [lo, hi]."""
    ax = [_axis(lo[k], hi[k], d0) for k in range(3)]
    g = np.stack(np.meshgrid(*ax, indexing="ij"), -1).reshape(-1, 3)
    return g


def tank_walls(inner_lo, inner_hi, d0, thickness, top=None):
    """Wall particles of an open-top tank whose fluid side is the box [inner_lo, inner_hi].

    The walls (bottom and four sides) are filled on the same lattice as the fluid, ``thickness`` deep
    behind the wetted surface, and rise to ``top`` (default inner_hi z). Returns (x, d, n): positions,
    distance to the closest point of the fluid box and the unit normal pointing from the fluid into
    the solid (METHOD.md: x - d n lies on the wall surface; the bottom has n = (0, 0, -1)).
    """
    lo = np.asarray(inner_lo, float)
    hi = np.asarray(inner_hi, float).copy()
    top = hi[2] if top is None else float(top)
    olo = lo - thickness
    ohi = np.array([hi[0] + thickness, hi[1] + thickness, top])
    pts = lattice_box(olo, ohi, d0)
    inside = np.all((pts > lo) & (pts < np.array([hi[0], hi[1], np.inf])), axis=1)
    pts = pts[~inside]
    cp = pts.copy()
    cp[:, 0] = np.clip(cp[:, 0], lo[0], hi[0])
    cp[:, 1] = np.clip(cp[:, 1], lo[1], hi[1])
    cp[:, 2] = np.maximum(cp[:, 2], lo[2])
    delta = pts - cp
    d = np.linalg.norm(delta, axis=1)
    keep = (d > 0) & (d <= thickness + 1e-12)
    pts, d, delta = pts[keep], d[keep], delta[keep]
    n = delta / d[:, None]
    return pts, d, n
