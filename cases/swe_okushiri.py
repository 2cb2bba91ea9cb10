"""Monai valley 1/400 lab benchmark (Okushiri 1993; NTHMP BP7): 393 x 244 cells at dx = 0.014 m, ~1 min.

The CRIEPI tank (5.488 m x 3.402 m, Liu, Yeh & Synolakis 2008, pp. 223-230): the measured incident level
``Benchmark_2_input.txt`` is imposed at x = 0 as the water level of a ghost cell (boundary kind ``level``)
until t = 22.5 s, then that side radiates (``open``); the other three sides are reflective walls. The grid is
the benchmark's own ``Benchmark_2_Bathymetry.asc`` (elevation, positive up; values on the nodes), read through
:mod:`tisph.swe.bathymetry` and the data registry. Manning n = 0.01 s m^-1/3 is assumed for the lab bed (not
fitted; ``--set manning=0`` gives the frictionless run).

Checks: gauges ch5 (4.521, 1.196), ch7 (4.521, 1.696), ch9 (4.521, 2.196) against the lab records
(``output_ch5-7-9_anuga.txt``, cm; each record's mean over t < 5 s, the gauge's zero offset of 0.2-0.35 cm,
is removed): ``gauge_peak_rel_error`` (max over the three gauges of |peak_sim - peak_lab| / peak_lab, peaks
over t <= t_end) and ``gauge_peak_time_error`` (s); ``runup_max``, the highest water level on land wetted
(max depth > 1 mm) within 0.1 m of the observed run-up point (5.1575, 1.88), against the mean of the six
observed runs 0.0896 m (``OBS_RUNUP.txt``, Matsuyama & Tanaka 2001): ``runup_rel_error``.
"""
from dataclasses import dataclass

import math

import numpy as np

from tisph import data
from tisph.case import Probe
from tisph.swe.bathymetry import read as read_bathymetry
from tisph.swe.case import InflowLine, SWECase, SWEParams, SWEScene
from tisph.swe.inflow import parse_polyline
from tisph.swe.sources import BoundarySeries

GAUGES = {"ch5": (4.521, 1.196), "ch7": (4.521, 1.696), "ch9": (4.521, 2.196)}
RUNUP_POINT = (5.1575, 1.88)


@dataclass
class Params(SWEParams):
    t_end: float = 25.0
    manning: float = 0.01
    coarsen: int = 1             # take every k-th node of the 0.014 m grid
    input_until: float = 22.5    # s: the measured input, then an open boundary (benchmark description)
    inflow_kind: str = "level"   # level: the input is the total level at x = 0; inflow: it is the incident wave
    probe_every: float = 0.05    # s, the lab's sampling
    runup_radius: float = 0.1    # m
    runup_depth: float = 1.0e-3  # m: a land cell counts as reached when its max flow depth exceeds this
    inflow_line: str = "4.0,0.3 4.0,3.1"  # the inflow-line record's polyline "x,y x,y ..." (m; "": none)
    inflow_d0: float = 0.01      # m, the Level-1 spacing for that record
    data_dir: str = ""

    def validate(self):
        errs = super().validate()
        if self.coarsen < 1:
            errs.append("coarsen must be >= 1")
        try:
            v = parse_polyline(self.inflow_line) if self.inflow_line.strip() else []
            if any(not (0.0 <= x <= 5.488 and 0.0 <= y <= 3.402) for x, y in v):
                errs.append(f"the inflow line {self.inflow_line!r} leaves the basin (0-5.488 m x 0-3.402 m)")
        except ValueError as exc:
            errs.append(str(exc))
        if self.inflow_kind not in ("level", "inflow"):
            errs.append("inflow_kind must be level or inflow")
        return errs


def read_lab_gauges(path):
    a = np.loadtxt(path, skiprows=1)
    t = a[:, 0]
    out = {}
    for k, name in enumerate(("ch5", "ch7", "ch9")):
        v = a[:, k + 1] / 100.0                            # cm -> m
        out[name] = v - np.mean(v[t < 5.0])
    return t, out


def read_observed_runup(path, point=RUNUP_POINT):
    """The observed maximum run-ups (m, one per repeat run) at ``point`` from ``OBS_RUNUP.txt``: its rows
    ``x y runup...`` (lab scale; header lines skipped)."""
    with open(path) as fh:
        for line in fh:
            try:
                row = [float(v) for v in line.split()]
            except ValueError:
                continue
            if len(row) > 2 and abs(row[0] - point[0]) < 1e-9 and abs(row[1] - point[1]) < 1e-9:
                return row[2:]
    raise data.DataError(f"{path} has no run-up row at {point}")


def peak(t, v, t_max):
    w = t <= t_max + 1e-9
    i = int(np.argmax(v[w]))
    return float(v[w][i]), float(t[w][i])


