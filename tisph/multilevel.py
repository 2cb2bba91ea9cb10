"""A multi-level run-up case (thesis chapter 5): a Level-0 shallow-water run over the basin drives, through
terrain-following virtual wave makers on the open sides of a box zone, a 3D ISPH run over the zone's terrain.

A site is one small case file: subclass :class:`MultiLevelCase`, give its ``Params`` (derived from
:class:`MultiLevelParams`, with the zone and times as defaults) and

* ``level0_case``: the Level-0 case (a registered name or a case file) and ``level0_params(line, d0, t_end)``:
  the parameters that make it write the inflow-line record ``inflow_line.h5`` along the polyline ``line``
  ("x,y x,y ...", m) at spacing d0 up to Level-0 time t_end;
* ``terrain_grid()``: the elevation grid of the zone (:func:`tisph.swe.bathymetry.read`, elevation positive
  up, the frame and still level z = 0 of Level-0);
* optional: ``gauges`` and ``runup_points`` ({name: (x, y)}), ``lab_gauges()`` ((t, {name: eta})) and
  ``observed_runup()`` ({name: m}) for the metrics.

``scripts/run.py CASE`` then runs (or reuses, :mod:`tisph.chain`) the Level-0 case into ``level0/`` of the run
folder and the Level-1 zone after it. The zone x in [zone_x0, zone_x1], y in [zone_y0, zone_y1] holds water at
rest below z = 0 at Level-0 time ``t_start``; its sides listed in ``open_sides`` are wave makers (one per side,
on one inflow line: the sides must follow each other around the zone), the others vertical walls (the
thesis: no inflow or outflow other than the inflow area). Where two open sides meet, a wall block closes the
corner behind their cells.

Metrics: ``<gauge>_peak_rel_error``, ``<gauge>_peak_t_error`` (Level-1 gauges against the lab over the
Level-1 window), ``runup_rel_error_<point>`` (the run-up probe's maximum against the observed value; None when
no water came within ``runup_radius``), ``volume_balance_rel_error`` (the fluid volume, d0^3 a particle,
plus what the wave makers' cells hold, against the initial volume plus the Level-0 volume through the
lines, the time integral of the record's flux, relative to the fluid volume, worst probe time; ``volume_balance_end`` the signed value at the
end; ``volume_balance_event_rel_error`` the largest error against the largest volume), ``n_lost``, ``n_penetrated`` (fluid
inside the ground at the end), and the same gauge and run-up figures of the Level-0 run alone at the same
points with a ``level0_`` prefix. Outputs besides the usual ones: ``inundation_zone.npz`` (the Level-1
maximum inundation), ``surface_terrain.vtu`` (the ground for ParaView), ``plots/gauges.png`` and
``plots/inundation.png``.
"""
from __future__ import annotations

import csv
import glob
import json
import os
from dataclasses import dataclass

import numpy as np

from .case import Case, CaseError, ISPHParams, Probe
from .chain import Prerequisite
from .geometry import Box, Terrain
from .geometry.scene import band_thickness, solid_scene
from .vwm import InflowPlane, SWELineSource, WaveMakerSpec

SIDES = ("x0", "y1", "x1", "y0")       # clockwise: the zone lies to the right of each side's direction
RECORD = "line"                         # the Level-0 inflow line's name: inflow_line.h5


