"""SWESimulation: the run policy around :class:`tisph.swe.model.SWEModel` (mirrors tisph.simulation).

Loop: one leap-frog step per iteration with named schedules: ``gauges`` (every ``probe_every`` s, every step
when 0), ``inflow record`` (every ``record_every`` s), ``snapshots`` (every ``output_every`` s; none when 0),
``guard`` (every 20 steps: NaN and the Courant number (sqrt(g D) + |u|) dt / dx <= courant_max, over cells
deeper than 1 % of the largest initial depth: thin shoreline films are left to the positivity limit) and
``progress`` (stderr, about every 2 s). ``finally`` writes summary.json (status ok/failed with the reason),
probes.csv (t, then one column per gauge, eta in m), maps.npz (eta_max, inundation depth max, arrival time)
and the map PNGs.

Outputs in the run folder: ``summary.json``, ``probes.csv``, ``maps.npz`` (x, y, depth, eta_max,
max_inundation_depth (NaN off land), max_depth, arrival_time (s, NaN: never)), ``plots/`` (maps + the case's
figures), ``snapshots/swe_snapshots.h5`` (x, y, depth, t, eta/u/v (T, ny, nx), x fastest) with an XDMF sidecar
``swe_snapshots.xdmf`` for ParaView, and ``inflow_<name>.h5``
(:mod:`tisph.swe.inflow`).
"""
from __future__ import annotations

import math
import os
import sys
import time
from dataclasses import dataclass, field

import numpy as np
import taichi as ti

from .. import backend
from ..errors import CaseError, StepFailure
from ..params import fingerprint, params_to_dict
from ..io import metadata
from ..io.run_output import loop_phases, write_probes, write_summary
from .inflow import InflowLineWriter, StaggeredSampler
from .model import BC_KINDS, SIDES, SWEModel

GUARD_EVERY = 20


@dataclass
class SWERunResult:
    case: object
    params: object
    scene: object
    x: np.ndarray
    y: np.ndarray
    depth: np.ndarray
    state: dict                # final eta, D, h, M, N, Mp, Np
    maps: dict                 # eta_max, D_max, arrival_time (nx, ny)
    probe_t: np.ndarray
    probe_values: dict
    summary: dict
    dt: float
    out_dir: str = ""
    extra: dict = field(default_factory=dict)


def cfl_dt(dx, dy, h_max, g=9.81, cfl=0.5):
    """dt = cfl min(dx, dy) / sqrt(2 g h_max): the 2D leap-frog limit (Courant 1/sqrt(2)) times cfl."""
    return cfl * min(dx, dy) / math.sqrt(2.0 * g * max(h_max, 1e-6))


