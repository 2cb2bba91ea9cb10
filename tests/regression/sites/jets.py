"""Fast jets against walls: a block of water thrown at ``speed`` into a corner of a closed box, or onto the edge of
a block standing on its floor; a user's own case file (``python scripts/run.py tests/regression/sites/jets.py
--set target=edge``).

The water starts as a cube of side ``block`` with a uniform velocity toward the target: the corner (x = L,
y = W, z = 0), where three walls meet, or the upper edge of a block (x from 0.2 m, height 0.08 m) across the
box. The box is closed (a lid), so every fluid particle must stay inside it and outside the block: fluid
outside that region counts as lost (``n_lost``), and ``lost_particles = stop`` ends the run when one is.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tisph.case import Case, ISPHParams
from tisph.geometry import Box, Container
from tisph.geometry.scene import band_thickness, solid_scene

L, W, H = 0.3, 0.2, 0.2              # the box (m)
EDGE = (0.2, 0.08)                   # the block: from x = 0.2 m to the end wall, 0.08 m high, across the box


@dataclass
class Params(ISPHParams):
    d0: float = 0.02
    dt: float = 1.0e-3
    t_end: float = 0.15
    courant_target: float = 0.25      # the step shortens with the jet's speed
    target: str = "corner"            # corner | edge
    speed: float = 5.0                # m/s
    block: float = 0.08               # m: side of the water cube

    def validate(self):
        errs = super().validate() + self.lattice_errors(("block",), 2)
        if self.target not in ("corner", "edge"):
            errs.append(f"target must be corner or edge (got {self.target!r})")
        if not 0.0 < self.speed <= 20.0:
            errs.append(f"speed must lie in (0, 20] m/s (got {self.speed})")
        return errs


class Jets(Case):
    name = "jets"
    Params = Params

    def build(self):
        p = self.params
        t = band_thickness(p.d0, p.h_factor)
        solid = Container((0, 0, 0), (L, W, H), open_top=False)
        b = p.block
        if p.target == "edge":
            solid = solid | Box((EDGE[0], -1.0, -1.0), (L + 1.0, W + 1.0, EDGE[1]))
            lo = np.array([0.04, 0.5 * (W - b), EDGE[1] + 0.02])
            aim = np.array([EDGE[0], 0.5 * W, EDGE[1]])            # the block's upper edge
        else:
            lo = np.array([L - b - 0.12, W - b - 0.08, 0.02])
            aim = np.array([L, W, 0.0])                             # the corner on the floor
        hi = lo + b
        sc, self.band = solid_scene(solid, p.d0, p.h_factor, lo, hi, (-t, -t, -t), (L + t, W + t, H + t),
                                    wet_box=((0, 0, 0), (L, W, H)))
        direction = aim - 0.5 * (lo + hi)
        sc.fluid_v = np.tile(p.speed * direction / np.linalg.norm(direction), (len(sc.fluid_x), 1))
        self.n_fluid = len(sc.fluid_x)
        return sc

    def metrics(self, run):
        v = run.cols["v"][run.fluid_mask()]
        return {"n_fluid": self.n_fluid, "max_speed_end": float(np.linalg.norm(v, axis=1).max())}


CASE = Jets
