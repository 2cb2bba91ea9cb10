"""Multi-level run-up in the Monai valley (NTHMP BP7, Okushiri 1993 at 1/400): Level-0 over the basin, 3D ISPH over the valley's terrain; coarse demonstration (d0 = 0.02) about 10 min on 2 cores.

The chain (thesis chapter 5 with the Monai laboratory data in place of Utatsu):

1. Level-0: ``swe_okushiri`` over the whole 5.488 m x 3.402 m basin writes the inflow-line record on
   x = ``line_x`` from y = ``zone_y0`` to ``zone_y1`` at the Level-1 spacing (a prerequisite: made into
   ``runs/monai_level0_<d0>`` first, or reused when a run with the same parameters is there);
2. Level-1: the zone x in [line_x, zone_x1], y in [zone_y0, zone_y1] over the benchmark's elevation grid
   (:class:`tisph.geometry.Terrain`), closed by vertical walls on its three landward sides (the thesis: no
   inflow or outflow other than the inflow area), starting at Level-0 time ``t_start`` with water at rest
   below the still level, driven by a terrain-following virtual wave maker on the line.

Metrics: gauges ch7 and ch9 from Level-1 against the lab records (``ch7_peak_rel_error``,
``ch7_peak_t_error``, ...), the run-up at the three observed points (``runup_rel_error_<point>``: the highest
ground under fluid within ``runup_radius`` of the point over the run, against the mean of the lab runs), the
volume balance (fluid volume in the zone against its initial volume plus the wave maker's released minus
removed volume), and the same gauge and run-up figures of the Level-0 run with a ``level0_`` prefix.
"""
from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from cases.swe_okushiri import GAUGES, peak, read_lab_gauges, read_observed_runup
from tisph import data
from tisph.case import Case, CaseError, ImpactParams, Probe
from tisph.chain import Prerequisite
from tisph.geometry import Box, Terrain
from tisph.geometry.scene import band_thickness, solid_scene
from tisph.swe.bathymetry import read as read_bathymetry
from tisph.vwm import InflowPlane, SWELineSource, WaveMakerSpec

RUNUP_POINTS = {"p1": (5.1575, 1.88), "p2": (5.03, 2.2062), "p3": (4.9975, 2.32)}
LEVEL1_GAUGES = ("ch7", "ch9")
WALL_TOP = 0.2          # m: the zone's walls reach above the highest ground in it (0.125 m)


@dataclass
class Params(ImpactParams):
    d0: float = 0.02
    dt: float = 0.0                 # 0: 0.05 d0 s/m
    t_end: float = 8.0              # s of Level-1 time: Level-0 t_start .. t_start + t_end
    t_start: float = 13.0           # s: the Level-0 time of the Level-1 start (the wave reaches x = 4.2 m at ~14 s)
    line_x: float = 4.2             # m: the inflow line (the wave maker's plane)
    zone_x1: float = 5.44           # m: the landward wall, above the run-up
    zone_y0: float = 1.30           # m: the zone's side walls
    zone_y1: float = 2.60
    column_height: float = 0.12     # m: the wave maker's rows above each line position's bed
    runup_radius: float = 0.05      # m: the run-up at a point is the highest ground under fluid this close
    probe_every: float = 0.05       # s, the lab's sampling
    level0_coarsen: int = 1         # the Level-0 grid: every k-th node of the 0.014 m grid
    level0: str = ""                # the Level-0 run folder ("": runs/monai_level0_<d0>)
    data_dir: str = ""

    def auto_dt(self):
        return 0.05 * self.d0

    def level0_dir(self):
        return self.level0 or os.path.join("runs", f"monai_level0_{self.d0:g}")

    def level0_params(self):
        return {"inflow_line_x": self.line_x, "inflow_line_y0": self.zone_y0, "inflow_line_y1": self.zone_y1,
                "inflow_d0": self.d0, "t_end": self.t_start + self.t_end, "coarsen": self.level0_coarsen,
                "data_dir": self.data_dir}

    def validate(self):
        errs = []
        for nm in ("line_x", "zone_x1", "zone_y0", "zone_y1", "column_height"):
            v = getattr(self, nm) / self.d0 if self.d0 > 0 else 0.5
            if abs(v - round(v)) > 1e-6:
                errs.append(f"{nm} = {getattr(self, nm):g} must be a whole number of d0 = {self.d0:g}")
        if not 0.0 < self.line_x < self.zone_x1 <= 5.488 - 2 * self.d0:
            errs.append("the zone needs 0 < line_x < zone_x1 <= 5.488 - 2 d0 (inside the basin)")
        if not 2 * self.d0 <= self.zone_y0 < self.zone_y1 <= 3.402 - 2 * self.d0:
            errs.append("the zone needs 2 d0 <= zone_y0 < zone_y1 <= 3.402 - 2 d0 (inside the basin)")
        for name, (x, y) in list(GAUGES.items()) + list(RUNUP_POINTS.items()):
            if name in LEVEL1_GAUGES or name in RUNUP_POINTS:
                if not (self.line_x < x < self.zone_x1 and self.zone_y0 < y < self.zone_y1):
                    errs.append(f"the zone must contain {name} at ({x:g}, {y:g})")
        if self.t_start < 0:
            errs.append(f"t_start must be >= 0 (got {self.t_start:g})")
        errs += super().validate()
        return errs