class SWESimulation:
    def __init__(self, case, out_dir: str, quiet: bool = False, threads: int | None = None):
        self.case = case
        self.params = p = case.params
        self.out_dir = out_dir
        self.quiet = quiet
        self.threads = threads
        t0 = time.perf_counter()
        sc = case.build()
        sc.check()
        self.scene = sc
        depth = np.asarray(sc.depth, dtype=np.float64)
        eta = np.zeros_like(depth) if sc.eta is None else np.asarray(sc.eta, dtype=np.float64)
        eta = np.maximum(eta, -depth)
        self.depth = depth
        manning = p.manning if sc.manning is None else sc.manning
        self.model = SWEModel(sc.nx, sc.ny, sc.dx, sc.dy, g=p.g, eps_dry=p.eps_dry, u_max=p.u_max, bc=sc.bc,
                              convection=bool(getattr(p, "convection", True)),
                              convection_depth=str(p.convection_depth),
                              conv_depth=float(getattr(p, "conv_depth", 0.0)))
        self.model.set_state(depth, eta, sc.M, sc.N, manning)
        wet = eta + depth > p.eps_dry
        if not wet.any():
            raise CaseError("the scene has no wet cell")
        h_max = float(np.max((eta + depth)[wet]))
        self.t_end = float(p.t_end)
        self.guard_depth = getattr(p, "guard_depth", 0.0) or 0.01 * h_max
        if p.dt > 0:
            dt = p.dt
            self.n_steps = max(1, int(math.ceil(self.t_end / dt - 1e-9)))
            self.dt = self.t_end / self.n_steps
        else:
            # from the CFL limit, shortened so that the smallest output interval is a whole number of steps
            # (gauges, records and snapshots then fall on their nominal times)
            dt = cfl_dt(sc.dx, sc.dy, h_max, p.g, p.cfl)
            every = [v for v in (p.probe_every, p.record_every, p.output_every) if v > 0]
            if every:
                dt = min(every) / math.ceil(min(every) / dt - 1e-9)
                self.n_steps = max(1, int(math.ceil(self.t_end / dt - 1e-6)))
                self.dt = dt
            else:
                self.n_steps = max(1, int(math.ceil(self.t_end / dt - 1e-9)))
                self.dt = self.t_end / self.n_steps
        thr = p.arrival_threshold
        if thr <= 0:
            e0 = float(np.max(np.abs(eta[wet]))) if wet.any() else 0.0
            thr = max(1e-3, 0.01 * e0)
        self.arrival = thr
        probes = case.probes()
        self.probe_names = [pr.name for pr in probes]
        pts = np.array([pr.point[:2] for pr in probes], dtype=np.float64).reshape(-1, 2)
        lo = (sc.x0 - 0.5 * sc.dx, sc.y0 - 0.5 * sc.dy)
        hi = (sc.x0 + (sc.nx - 0.5) * sc.dx, sc.y0 + (sc.ny - 0.5) * sc.dy)
        for pr, q in zip(probes, pts):
            if not (lo[0] <= q[0] <= hi[0] and lo[1] <= q[1] <= hi[1]):
                raise CaseError(f"gauge {pr.name} at ({q[0]:g}, {q[1]:g}) lies outside the grid")
        self.gauges = StaggeredSampler(pts, sc.x0, sc.y0, sc.dx, sc.dy, sc.nx, sc.ny, p.eps_dry) if len(pts) else None
        self.probe_t, self.probe_rows = [], []
        os.makedirs(out_dir, exist_ok=True)
        self.records = []
        for line in sc.inflow_lines:
            try:
                self.records.append(InflowLineWriter(os.path.join(out_dir, f"inflow_{line.name}.h5"), line.name,
                                                     line.vertices, line.d0,
                                                     (sc.x0, sc.y0, sc.dx, sc.dy, sc.nx, sc.ny), depth, p.g,
                                                     p.eps_dry))
            except ValueError as exc:
                raise CaseError(str(exc)) from None
        self.snap = None
        self._build_s = time.perf_counter() - t0
        self.timers = {"continuity": 0.0, "momentum": 0.0, "commit": 0.0, "output": 0.0}
        self.t = 0.0
        self.step_count = 0
        self.max_courant = 0.0

    # ------------------------------------------------------------------ schedules
    def _levels(self, t_eta):
        sc = self.scene
        out = []
        for side in SIDES:
            f = sc.series.get(side)
            kind = sc.bc.get(side, "wall")
            if f is None:
                out.append(0.0)
            else:
                out.append(float(f(t_eta if kind == "level" else t_eta + 0.5 * self.dt)))
        return out

    def _sample_gauges(self):
        if self.gauges is None:
            self.probe_t.append(self.t)
            self.probe_rows.append([])
            return
        eta = self.model.eta.to_numpy()
        self.probe_t.append(self.t)
        self.probe_rows.append(self.gauges.cells(eta))

    def _aligned(self):
        s = self.model.state()
        if self.step_count == 0:
            return s, s["M"], s["N"]
        return s, 0.5 * (s["M"] + s["Mp"]), 0.5 * (s["N"] + s["Np"])

    def _record(self):
        s, Ma, Na = self._aligned()
        for r in self.records:
            r.write(self.t, s["eta"], s["D"], Ma, Na)

    def _capture(self, times):
        s, Ma, Na = self._aligned()
        for tc in times:
            self.captures[tc] = {"t": self.t, "eta": s["eta"], "D": s["D"], "M": Ma, "N": Na}

    def _snapshot(self):
        """Append eta, u, v (cell centres, M and N time-aligned) to snapshots/swe_snapshots.h5, stored as
        (T, ny, nx) so that x varies fastest (the XDMF sidecar written at the end opens it in ParaView)."""
        import h5py
        s, Ma, Na = self._aligned()
        D = s["D"]
        wet = D > self.params.eps_dry
        Dd = np.where(wet, D, 1.0)
        u = np.where(wet, 0.5 * (Ma[1:, :] + Ma[:-1, :]) / Dd, 0.0)
        v = np.where(wet, 0.5 * (Na[:, 1:] + Na[:, :-1]) / Dd, 0.0)
        if self.snap is None:
            folder = os.path.join(self.out_dir, "snapshots")
            os.makedirs(folder, exist_ok=True)
            self.snap = h5py.File(os.path.join(folder, "swe_snapshots.h5"), "w")
            f = self.snap
            f.attrs["layout"] = "eta[t, j, i] at x = x[i], y = y[j] (x fastest); u, v depth-averaged, m/s"
            f["x"], f["y"], f["depth"] = self.scene.x, self.scene.y, self.depth.T
            f.create_dataset("t", shape=(0,), maxshape=(None,), dtype="f8")
            shp = (self.scene.ny, self.scene.nx)
            for k in ("eta", "u", "v"):
                f.create_dataset(k, shape=(0,) + shp, maxshape=(None,) + shp, dtype="f4", chunks=(1,) + shp,
                                 compression="gzip", compression_opts=1)
        f = self.snap
        k = f["t"].shape[0]
        f["t"].resize((k + 1,))
        f["t"][k] = self.t
        for name, a in (("eta", s["eta"]), ("u", u), ("v", v)):
            f[name].resize((k + 1,) + a.T.shape)
            f[name][k] = a.T

    def _write_xdmf(self, times):
        """snapshots/swe_snapshots.xdmf: a temporal collection of 2D co-rectilinear grids whose attributes are
        hyperslabs of the HDF5 datasets (ParaView/VisIt open it with the XDMF reader)."""
        sc = self.scene
        ny, nx = sc.ny, sc.nx
        grids = []
        for k, t in enumerate(times):
            attrs = []
            for name in ("eta", "u", "v"):
                attrs.append(
                    f'<Attribute Name="{name}" AttributeType="Scalar" Center="Node"><DataItem ItemType="HyperSlab" '
                    f'Dimensions="{ny} {nx}" Type="HyperSlab"><DataItem Dimensions="3 3" Format="XML">{k} 0 0 1 1 1 '
                    f'1 {ny} {nx}</DataItem><DataItem Dimensions="{len(times)} {ny} {nx}" NumberType="Float" '
                    f'Precision="4" Format="HDF">swe_snapshots.h5:/{name}</DataItem></DataItem></Attribute>')
            attrs.append(f'<Attribute Name="depth" AttributeType="Scalar" Center="Node"><DataItem Dimensions="{ny} {nx}" '
                         f'NumberType="Float" Precision="8" Format="HDF">swe_snapshots.h5:/depth</DataItem></Attribute>')
            grids.append(f'<Grid Name="t{k}" GridType="Uniform"><Time Value="{t:.9g}"/>'
                         f'<Topology TopologyType="2DCoRectMesh" Dimensions="{ny} {nx}"/>'
                         f'<Geometry GeometryType="ORIGIN_DXDY"><DataItem Dimensions="2" Format="XML">{sc.y0!r} {sc.x0!r}'
                         f'</DataItem><DataItem Dimensions="2" Format="XML">{sc.dy!r} {sc.dx!r}</DataItem></Geometry>'
                         + "".join(attrs) + "</Grid>")
        xml = ('<?xml version="1.0" ?>\n<Xdmf Version="3.0"><Domain><Grid Name="swe" GridType="Collection" '
               'CollectionType="Temporal">' + "\n".join(grids) + "</Grid></Domain></Xdmf>\n")
        with open(os.path.join(self.out_dir, "snapshots", "swe_snapshots.xdmf"), "w") as fh:
            fh.write(xml)

    def _progress(self, t0, force=False):
        if self.quiet:
            return
        now = time.perf_counter()
        if not force and now - self._last_progress < 2.0:
            return
        self._last_progress = now
        el = now - t0
        rate = self.step_count / el if el > 0 else 0.0
        eta = (self.t_end - self.t) / max(self.t, 1e-30) * el if self.t > 0 else float("nan")
        print(f"[{self.case.name}] t = {self.t:.4f}/{self.t_end:g} s  step {self.step_count}/{self.n_steps}  "
              f"{rate:.1f} steps/s  Courant {self.last_courant:.3f}  ETA {eta:.0f} s", file=sys.stderr, flush=True)

    def _guard(self):
        c, umax, nan = self.model.diagnostics(self.guard_depth)
        cour = c * self.dt / min(self.scene.dx, self.scene.dy)
        self.last_courant = cour
        self.last_umax = umax
        self.max_courant = max(self.max_courant, cour)
        if nan:
            raise StepFailure(f"NaN in the solution at t = {self.t:.6g} s (step {self.step_count})")
        if cour > self.params.courant_max:
            raise StepFailure(f"Courant number {cour:.3g} > courant_max = {self.params.courant_max:g} at "
                              f"t = {self.t:.6g} s (step {self.step_count}); lower cfl or dt")

    # ------------------------------------------------------------------ main loop
    def run(self) -> SWERunResult:
        p = self.params
        m = self.model
        dt = self.dt
        status, reason = "ok", None
        t_start = time.perf_counter()
        self._last_progress = t_start
        self.last_courant = 0.0
        self.last_umax = 0.0
        probe_stride = max(1, int(round(p.probe_every / dt))) if p.probe_every > 0 else 1
        rec_every = p.record_every if p.record_every > 0 else (p.probe_every if p.probe_every > 0 else 0.0)
        rec_stride = max(1, int(round(rec_every / dt))) if rec_every > 0 else 1
        out_stride = max(1, int(round(p.output_every / dt))) if p.output_every > 0 else 0
        kL, kR, kB, kT = m._kinds
        switches = sorted((float(ts), side, BC_KINDS[kind]) for side, (ts, kind) in self.scene.bc_switch.items())
        self._setup_s = None
        timers = self.timers
        # states the case asks for (``capture_times`` on the case, s): eta, D and time-aligned M, N
        cap = {}
        for tc in getattr(self.case, "capture_times", lambda: [])():
            kc = int(round(tc / dt))
            if 0 <= kc <= self.n_steps:
                cap.setdefault(kc, []).append(float(tc))
        self.captures = {}
        if 0 in cap:
            self._capture(cap[0])
        try:
            self._guard()
            self._sample_gauges()
            if self.records:
                self._record()
            if out_stride:
                self._snapshot()
            for k in range(1, self.n_steps + 1):
                t = (k - 1) * dt
                lv = self._levels(t + dt)
                if switches and t + dt > switches[0][0]:
                    _, side, code = switches.pop(0)
                    kinds = list((kL, kR, kB, kT))
                    kinds[SIDES.index(side)] = code
                    kL, kR, kB, kT = kinds
                a = time.perf_counter()
                m.activity(kL, kR, kB, kT)
                m.continuity(dt, t + dt, self.arrival)
                ti.sync()
                b = time.perf_counter()
                m.momentum(dt, kL, kR, kB, kT, lv[0], lv[1], lv[2], lv[3])
                ti.sync()
                c = time.perf_counter()
                m.commit()
                ti.sync()
                d = time.perf_counter()
                timers["continuity"] += b - a
                timers["momentum"] += c - b
                timers["commit"] += d - c
                self.t = k * dt
                self.step_count = k
                if k == 1:
                    self._setup_s = time.perf_counter() - t_start
                    self._timers_at_setup = dict(timers)
                e = time.perf_counter()
                if k % GUARD_EVERY == 0 or k == self.n_steps:
                    self._guard()
                if k % probe_stride == 0 or k == self.n_steps:
                    self._sample_gauges()
                if self.records and (k % rec_stride == 0 or k == self.n_steps):
                    self._record()
                if out_stride and (k % out_stride == 0 or k == self.n_steps):
                    self._snapshot()
                if k in cap:
                    self._capture(cap[k])
                timers["output"] += time.perf_counter() - e
                self._progress(t_start)
        except StepFailure as exc:
            status, reason = "failed", str(exc)
            if not self.quiet:
                print(f"[{self.case.name}] stopped: {reason}", file=sys.stderr, flush=True)
        finally:
            wall = time.perf_counter() - t_start
            result = self._finish(status, reason, wall)
        return result

    def _finish(self, status, reason, wall):
        p = self.params
        sc = self.scene
        for r in self.records:
            r.close()
        if self.snap is not None:
            times = self.snap["t"][:]
            self.snap.close()
            self.snap = None
            self._write_xdmf(times)
        setup = self._setup_s
        phases, setup, loop_wall, loop_steps = loop_phases(self.timers, getattr(self, "_timers_at_setup", {}), setup,
                                                           wall, self.step_count)
        n_cells = sc.nx * sc.ny
        state = self.model.state()
        maps = self.model.maps()
        wet0 = (np.asarray(sc.eta) if sc.eta is not None else 0.0) + self.depth > p.eps_dry
        summary = {
            "case": self.case.name, "status": status, "params": params_to_dict(p),
            "fingerprint": fingerprint(self.case.name, p),
            "model": "swe",
            "grid": {"nx": sc.nx, "ny": sc.ny, "dx": sc.dx, "dy": sc.dy, "x0": sc.x0, "y0": sc.y0,
                     "n_cells": n_cells, "n_wet_initial": int(np.sum(wet0)), "bc": {s: sc.bc.get(s, "wall")
                                                                                  for s in SIDES}},
            "steps": int(self.step_count), "t_end": float(self.t), "dt": float(self.dt),
            "max_courant": float(self.max_courant),
            "wall_time_s": float(wall), "setup_s": float(setup), "build_s": float(self._build_s),
            "time_per_phase_s": phases,
            "versions": metadata.versions(), "threads": self.threads or backend.default_threads(),
            "run": metadata.run_context(),
            "cell_updates_per_s": float(n_cells * loop_steps / loop_wall) if loop_wall > 0 else 0.0,
            # the step sweeps only the rows' spans of wet cells and of cells with flow (docs/performance.md)
            "active_cell_fraction": (float(self.model.active_sum[None]) / (n_cells * self.step_count)
                                     if self.step_count else 0.0),
            "memory_bytes_per_cell": float(self.model.nbytes_per_cell),
            "arrival_threshold_m": float(self.arrival),
            "metrics": {},
        }
        if reason:
            summary["reason"] = reason
        probe_t = np.array(self.probe_t)
        vals = (np.array(self.probe_rows).reshape(len(self.probe_t), -1) if self.probe_rows
                else np.zeros((0, len(self.probe_names))))
        probe_values = {name: vals[:, i] for i, name in enumerate(self.probe_names)}
        self._write_probes(probe_t, probe_values)
        land = self.depth <= 0
        inund = np.where(land & (maps["D_max"] > p.eps_dry), maps["D_max"], np.nan)
        np.savez_compressed(os.path.join(self.out_dir, "maps.npz"), x=sc.x, y=sc.y, depth=self.depth,
                            eta_max=maps["eta_max"], max_inundation_depth=inund, max_depth=maps["D_max"],
                            arrival_time=maps["arrival_time"])
        res = SWERunResult(self.case, p, sc, sc.x, sc.y, self.depth, state, maps, probe_t, probe_values, summary,
                           self.dt, self.out_dir, extra={"captures": getattr(self, "captures", {})})
        try:
            metrics = self.case.metrics(res) if self.step_count > 0 else {}
            summary["metrics"] = metrics
            plot_dir = os.path.join(self.out_dir, "plots")
            if self.step_count > 0:
                os.makedirs(plot_dir, exist_ok=True)
                paths = map_plots(res, plot_dir) + list(self.case.plots(res, plot_dir) or [])
                summary["plots"] = [os.path.relpath(q, self.out_dir) for q in paths]
        finally:
            write_summary(os.path.join(self.out_dir, "summary.json"), summary)
        return res

    def _write_probes(self, t, values):
        write_probes(os.path.join(self.out_dir, "probes.csv"), t, values)

    def describe(self) -> str:
        sc = self.scene
        bc = ", ".join(f"{s}={sc.bc.get(s, 'wall')}" for s in SIDES)
        return f"{sc.nx} x {sc.ny} cells, dx = {sc.dx:g} m, dt = {self.dt:.4g} s, {self.n_steps} steps, bc {bc}"


