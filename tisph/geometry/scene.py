"""Build a particle scene from a solid: fluid lattice outside it, wall band inside it."""
from __future__ import annotations

import math

import numpy as np

from ..case import Scene
from .band import fluid_lattice, wall_band
from .solids import GeometryError


def band_thickness(d0: float, h_factor: float) -> float:
    """Wall band thickness behind the wetted surface: the kernel support 2h plus half a spacing, rounded up
    to whole lattice layers (3 layers at h = 1.2 d0)."""
    return math.ceil(2.0 * h_factor + 0.5) * d0


def solid_scene(solid, d0, h_factor, fill_lo, fill_hi, domain_lo, domain_hi, wet_box=None, fluid_keep=None):
    """Scene with fluid on the lattice of [fill_lo, fill_hi] outside ``solid`` and SGFGP walls in the band.

    ``domain_lo/hi`` bound every particle (neighbour grid); ``wet_box`` is the region the fluid can reach
    (the band only covers surfaces inside it). Returns (scene, band).
    """
    thick = band_thickness(d0, h_factor)
    fluid = fluid_lattice(solid, d0, fill_lo, fill_hi, fluid_keep)
    if len(fluid) == 0:
        raise GeometryError("no fluid particle lies outside the solids inside the fill box")
    band = wall_band(solid, d0, np.asarray(domain_lo, float), np.asarray(domain_hi, float), thick, wet_box)
    dlo, dhi = np.asarray(domain_lo, float), np.asarray(domain_hi, float)

    def region(x):
        inside = np.all((x >= dlo) & (x <= dhi), axis=1)
        out = np.zeros(len(x), bool)
        if np.any(inside):
            out[inside] = solid.sdf(x[inside]) > -1e-9
        return out

    sc = Scene(fluid, band.x, band.d, band.n, box_lo=dlo, box_hi=dhi, fluid_region=region)
    sc.notes["n_fluid_enclosed_removed"] = fluid_lattice.last_removed
    sc.notes["wall_band_fraction"] = band.fraction
    sc.notes["n_wall_full_fill"] = band.n_full
    return sc, band
