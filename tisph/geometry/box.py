"""Particles on the regular d0 lattice.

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
