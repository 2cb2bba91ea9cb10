"""Multi-level run-up in the Monai valley (NTHMP BP7, Okushiri 1993 at 1/400): Level-0 over the basin, 3D ISPH over the valley's terrain; coarse demonstration (d0 = 0.02) about 10 min on 2 cores.

The chain of the thesis (chapter 5) with the Monai laboratory data in place of Utatsu
(:mod:`tisph.multilevel`):

1. Level-0: ``swe_okushiri`` over the whole 5.488 m x 3.402 m basin writes the inflow-line record along the
   zone's open sides at the Level-1 spacing (made into ``level0/`` of the run folder, or reused);
2. Level-1: the zone x in [zone_x0, zone_x1], y in [zone_y0, zone_y1] over the benchmark's elevation grid,
   starting at Level-0 time ``t_start`` with water at rest below the still level, driven by a
   terrain-following virtual wave maker on the seaward side x = zone_x0; vertical walls on the three
   landward sides (``--set open_sides=x0,y1,y0``: wave makers on the two lateral sides as well).

Metrics: gauges ch7 and ch9 against the lab records, the run-up at the three observed points against the
mean of the lab runs (``OBS_RUNUP.txt``), volume balance, fluid lost or in the ground, and Level-0 alone at
the same points (``level0_`` prefix).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cases.swe_okushiri import GAUGES, read_lab_gauges, read_observed_runup
from tisph import data
from tisph.case import CaseError
from tisph.multilevel import MultiLevelCase, MultiLevelParams
from tisph.swe.bathymetry import read as read_bathymetry

RUNUP_POINTS = {"p1": (5.1575, 1.88), "p2": (5.03, 2.2062), "p3": (4.9975, 2.32)}
BASIN = (0.0, 5.488, 0.0, 3.402)


@dataclass
class Params(MultiLevelParams):
    d0: float = 0.02
    t_end: float = 8.0              # s of Level-1 time
    t_start: float = 13.0           # s: the wave reaches x = 4.2 m at ~14 s
    zone_x0: float = 4.2            # m: the inflow line; the zone's sides are whole numbers of d0 = 0.02,
    zone_x1: float = 5.40           # 0.015, 0.01 and 0.005 (the landward wall, above the run-up)
    zone_y0: float = 1.32
    zone_y1: float = 2.58
    level0_coarsen: int = 1         # the Level-0 grid: every k-th node of the 0.014 m grid
    data_dir: str = ""

    def validate(self):
        errs = super().validate()
        if not (BASIN[0] < self.zone_x0 and self.zone_x1 <= BASIN[1] - 2 * self.d0
                and BASIN[2] + 2 * self.d0 <= self.zone_y0 and self.zone_y1 <= BASIN[3] - 2 * self.d0):
            errs.append("the zone must lie inside the basin (0-5.488 m x 0-3.402 m), 2 d0 from its walls")
        for name, (x, y) in [("ch7", GAUGES["ch7"]), ("ch9", GAUGES["ch9"])] + list(RUNUP_POINTS.items()):
            if not (self.zone_x0 < x < self.zone_x1 and self.zone_y0 < y < self.zone_y1):
                errs.append(f"the zone must contain {name} at ({x:g}, {y:g})")
        return errs


class MonaiMultilevel(MultiLevelCase):
    name = "monai_multilevel"
    Params = Params
    level0_case = "swe_okushiri"
    gauges = GAUGES
    runup_points = RUNUP_POINTS

    def _path(self, name):
        try:
            return data.path("okushiri_monai", name, self.params.data_dir or None)
        except data.DataError as exc:
            raise CaseError(str(exc)) from exc

    def level0_params(self, line, d0, t_end):
        return {"inflow_line": line, "inflow_d0": d0, "t_end": t_end, "coarsen": self.params.level0_coarsen,
                "data_dir": self.params.data_dir}

    def terrain_grid(self):
        return read_bathymetry(self._path("Benchmark_2_Bathymetry.asc"), fmt="asc", z_positive="up")

    def lab_gauges(self):
        return read_lab_gauges(self._path("output_ch5-7-9_anuga.txt"))

    def observed_runup(self):
        path = self._path("OBS_RUNUP.txt")
        return {k: float(np.mean(read_observed_runup(path, xy))) for k, xy in RUNUP_POINTS.items()}


CASE = MonaiMultilevel