class SWEOkushiri(SWECase):
    name = "swe_okushiri"
    Params = Params

    def _dd(self):
        return self.params.data_dir or None

    def build(self):
        p = self.params
        b = read_bathymetry(data.path("okushiri_monai", "Benchmark_2_Bathymetry.asc", self._dd()), fmt="asc",
                            z_positive="up", coarsen=p.coarsen)
        series = BoundarySeries.from_file(data.path("okushiri_monai", "Benchmark_2_input.txt", self._dd()))
        lines = []
        if p.inflow_line.strip():
            lines.append(InflowLine("line", parse_polyline(p.inflow_line), p.inflow_d0))
        return SWEScene(x0=float(b.x[0]), y0=float(b.y[0]), dx=b.dx, dy=b.dy, depth=b.depth,
                        eta=np.zeros_like(b.depth),
                        bc={"left": p.inflow_kind, "right": "wall", "bottom": "wall", "top": "wall"},
                        series={"left": series}, bc_switch={"left": (p.input_until, "open")},
                        inflow_lines=lines)

    def probes(self):
        return [Probe(n, xy, kind="elevation") for n, xy in GAUGES.items()]

    def runup(self, run):
        p = self.params
        X, Y = np.meshgrid(run.x, run.y, indexing="ij")
        near = np.hypot(X - RUNUP_POINT[0], Y - RUNUP_POINT[1]) <= p.runup_radius
        ok = near & (run.depth <= 0) & (run.maps["D_max"] > p.runup_depth)
        if not ok.any():
            return 0.0, (float("nan"), float("nan"))
        em = np.where(ok, run.maps["eta_max"], -np.inf)
        k = np.unravel_index(int(np.argmax(em)), em.shape)
        return float(em[k]), (float(run.x[k[0]]), float(run.y[k[1]]))

    def metrics(self, run):
        t_end = run.summary["t_end"]
        R, where = self.runup(run)
        out = {"runup_max": R, "runup_at": where}
        try:
            obs = float(np.mean(read_observed_runup(data.path("okushiri_monai", "OBS_RUNUP.txt", self._dd()))))
            out.update({"runup_observed_mean": obs, "runup_rel_error": abs(R - obs) / obs})
            t_lab, lab = read_lab_gauges(data.path("okushiri_monai", "output_ch5-7-9_anuga.txt", self._dd()))
        except data.DataError as exc:
            out["reference_data"] = str(exc)
            return out
        rel, dtp, per = [], [], {}
        for name in GAUGES:
            ps, ts = peak(run.probe_t, run.probe_values[name], t_end)
            pl, tl = peak(t_lab, lab[name], t_end)
            rel.append(abs(ps - pl) / pl)
            dtp.append(abs(ts - tl))
            per[name] = {"peak_sim_m": ps, "t_peak_sim_s": ts, "peak_lab_m": pl, "t_peak_lab_s": tl}
        out.update({"gauge_peak_rel_error": float(max(rel)), "gauge_peak_time_error": float(max(dtp)),
                    "gauges": per})
        return out

    def plots(self, run, plot_dir):
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        paths = []
        try:
            t_lab, lab = read_lab_gauges(data.path("okushiri_monai", "output_ch5-7-9_anuga.txt", self._dd()))
        except data.DataError:
            t_lab, lab = None, None
        fig, axs = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
        for ax, name in zip(axs, GAUGES):
            if lab is not None:
                ax.plot(t_lab, 100 * lab[name], "k-", lw=1, label="lab (offset removed)")
            ax.plot(run.probe_t, 100 * run.probe_values[name], "r--", lw=1, label="Level-0")
            ax.set_ylabel(f"{name} eta (cm)")
            ax.set_xlim(0, max(run.probe_t[-1], 1.0))
            ax.legend(fontsize=8, loc="upper left")
        axs[-1].set_xlabel("t (s)")
        fig.tight_layout()
        path = f"{plot_dir}/gauges_vs_lab.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        paths.append(path)
        # maximum inundation, zoom on the valley with the run-up points
        X, Y = np.meshgrid(run.x, run.y, indexing="ij")
        zoom = (X > 4.6) & (X < 5.45) & (Y > 1.3) & (Y < 2.6)
        ix = np.where(zoom.any(axis=1))[0]
        iy = np.where(zoom.any(axis=0))[0]
        sub = np.ix_(ix, iy)
        land = run.depth[sub] <= 0
        dmax = np.where(land & (run.maps["D_max"][sub] > self.params.runup_depth), run.maps["D_max"][sub], np.nan)
        fig, ax = plt.subplots(figsize=(6, 7))
        im = ax.pcolormesh(run.x[ix], run.y[iy], dmax.T, shading="nearest", cmap="Blues")
        cs = ax.contour(run.x[ix], run.y[iy], -run.depth[sub].T, levels=np.arange(0.0, 0.13, 0.02), colors="0.5",
                        linewidths=0.5)
        ax.clabel(cs, fontsize=6)
        ax.plot(*RUNUP_POINT, "r*", ms=12, label="observed max run-up (0.08-0.10 m)")
        for n, xy in GAUGES.items():
            if run.x[ix[0]] <= xy[0] <= run.x[ix[-1]] and run.y[iy[0]] <= xy[1] <= run.y[iy[-1]]:
                ax.plot(*xy, "k^", ms=6)
        fig.colorbar(im, ax=ax, label="max inundation depth (m)")
        ax.set_aspect("equal")
        ax.set_title("Monai valley: maximum inundation", fontsize=9)
        ax.legend(fontsize=7, loc="lower left")
        fig.tight_layout()
        path = f"{plot_dir}/inundation_valley.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        paths.append(path)
        return paths


CASE = SWEOkushiri
