"""Lake at rest over irregular bathymetry with islands (Level-0 well-balancing check): 8,000 cells, ~3 s.

A still lake (eta = 0) over a rough bottom with three islands that rise above the water, Manning friction,
open boundaries on the left and right and walls at the bottom and top. The exact solution stays at rest;
the moving-shoreline rule of :mod:`tisph.swe.model` must not open any wet/dry face. Acceptance:
max |u| < 1e-10 m/s after 1000 steps. Reference: the well-balanced ("C-property") test of Bermudez &
Vazquez (1994); Audusse et al. (2004) for the version with emerging islands.
"""
from dataclasses import dataclass

import numpy as np

from tisph.case import Probe
from tisph.swe.case import SWECase, SWEParams, SWEScene


@dataclass
class Params(SWEParams):
    nx: int = 100
    ny: int = 80
    dx: float = 10.0          # m
    depth: float = 20.0       # mean still depth, m
    roughness: float = 3.0    # amplitude of the random bottom, m
    seed: int = 1
    dt: float = 0.25          # s; 1000 steps to t_end
    t_end: float = 250.0
    manning: float = 0.025

    def validate(self):
        errs = super().validate()
        if self.nx < 4 or self.ny < 4 or self.dx <= 0 or self.depth <= 0:
            errs.append("nx, ny must be >= 4 and dx, depth positive")
        return errs


def lake_bathymetry(p):
    x = p.dx * np.arange(p.nx)
    y = p.dx * np.arange(p.ny)
    X, Y = np.meshgrid(x, y, indexing="ij")
    Lx, Ly = x[-1], y[-1]
    rng = np.random.default_rng(p.seed)
    depth = p.depth + p.roughness * rng.uniform(-1.0, 1.0, X.shape)
    depth -= p.depth * 0.3 * np.sin(3 * np.pi * X / Lx) * np.cos(2 * np.pi * Y / Ly)
    for cx, cy, r, top in ((0.3, 0.4, 0.12, 1.6), (0.65, 0.7, 0.08, 1.3), (0.7, 0.25, 0.05, 1.1)):
        depth -= (p.depth * top) * np.exp(-(((X - cx * Lx) / (r * Lx)) ** 2 + ((Y - cy * Ly) / (r * Lx)) ** 2))
    return x, y, depth


class SWELakeAtRest(SWECase):
    name = "swe_lake_at_rest"
    Params = Params

    def build(self):
        p = self.params
        x, y, depth = lake_bathymetry(p)
        return SWEScene(x0=0.0, y0=0.0, dx=p.dx, dy=p.dx, depth=depth, eta=np.zeros_like(depth),
                        bc={"left": "open", "right": "open", "bottom": "wall", "top": "wall"})

    def probes(self):
        p = self.params
        return [Probe("g_centre", (0.5 * p.dx * (p.nx - 1), 0.5 * p.dx * (p.ny - 1)), kind="elevation")]

    def metrics(self, run):
        s = run.state
        D = s["D"]
        wet = D > run.params.eps_dry
        Dd = np.where(wet, D, 1.0)
        u = np.where(wet, 0.5 * (s["M"][1:] + s["M"][:-1]) / Dd, 0.0)
        v = np.where(wet, 0.5 * (s["N"][:, 1:] + s["N"][:, :-1]) / Dd, 0.0)
        eta_wet = s["eta"][wet]
        return {"max_speed": float(np.max(np.hypot(u, v))),
                "max_abs_flux": float(max(np.abs(s["M"]).max(), np.abs(s["N"]).max())),
                "max_abs_eta_wet": float(np.max(np.abs(eta_wet))),
                "dry_fraction": float(1.0 - wet.mean()),
                "steps": int(run.summary["steps"])}


CASE = SWELakeAtRest