@dataclass
class MultiLevelParams(ISPHParams):
    d0: float = 0.02
    dt: float = 0.0                 # 0: 0.05 d0 s/m
    t_end: float = 8.0              # s of Level-1 time: Level-0 t_start .. t_start + t_end
    t_start: float = 0.0            # s: the Level-0 time at the Level-1 start (before the wave reaches the zone)
    zone_x0: float = 0.0            # m: the zone, whole numbers of d0
    zone_x1: float = 1.0
    zone_y0: float = 0.0
    zone_y1: float = 1.0
    open_sides: str = "x0"          # the zone's sides that are wave makers (x0, x1, y0, y1; comma-separated)
    column_height: float = 0.12     # m: the wave makers' rows above each line position's bed
    wall_top: float = 0.2           # m: the zone's walls reach above the highest water
    runup_radius: float = 0.05      # m: the run-up at a point is the highest ground under fluid this close
    probe_every: float = 0.05       # s
    level0: str = ""                # the Level-0 run folder ("": level0/ in this run's folder)

    def auto_dt(self):
        return 0.05 * self.d0

    def sides(self):
        return [s.strip() for s in self.open_sides.split(",") if s.strip()]

    def validate(self):
        errs = []
        for nm in ("zone_x0", "zone_x1", "zone_y0", "zone_y1", "column_height"):
            v = getattr(self, nm) / self.d0 if self.d0 > 0 else 0.5
            if abs(v - round(v)) > 1e-6:
                errs.append(f"{nm} = {getattr(self, nm):g} must be a whole number of d0 = {self.d0:g}")
        if not (self.zone_x0 < self.zone_x1 and self.zone_y0 < self.zone_y1):
            errs.append("the zone needs zone_x0 < zone_x1 and zone_y0 < zone_y1")
        sides = self.sides()
        bad = [s for s in sides if s not in SIDES]
        if bad or not sides:
            errs.append(f"open_sides = {self.open_sides!r}: name one or more of x0, x1, y0, y1")
        elif len(set(sides)) != len(sides):
            errs.append(f"open_sides = {self.open_sides!r} names a side twice")
        elif _chain(sides) is None:
            errs.append(f"open_sides = {self.open_sides!r}: the open sides must follow each other around the zone "
                        "(one inflow line)")
        if self.t_start < 0:
            errs.append(f"t_start must be >= 0 (got {self.t_start:g})")
        if not self.wall_top > 0:
            errs.append(f"wall_top must lie above the still level z = 0 (got {self.wall_top:g})")
        if not self.runup_radius > 0:
            errs.append(f"runup_radius must be positive (got {self.runup_radius:g})")
        errs += super().validate()
        return errs


def _chain(sides):
    """The open sides in clockwise order as one chain (a list), or None when they are not contiguous."""
    if len(sides) == 4:
        return list(SIDES)
    k = [SIDES.index(s) for s in sides]
    for start in k:
        run = [SIDES[(start + i) % 4] for i in range(len(k))]
        if set(run) == set(sides):
            return run
    return None


def _side_ends(p, side):
    """The side's ends in its clockwise direction of travel."""
    x0, x1, y0, y1 = p.zone_x0, p.zone_x1, p.zone_y0, p.zone_y1
    return {"x0": ((x0, y0), (x0, y1)), "y1": ((x0, y1), (x1, y1)),
            "x1": ((x1, y1), (x1, y0)), "y0": ((x1, y0), (x0, y0))}[side]


def peak(t, v, t_max):
    """Largest value of the series up to t_max and its time."""
    w = np.isfinite(v) & (t <= t_max + 1e-9)
    if not w.any():
        return float("nan"), float("nan")
    i = int(np.argmax(np.where(w, v, -np.inf)))
    return float(v[i]), float(t[i])


