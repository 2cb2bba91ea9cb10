"""A synthetic bay for the multi-level chain: a shelf rising to a shore with a valley in it, a Gaussian hump of
water offshore (Level-0), and a 3D zone over the shore (Level-1); seconds at its defaults.

The template of a user's own multi-level site: a Level-0 case (any :class:`tisph.swe.case.SWECase` that writes
the inflow line it is given) and a :class:`tisph.multilevel.MultiLevelCase` naming it, its terrain, the zone,
its gauges and run-up points. Run it with ``python scripts/run.py tests/regression/sites/shelf_bay.py``.
"""
from dataclasses import dataclass

import numpy as np

from tisph.multilevel import MultiLevelCase, MultiLevelParams
from tisph.swe.bathymetry import Bathymetry
from tisph.swe.case import InflowLine, SWECase, SWEParams, SWEScene
from tisph.swe.inflow import parse_polyline

LX, LY, DX = 2.0, 1.0, 0.02          # the bay (m) and its grid


def bay_grid():
    """Elevation (positive up; still water at z = 0): a shelf from -0.2 m at x = 0 to the shore at x = 1.6 m,
    with a valley along y = 0.5 m."""
    x = np.arange(0.0, LX + 1e-9, DX)
    y = np.arange(0.0, LY + 1e-9, DX)
    X, Y = np.meshgrid(x, y, indexing="ij")
    z = -0.2 + 0.125 * X - 0.03 * np.exp(-((Y - 0.5) / 0.15) ** 2) * (X > 0.8) * (X - 0.8)
    return Bathymetry(x, y, -z, source="shelf_bay (synthetic)")


@dataclass
class BayParams(SWEParams):
    t_end: float = 2.0
    hump: float = 0.03               # m: the initial hump's height, centred at x = 0.8 m
    inflow_line: str = ""            # the inflow-line record's polyline "x,y x,y ..." (m; "": none)
    inflow_d0: float = 0.05          # m: its point spacing (the Level-1 d0)


class BayLevel0(SWECase):
    name = "shelf_bay_level0"
    Params = BayParams

    def build(self):
        b = bay_grid()
        X, _ = np.meshgrid(b.x, b.y, indexing="ij")
        eta = self.params.hump * np.exp(-((X - 0.8) / 0.1) ** 2) * (b.depth > 0)
        lines = [InflowLine("line", parse_polyline(self.params.inflow_line), self.params.inflow_d0)] \
            if self.params.inflow_line.strip() else []
        return SWEScene(x0=0.0, y0=0.0, dx=DX, dy=DX, depth=b.depth, eta=eta,
                        bc={"left": "open", "right": "wall", "bottom": "wall", "top": "wall"}, inflow_lines=lines)


@dataclass
class Params(MultiLevelParams):
    d0: float = 0.05
    t_start: float = 0.2             # s: the hump's front reaches the zone
    t_end: float = 0.05
    zone_x0: float = 1.0
    zone_x1: float = 1.8
    zone_y0: float = 0.25
    zone_y1: float = 0.75
    column_height: float = 0.15
    wall_top: float = 0.15
    runup_radius: float = 0.1


class ShelfBay(MultiLevelCase):
    name = "shelf_bay"
    Params = Params
    level0_case = BayLevel0
    gauges = {"g1": (1.3, 0.5)}
    runup_points = {"r1": (1.7, 0.5)}

    def level0_params(self, line, d0, t_end):
        return {"inflow_line": line, "inflow_d0": d0, "t_end": t_end}

    def terrain_grid(self):
        return bay_grid()


CASE = ShelfBay