class MonaiMultilevel(Case):
    name = "monai_multilevel"
    Params = Params

    def _dd(self):
        return self.params.data_dir or None

    def prerequisites(self):
        return [Prerequisite("swe_okushiri", self.params.level0_dir(), self.params.level0_params())]

    def record_path(self):
        return os.path.join(self.params.level0_dir(), "inflow_x%.3g.h5" % self.params.line_x)

    def build(self):
        p = self.params
        d0 = p.d0
        t = band_thickness(d0, p.h_factor)
        m = t + 2 * d0                                 # the terrain's sides stay behind the zone's walls
        try:
            asc = data.path("okushiri_monai", "Benchmark_2_Bathymetry.asc", self._dd())
        except data.DataError as exc:
            raise CaseError(str(exc)) from exc
        x0, x1, y0, y1 = p.line_x, p.zone_x1, p.zone_y0, p.zone_y1
        grid = read_bathymetry(asc, fmt="asc", z_positive="up")
        crop = (max(x0 - m, grid.x[0]), min(x1 + m, grid.x[-1]), max(y0 - m, grid.y[0]), min(y1 + m, grid.y[-1]))
        self.terrain = Terrain(grid, crop, d0)
        z_lo = float(self.terrain.z.min())
        self.z_lo = z_lo
        walls = (Box((x0 - m, y0 - m, z_lo - t), (x1 + m, y0, WALL_TOP)) |          # side y = y0
                 Box((x0 - m, y1, z_lo - t), (x1 + m, y1 + m, WALL_TOP)) |          # side y = y1
                 Box((x1, y0 - m, z_lo - t), (x1 + m, y1 + m, WALL_TOP)))           # landward end
        solid = self.terrain | walls
        fill_lo, fill_hi = (x0, y0, z_lo), (x1, y1, 0.0)                             # water at rest, eta = 0
        dom_lo = (x0 - 5 * d0, y0 - t, z_lo - t)
        dom_hi = (x1 + t, y1 + t, WALL_TOP + t)
        wet = ((x0 - 4 * d0, y0, z_lo - d0), (x1, y1, WALL_TOP))
        sc, self.band = solid_scene(solid, d0, p.h_factor, fill_lo, fill_hi, dom_lo, dom_hi, wet_box=wet)
        self.n_fluid0 = len(sc.fluid_x)
        plane = InflowPlane((x0, y0, 0.0), (1.0, 0.0, 0.0), y1 - y0, p.column_height, d0,
                            bed=self.terrain.elevation)
        path = self.record_path()
        if not os.path.isfile(path):
            raise CaseError(f"the Level-0 inflow-line record {path} is missing (its run folder is incomplete; "
                            "delete it to have it made again)")
        try:
            src = SWELineSource(path, plane, z_still=0.0, rho0=p.rho0, g=p.g, t_start=p.t_start)
        except (OSError, ValueError) as exc:
            raise CaseError(f"cannot use the Level-0 record: {exc}") from exc
        sc.wavemaker = WaveMakerSpec(plane, src, version=2)
        return sc

    def probes(self):
        z = (self.z_lo if hasattr(self, "z_lo") else -0.05, 0.1)
        out = [Probe(n, (GAUGES[n][0], GAUGES[n][1], 0.0), kind="elevation", z_range=z) for n in LEVEL1_GAUGES]
        out += [Probe(f"runup_{k}", (x, y, 0.0), kind="runup", radius=self.params.runup_radius,
                      ground=self.terrain.elevation) for k, (x, y) in RUNUP_POINTS.items()]
        return out

    # ---------------------------------------------------------------- metrics
    def _level0_summary(self):
        import json
        with open(os.path.join(self.params.level0_dir(), "summary.json")) as fh:
            return json.load(fh)

    def metrics(self, run):
        p = self.params
        out = {}
        t0 = p.t_start
        tl = run.probe_t + t0                              # Level-0 (lab) time
        try:
            t_lab, lab = read_lab_gauges(data.path("okushiri_monai", "output_ch5-7-9_anuga.txt", self._dd()))
            obs_path = data.path("okushiri_monai", "OBS_RUNUP.txt", self._dd())
        except data.DataError as exc:
            out["reference_data"] = str(exc)
            return out
        t_max = float(tl[-1])
        for name in LEVEL1_GAUGES:
            ps, ts = peak(tl, run.probe_values[name], t_max)
            w = (t_lab >= t0) & (t_lab <= t_max)
            pl, tpl = peak(t_lab[w], lab[name][w], t_max)
            out[f"{name}_peak_rel_error"] = abs(ps - pl) / abs(pl)
            out[f"{name}_peak_t_error"] = abs(ts - tpl)
            out[f"{name}_peak_m"] = ps
        for k, xy in RUNUP_POINTS.items():
            obs = float(np.mean(read_observed_runup(obs_path, xy)))
            col = run.probe_values[f"runup_{k}"]
            reached = np.isfinite(col)
            # None: no fluid came within runup_radius of the point (the run-up stayed below its ground)
            r = float(col[reached].max()) if reached.any() else None
            out[f"runup_{k}_m"] = r
            out[f"runup_{k}_observed_m"] = obs
            out[f"runup_rel_error_{k}"] = abs(r - obs) / obs if r is not None else None
        # volume: fluid now against the initial fluid plus the wave maker's net release
        pv = run.probe_values
        n_now = pv["n_fluid"]
        net = pv["vwm_created"] - pv["vwm_removed"]
        bal = (n_now - (self.n_fluid0 + net)) / np.maximum(n_now, 1.0)
        out["volume_balance_rel_error"] = float(np.max(np.abs(bal)))
        out["n_lost"] = int(run.summary.get("n_lost", 0))
        xf = run.cols["x"][run.fluid_mask()]
        xf = xf[np.all(np.isfinite(xf), axis=1)]
        out["n_penetrated"] = int(np.sum(self.terrain.contains(xf))) if len(xf) else 0     # fluid in the ground
        try:
            m0 = self._level0_summary()["metrics"]
            for name in LEVEL1_GAUGES:
                g = m0.get("gauges", {}).get(name, {})
                if g:
                    out[f"level0_{name}_peak_rel_error"] = (abs(g["peak_sim_m"] - g["peak_lab_m"])
                                                            / abs(g["peak_lab_m"]))
                    out[f"level0_{name}_peak_t_error"] = abs(g["t_peak_sim_s"] - g["t_peak_lab_s"])
            if "runup_rel_error" in m0:
                out["level0_runup_rel_error_p1"] = m0["runup_rel_error"]
        except (OSError, ValueError, KeyError):
            pass
        return out

    def plots(self, run, plot_dir):
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        t0 = self.params.t_start
        try:
            t_lab, lab = read_lab_gauges(data.path("okushiri_monai", "output_ch5-7-9_anuga.txt", self._dd()))
        except data.DataError:
            return []
        import csv
        l0 = {}
        try:
            with open(os.path.join(self.params.level0_dir(), "probes.csv")) as fh:
                rows = list(csv.reader(fh))
            a = np.array([[float(v) for v in r] for r in rows[1:]])
            l0 = {k: a[:, i] for i, k in enumerate(rows[0])}
        except (OSError, ValueError):
            pass
        fig, axs = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
        for ax, name in zip(axs, ("ch5", "ch7", "ch9")):
            ax.plot(t_lab, 100 * lab[name], "k-", lw=1, label="lab")
            if name in l0:
                ax.plot(l0["t"], 100 * l0[name], "b--", lw=1, label="Level-0")
            if name in run.probe_values:
                ax.plot(run.probe_t + t0, 100 * run.probe_values[name], "r-", lw=1, label="Level-1")
            ax.set_ylabel(f"{name} eta (cm)")
            ax.set_xlim(t0 - 1, t0 + max(run.probe_t[-1], 1.0))
            ax.legend(fontsize=8, loc="upper left")
        axs[-1].set_xlabel("t (s)")
        fig.tight_layout()
        path = os.path.join(plot_dir, "gauges_vs_lab.png")
        fig.savefig(path, dpi=110)
        plt.close(fig)
        return [path]


CASE = MonaiMultilevel