class MultiLevelCase(Case):
    name = "multilevel"
    Params = MultiLevelParams
    level0_case = ""
    gauges: dict = {}
    runup_points: dict = {}

    # ------------------------------------------------------------ what a site gives
    def level0_params(self, line: str, d0: float, t_end: float) -> dict:
        raise CaseError(f"case {self.name} defines no level0_params(line, d0, t_end): the parameters that make its "
                        "Level-0 case write the inflow line (docs/guide.md, A multi-level site)")

    def terrain_grid(self):
        raise CaseError(f"case {self.name} defines no terrain_grid(): the elevation grid of its zone "
                        "(docs/guide.md, A multi-level site)")

    def lab_gauges(self):
        return None

    def observed_runup(self):
        return None

    # ------------------------------------------------------------ the chain
    def inflow_vertices(self):
        chain = _chain(self.params.sides())
        v = [_side_ends(self.params, chain[0])[0]] + [_side_ends(self.params, s)[1] for s in chain]
        return v

    def level0_dir(self):
        if self.params.level0:
            return self.params.level0
        return os.path.join(getattr(self, "run_dir", None) or os.path.join("runs", self.name), "level0")

    def prerequisites(self):
        """The Level-0 run; one with the same parameters in another run folder beside this one is reused."""
        p = self.params
        if not self.level0_case:
            raise CaseError(f"case {self.name} names no level0_case (the Level-0 case that writes its inflow line)")
        line = " ".join(f"{x:.9g},{y:.9g}" for x, y in self.inflow_vertices())
        out = self.level0_dir()
        root = os.path.dirname(os.path.dirname(os.path.abspath(out)))
        reuse = tuple(sorted(glob.glob(os.path.join(root, "*", os.path.basename(out)))))
        return [Prerequisite(self.level0_case, out, self.level0_params(line, p.d0, p.t_start + p.t_end), reuse)]

    def record_path(self):
        return os.path.join(self.level0_dir(), f"inflow_{RECORD}.h5")

    def build(self):
        p = self.params
        d0 = p.d0
        t = band_thickness(d0, p.h_factor)
        m = t + 2 * d0                                  # the terrain and walls reach past the zone's corners
        x0, x1, y0, y1 = p.zone_x0, p.zone_x1, p.zone_y0, p.zone_y1
        grid = self.terrain_grid()
        crop = (max(x0 - m, grid.x[0]), min(x1 + m, grid.x[-1]), max(y0 - m, grid.y[0]), min(y1 + m, grid.y[-1]))
        self.terrain = Terrain(grid, crop, d0)
        z_lo = self.z_lo = float(self.terrain.z.min())
        if z_lo >= 0:
            raise CaseError(f"the zone's ground lies above the still level everywhere (lowest {z_lo:g} m): "
                            "no water to start from; move the zone seaward")
        top = p.wall_top
        open_ = set(p.sides())
        slabs = {"x0": Box((x0 - m, y0 - m, z_lo - t), (x0, y1 + m, top)),
                 "x1": Box((x1, y0 - m, z_lo - t), (x1 + m, y1 + m, top)),
                 "y0": Box((x0 - m, y0 - m, z_lo - t), (x1 + m, y0, top)),
                 "y1": Box((x0 - m, y1, z_lo - t), (x1 + m, y1 + m, top))}
        solid = self.terrain
        for side in SIDES:
            if side not in open_:
                solid = solid | slabs[side]
        corners = {("x0", "y0"): ((x0 - m, y0 - m), (x0, y0)), ("x0", "y1"): ((x0 - m, y1), (x0, y1 + m)),
                   ("x1", "y0"): ((x1, y0 - m), (x1 + m, y0)), ("x1", "y1"): ((x1, y1), (x1 + m, y1 + m))}
        for (a, b), (lo, hi) in corners.items():
            if a in open_ and b in open_:
                solid = solid | Box((lo[0], lo[1], z_lo - t), (hi[0], hi[1], top))
        grow = {s: (5 * d0 if s in open_ else t) for s in SIDES}
        dom_lo = (x0 - grow["x0"], y0 - grow["y0"], z_lo - t)
        dom_hi = (x1 + grow["x1"], y1 + grow["y1"], top + t)
        reach = {s: (4 * d0 if s in open_ else 0.0) for s in SIDES}
        wet = ((x0 - reach["x0"], y0 - reach["y0"], z_lo - d0), (x1 + reach["x1"], y1 + reach["y1"], top))
        sc, self.band = solid_scene(solid, d0, p.h_factor, (x0, y0, z_lo), (x1, y1, 0.0), dom_lo, dom_hi,
                                    wet_box=wet)
        self.n_fluid0 = len(sc.fluid_x)
        path = self.record_path()
        if not os.path.isfile(path):
            raise CaseError(f"the Level-0 inflow-line record {path} is missing (its run folder is incomplete; "
                            "delete it to have it made again)")
        specs = []
        for plane in InflowPlane.along_polyline(self.inflow_vertices(), p.column_height, d0, z=0.0,
                                                bed=self.terrain.elevation):
            try:
                src = SWELineSource(path, plane, z_still=0.0, rho0=p.rho0, g=p.g, t_start=p.t_start)
            except (OSError, ValueError) as exc:
                raise CaseError(f"cannot use the Level-0 record: {exc}") from exc
            specs.append(WaveMakerSpec(plane, src, version=2))
        sc.wavemaker = specs
        sc.surfaces = {"terrain": self.terrain.surface()}
        return sc

    def probes(self):
        p = self.params
        inside = {n: xy for n, xy in self.gauges.items()
                  if p.zone_x0 < xy[0] < p.zone_x1 and p.zone_y0 < xy[1] < p.zone_y1}
        # searched from the ground up: a dry gauge reads its ground
        out = [Probe(n, (x, y, 0.0), kind="elevation",
                     z_range=(float(self.terrain.elevation(np.array([x]), np.array([y]))[0]), p.wall_top))
               for n, (x, y) in inside.items()]
        out += [Probe(f"runup_{k}", (x, y, 0.0), kind="runup", radius=p.runup_radius, ground=self.terrain.elevation)
                for k, (x, y) in self.runup_points.items()]
        out.append(Probe("zone", (p.zone_x0, p.zone_y0, 0.0), kind="inundation", box_hi=(p.zone_x1, p.zone_y1, 0.0),
                         ground=self.terrain.elevation))
        return out

    # ------------------------------------------------------------ metrics
    def _level0(self, folder=None):
        """A Level-0 run's gauge series (probes.csv) and maps (maps.npz), as far as they are there."""
        g, maps = {}, None
        d = folder or self.level0_dir()
        try:
            with open(os.path.join(d, "probes.csv")) as fh:
                rows = list(csv.reader(fh))
            a = np.array([[float(v) for v in r] for r in rows[1:]])
            g = {k: a[:, i] for i, k in enumerate(rows[0])}
        except (OSError, ValueError, IndexError):
            pass
        try:
            maps = dict(np.load(os.path.join(d, "maps.npz")))
        except (OSError, ValueError):
            pass
        return g, maps

    def level0_runup(self, maps, xy, threshold=1.0e-3, radius=None):
        """Level-0 run-up near a point, defined as Level-1's: the highest ground (z = -depth > 0) among the
        cells within ``radius`` (default ``runup_radius``) whose maximum water depth exceeded ``threshold``;
        None when none was reached."""
        r = self.params.runup_radius if radius is None else radius
        X, Y = np.meshgrid(maps["x"], maps["y"], indexing="ij")
        ok = (np.hypot(X - xy[0], Y - xy[1]) <= r) & (maps["depth"] <= 0) & (maps["max_depth"] > threshold)
        return float(-maps["depth"][ok].min()) if ok.any() else None

    def runup_sensitivity(self, inundation, maps):
        """The run-up at each point from the inundation maps, for radii 0.5, 1 and 2 runup_radius and, in
        Level-1, for water that touched the ground (any depth) or stood 0.5 d0 or d0 deep; in Level-0 for
        depth thresholds 1 mm (the default), 0.1 mm and 5 mm."""
        out = {}
        p = self.params
        for k, xy in self.runup_points.items():
            row = {}
            for f in (0.5, 1.0, 2.0):
                r = f * p.runup_radius
                if inundation is not None:
                    X, Y = np.meshgrid(inundation["x"], inundation["y"], indexing="ij")
                    near = np.hypot(X - xy[0], Y - xy[1]) <= r
                    for lbl, dmin in (("touch", -1.0), ("0.5d0", 0.5 * p.d0), ("1d0", p.d0)):
                        ok = near & np.isfinite(inundation["max_depth"]) & (np.nan_to_num(inundation["max_depth"],
                                                                                           nan=-1.0) > dmin)
                        row[f"level1_r{f:g}_{lbl}"] = float(inundation["ground"][ok].max()) if ok.any() else None
                if maps is not None:
                    for th in (1e-4, 1e-3, 5e-3):
                        row[f"level0_r{f:g}_{th:g}m"] = self.level0_runup(maps, xy, th, r)
            out[k] = row
        return out

    def level0_metrics(self, folder=None, t_max=None):
        """The gauge and run-up figures of a Level-0 run alone (``folder``: this case's Level-0 run by default)
        over the Level-1 window [t_start, t_max], named ``level0_...``, with its wall time and rate."""
        p = self.params
        t0 = p.t_start
        t_max = p.t_start + p.t_end if t_max is None else t_max
        lab = self.lab_gauges()
        l0, maps = self._level0(folder)
        out = {}
        for name in self.gauges:
            if lab is None or name not in lab[1] or name not in l0:
                continue
            w = (lab[0] >= t0) & (lab[0] <= t_max)
            pl, tpl = peak(lab[0][w], lab[1][name][w], t_max)
            w0 = (l0["t"] >= t0) & (l0["t"] <= t_max)
            p0, t0p = peak(l0["t"][w0], l0[name][w0], t_max)
            out[f"level0_{name}_peak_m"] = p0
            out[f"level0_{name}_peak_rel_error"] = abs(p0 - pl) / abs(pl)
            out[f"level0_{name}_peak_t_error"] = abs(t0p - tpl)
        obs = self.observed_runup() or {}
        for k, xy in self.runup_points.items():
            r0 = self.level0_runup(maps, xy) if maps is not None else None
            out[f"level0_runup_{k}_m"] = r0
            if k in obs:
                out[f"level0_runup_rel_error_{k}"] = abs(r0 - obs[k]) / obs[k] if r0 is not None else None
        try:
            with open(os.path.join(folder or self.level0_dir(), "summary.json")) as fh:
                s0 = json.load(fh)
            out["level0_wall_time_s"] = s0.get("wall_time_s")
            out["level0_cell_updates_per_s"] = s0.get("cell_updates_per_s")
        except (OSError, ValueError):
            pass
        return out

    def metrics(self, run):
        p = self.params
        out = {}
        t0 = p.t_start
        tl = run.probe_t + t0                              # Level-0 time
        t_max = float(tl[-1])
        lab = self.lab_gauges()
        for name in self.gauges:
            if name not in run.probe_values or lab is None or name not in lab[1]:
                continue
            t_lab, series = lab[0], lab[1][name]
            w = (t_lab >= t0) & (t_lab <= t_max)
            pl, tpl = peak(t_lab[w], series[w], t_max)
            ps, ts = peak(tl, run.probe_values[name], t_max)
            out[f"{name}_peak_m"] = ps
            out[f"{name}_peak_rel_error"] = abs(ps - pl) / abs(pl)
            out[f"{name}_peak_t_error"] = abs(ts - tpl)
        obs = self.observed_runup() or {}
        for k in self.runup_points:
            col = run.probe_values[f"runup_{k}"]
            reached = np.isfinite(col)
            r = float(col[reached].max()) if reached.any() else None    # None: no water came that close
            out[f"runup_{k}_m"] = r
            if k in obs:
                out[f"runup_{k}_observed_m"] = obs[k]
                out[f"runup_rel_error_{k}"] = abs(r - obs[k]) / obs[k] if r is not None else None
        # the fluid volume in the zone against its initial volume plus the Level-0 volume through the line
        pv = run.probe_values
        v_in = sum(v for c, v in pv.items() if c.startswith("vwm_volume_in"))
        vol = pv["n_fluid"] * p.d0 ** 3 + sum(v for c, v in pv.items() if c.startswith("vwm_volume_pending"))
        bal = (vol - (self.n_fluid0 * p.d0 ** 3 + v_in)) / np.maximum(vol, p.d0 ** 3)
        out["volume_balance_rel_error"] = float(np.max(np.abs(bal)))
        out["volume_balance_end"] = float(bal[-1])
        # the same error against the largest volume of the event (the worst relative error falls where the zone
        # holds least: before the wave, when the zone, started at rest at the still level, drains its own way)
        err = vol - (self.n_fluid0 * p.d0 ** 3 + v_in)
        out["volume_balance_event_rel_error"] = float(np.max(np.abs(err)) / np.max(vol))
        out["n_lost"] = int(run.summary.get("n_lost", 0))
        xf = run.cols["x"][run.fluid_mask()]
        xf = xf[np.all(np.isfinite(xf), axis=1)]
        out["n_penetrated"] = int(np.sum(self.terrain.contains(xf))) if len(xf) else 0
        out.update(self.level0_metrics(t_max=t_max))
        out["runup_sensitivity"] = self.runup_sensitivity(run.extra.get("maps", {}).get("zone"), self._level0()[1])
        out["level1_wall_time_s"] = run.summary.get("wall_time_s")
        out["level1_particle_steps_per_s"] = run.summary.get("particle_steps_per_s")
        return out

    # ------------------------------------------------------------ plots
    def plots(self, run, plot_dir):
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        paths = []
        t0 = self.params.t_start
        lab = self.lab_gauges()
        l0, maps = self._level0()
        names = [n for n in self.gauges if (lab is not None and n in lab[1]) or n in l0 or n in run.probe_values]
        if names:
            fig, axs = plt.subplots(len(names), 1, figsize=(8, 2.4 * len(names) + 0.6), sharex=True, squeeze=False)
            for ax, name in zip(axs[:, 0], names):
                if lab is not None and name in lab[1]:
                    ax.plot(lab[0], 100 * lab[1][name], "k-", lw=1, label="lab")
                if name in l0:
                    ax.plot(l0["t"], 100 * l0[name], "b--", lw=1, label="Level-0")
                if name in run.probe_values:
                    x, y = self.gauges[name]
                    ground = float(self.terrain.elevation(np.array([x]), np.array([y]))[0])
                    v = np.where(run.probe_values[name] > ground + 1e-9, run.probe_values[name], np.nan)
                    ax.plot(run.probe_t + t0, 100 * v, "r-", lw=1, label="Level-1 (gaps: dry)")
                ax.set_ylabel(f"{name}: eta (cm)")
                ax.set_xlim(t0 - 1, t0 + max(run.probe_t[-1], 1.0))
                ax.legend(fontsize=8, loc="upper left")
            axs[-1, 0].set_xlabel("t (s, Level-0 time)")
            fig.tight_layout()
            path = os.path.join(plot_dir, "gauges.png")
            fig.savefig(path, dpi=110)
            plt.close(fig)
            paths.append(path)
        paths.append(self._inundation_plot(run, plot_dir, maps, plt))
        return paths

    def _inundation_plot(self, run, plot_dir, maps, plt):
        p = self.params
        m = run.extra.get("maps", {}).get("zone")
        fig, ax = plt.subplots(figsize=(7, 7 * (p.zone_y1 - p.zone_y0) / (p.zone_x1 - p.zone_x0) + 0.8))
        tx, ty, tz = self.terrain.x, self.terrain.y, self.terrain.z
        cs = ax.contour(tx, ty, tz.T, levels=np.arange(np.floor(tz.min() / 0.01) * 0.01, tz.max(), 0.01),
                        colors="0.6", linewidths=0.5)
        ax.clabel(cs, cs.levels[::3], fontsize=6, fmt=lambda v: f"{100 * v:.0f}")
        ax.contour(tx, ty, tz.T, levels=[0.0], colors="k", linewidths=1.2)
        if m is not None:
            d = np.where(m["ground"] > 0, m["max_depth"], np.nan)           # on land only
            im = ax.pcolormesh(m["x"], m["y"], 100 * d.T, shading="nearest", cmap="Blues", alpha=0.8)
            fig.colorbar(im, ax=ax, label="Level-1 max inundation depth on land (cm)", shrink=0.8)
        if maps is not None:
            land = np.where(maps["depth"] <= 0, (maps["max_depth"] > 1e-3).astype(float), np.nan)
            ax.contour(maps["x"], maps["y"], land.T, levels=[0.5], colors="tab:orange", linewidths=1.2)
            ax.plot([], [], color="tab:orange", label="Level-0 inundation limit (depth > 1 mm)")
        obs = self.observed_runup() or {}
        for k, (x, y) in self.runup_points.items():
            ax.plot(x, y, "r^", ms=8)
            ax.annotate(f"{k}" + (f" {100 * obs[k]:.1f} cm" if k in obs else ""), (x, y), textcoords="offset points",
                        xytext=(5, 5), fontsize=8, color="r")
        ax.plot([], [], "r^", label="observed run-up")
        ax.plot([], [], "k-", label="still shoreline (z = 0)")
        ax.set_xlim(p.zone_x0, p.zone_x1)
        ax.set_ylim(p.zone_y0, p.zone_y1)
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.legend(fontsize=7, loc="lower left")
        ax.set_title("maximum inundation; ground contours every 1 cm")
        fig.tight_layout()
        path = os.path.join(plot_dir, "inundation.png")
        fig.savefig(path, dpi=110)
        plt.close(fig)
        return path