def map_plots(res: SWERunResult, plot_dir: str) -> list:
    """max eta, max inundation depth (land cells) and arrival time as PNG."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    x, y, depth = res.x, res.y, res.depth
    land = depth <= 0
    eps = res.params.eps_dry
    inund = np.where(land & (res.maps["D_max"] > eps), res.maps["D_max"], np.nan)
    items = [("max_eta", res.maps["eta_max"], "max surface elevation (m)", "viridis"),
             ("max_inundation_depth", inund, "max inundation depth on land (m)", "Blues"),
             ("arrival_time", res.maps["arrival_time"], f"arrival time (s), eta > {res.summary['arrival_threshold_m']:.3g} m",
              "plasma")]
    out = []
    ext = [x[0] - 0.5 * res.scene.dx, x[-1] + 0.5 * res.scene.dx, y[0] - 0.5 * res.scene.dy,
           y[-1] + 0.5 * res.scene.dy]
    aspect = (ext[3] - ext[2]) / max(ext[1] - ext[0], 1e-30)
    for name, a, title, cmap in items:
        fig, ax = plt.subplots(figsize=(7, max(2.0, min(7.0, 7 * aspect)) + 0.6))
        im = ax.imshow(a.T, origin="lower", extent=ext, cmap=cmap, aspect="auto" if aspect < 0.1 else "equal")
        if np.any(land) and np.any(~land) and min(depth.shape) >= 2:
            ax.contour(x, y, depth.T, levels=[0.0], colors="k", linewidths=0.6)
        fig.colorbar(im, ax=ax, shrink=0.8)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_title(f"{res.case.name}: {title}", fontsize=9)
        fig.tight_layout()
        path = os.path.join(plot_dir, f"{name}.png")
        fig.savefig(path, dpi=110)
        plt.close(fig)
        out.append(path)
    return out

