"""Simulation: owns the run policy around the ISPH model (Oceananigans-style).

The model (:class:`tisph.schemes.ISPHScheme`) only steps. The simulation builds the scene, then loops and
calls named callbacks on schedules: ``progress`` (stderr, about every 2 s of wall time), ``probes``
(every ``probe_every`` s), ``snapshots`` (every ``output_every`` s; none when 0) and the stability guard
(NaN, Courant limit, solver divergence: the model raises :class:`StepFailure`). Whatever happens,
``finally`` writes summary.json (``status: failed`` with the reason on failure) and probes.csv.
"""
from __future__ import annotations

import math
import os
import sys
import time
from dataclasses import dataclass, field

import numpy as np

from .. import backend
from ..io import metadata
from ..io.run_output import loop_phases, write_probes, write_summary
from ..io.snapshots import SnapshotWriter, write_surface
from ..kernels import lattice_kernel_sum
from ..kinds import FLUID, WALL
from ..neighbors import NeighborGrid, NeighborOverflow, default_max_neighbors
from ..particles import ParticleSet
from ..errors import StepFailure
from ..params import ISPHParams, fingerprint, params_to_dict
from ..schemes import ISPHScheme
from ..vwm import VirtualWaveMaker, VWMRecorder
from .exits import ExitTracker
from .ground import GroundProbes
from .probes import ProbeSet


def box_share(x, lo, hi, d0):
    """The share of each particle's cube of side d0 (centred on it) that lies inside the box [lo, hi): the
    particle counts by that share in a box probe's ``_volume`` and ``_head_v`` columns. A sharp count jumps by a
    whole lattice column when a column crosses the box's face (10 % of the count of a box 10 columns long);
    the share changes continuously with the positions and gives the box's fluid volume / d0^3 exactly on a
    lattice, whatever the lattice's offset from the box."""
    a = np.clip((np.minimum(x + 0.5 * d0, hi) - np.maximum(x - 0.5 * d0, lo)) / d0, 0.0, 1.0)
    return np.prod(a, axis=1)


@dataclass
class RunResult:
    case: object
    params: object
    cols: dict                 # final particle arrays (host), live part
    n: int
    probe_t: np.ndarray
    probe_values: dict         # name -> array
    summary: dict
    cfg: ISPHParams            # the run's parameters with dt and t_end resolved
    scheme: object = None
    extra: dict = field(default_factory=dict)

    def fluid_mask(self):
        return self.cols["kind"][: self.n] == FLUID


class Simulation:
    def __init__(self, case, out_dir: str, quiet: bool = False, output_every: float | None = None,
                 probe_every: float | None = None, threads: int | None = None, solver_defaults=None):
        from ..ppe import PressureSolver
        self.case = case
        self.params = case.params
        self.out_dir = out_dir
        self.quiet = quiet
        self.threads = threads
        p = self.params
        self.cfg = p.resolved()
        self.t_end = float(self.cfg.t_end)
        self.output_every = float(output_every if output_every is not None else getattr(p, "output_every", 0.0))
        self.probe_every = float(probe_every if probe_every is not None else getattr(p, "probe_every", 0.0))
        self.probe_each_step = self.probe_every <= 0
        if self.probe_every <= 0:
            self.probe_every = self.cfg.dt
        self.scene = case.build()
        sc = self.scene
        nf, nw = len(sc.fluid_x), len(sc.wall_x)
        if nf == 0:
            raise ValueError("the scene has no fluid particles")
        cfg = self.cfg
        specs = [] if sc.wavemaker is None else (list(sc.wavemaker) if isinstance(sc.wavemaker, (list, tuple))
                                                 else [sc.wavemaker])
        self.vwm_specs = specs
        if specs and cfg.courant_target > 0:
            raise ValueError("courant_target > 0 (adaptive dt) is not available with a wave maker: its cells "
                             "are sized and moved for a fixed dt; set courant_target=0")
        extra = 0
        for spec in specs:
            errs = spec.validate()
            if errs:
                raise ValueError("; ".join(errs))
            if len({sp.version for sp in specs}) > 1:
                raise ValueError("all wave makers of a scene must use the same version")
            if len({sp.follow for sp in specs}) > 1:
                raise ValueError("all wave makers of a scene must use the same follow")
            extra += VirtualWaveMaker.capacity_bound_for(spec, self.t_end, cfg.dt)
        self.ps = ParticleSet(nf + nw + extra)
        self.mass = cfg.rho0 * cfg.d0 ** 3 / lattice_kernel_sum(cfg.h_factor)
        fv = None
        if sc.fluid_v is not None:
            fv = np.broadcast_to(np.asarray(sc.fluid_v, float), (nf, 3)).copy()
        self.ps.add(sc.fluid_x, FLUID, self.mass, v=fv)
        if nw:
            self.ps.add(sc.wall_x, WALL, self.mass, d=sc.wall_d, nw=sc.wall_n)
            if sc.wall_body is not None:                 # moving-wall bodies (fixed walls: -1)
                b = self.ps.body.to_numpy()
                b[nf:nf + nw] = sc.wall_body
                self.ps.body.from_numpy(b)
        box_lo, box_hi = self._grid_box(sc)
        for spec in specs:                               # the cells and their travel
            pl = spec.plane
            z_lo, z_hi = pl.zl_range()
            corners = pl.point(np.array([-4.0, 1.0, -4.0, 1.0]) * pl.d0, np.array([0, pl.width, pl.width, 0]),
                               np.array([z_lo, z_hi, z_lo, z_hi]))
            box_lo = np.minimum(box_lo, corners.min(axis=0))
            box_hi = np.maximum(box_hi, corners.max(axis=0))
        margin = 2.0 * cfg.support
        self.grid = NeighborGrid(self.ps, box_lo - margin, box_hi + margin,
                                 cfg.support, cfg.max_neighbors or default_max_neighbors(cfg.h_factor))
        defaults = dict(ksp_type="cg", pc_type="icc") if cfg.sgfgp_level == 0 else \
            dict(ksp_type="bcgs", pc_type="ilu")
        defaults.update(solver_defaults or {})
        self.solver = PressureSolver(**defaults)
        bases = np.concatenate([[0], np.cumsum([3 * sp.plane.n_rows for sp in specs])]).astype(int)
        self.vwm = [VirtualWaveMaker(self.ps, spec, self.mass, cfg.rho0, cfg.gravity, int(b))
                    for spec, b in zip(specs, bases)]
        self.scheme = ISPHScheme(self.ps, self.grid, cfg, self.solver, self.vwm)
        if sc.bodies:
            self.scheme.set_bodies(sc.bodies)
        for vwm in self.vwm:
            vwm.start(0.0)
        probes = case.probes()
        self.box_probes = [pr for pr in probes if pr.kind == "box"]
        rec_probes = [pr for pr in probes if pr.kind == "vwm_recorder"]
        self.ground = GroundProbes(probes, cfg.d0)
        csv_probes = [pr for pr in probes if pr.kind not in ("box", "vwm_recorder", "runup", "inundation")]
        for pr in self.box_probes:
            if pr.box_hi is None or not np.all(np.asarray(pr.box_hi, float) > np.asarray(pr.point, float)):
                raise ValueError(f"probe {pr.name}: a box probe needs box_hi above point in x, y and z")
        self.probe_set = ProbeSet(self.ps, self.grid, cfg.h, cfg.d0, cfg.rho0, csv_probes, walls=self.scheme.walls)
        self.probe_names = list(self.probe_set.columns)
        for pr in self.box_probes:
            self.probe_names += [f"{pr.name}_count", f"{pr.name}_head", f"{pr.name}_volume", f"{pr.name}_head_v"]
        self.probe_names += self.ground.names()
        for k, vwm in enumerate(self.vwm):
            self.probe_names += [c if k == 0 else f"{c}_{k}" for c in vwm.columns()]
        if self.vwm:
            self.probe_names.append("n_fluid")
        self.probe_names += ["fluid_ke", "fluid_pe", "fluid_px", "fluid_py", "fluid_pz"]
        self.recorders = []
        for pr in rec_probes:
            if pr.plane is None:
                raise ValueError(f"probe {pr.name}: a vwm_recorder needs its plane (tisph.vwm.InflowPlane)")
            os.makedirs(out_dir, exist_ok=True)

            def factory(pts):
                return ProbeSet(self.ps, self.grid, cfg.h, cfg.d0, cfg.rho0, [], walls=self.scheme.walls,
                                points=pts).sample_raw
            self.recorders.append(VWMRecorder(os.path.join(out_dir, f"vwm_record_{pr.name}.h5"), pr.plane,
                                              factory, pr.layers, cfg.rho0, cfg.g))
        self.probe_t = []
        self.probe_rows = []
        self.exits = ExitTracker(self.ps, self.scene.fluid_region)
        self.snapshots = SnapshotWriter(os.path.join(out_dir, "snapshots")) if self.output_every > 0 else None

    def _grid_box(self, sc):
        """The scene box, grown to hold every moving body over [0, t_end]."""
        lo, hi = np.asarray(sc.box_lo, float).copy(), np.asarray(sc.box_hi, float).copy()
        if sc.bodies:
            if sc.wall_body is None or len(sc.wall_body) != len(sc.wall_x):
                raise ValueError("a scene with moving bodies needs wall_body (one body index per wall particle)")
            wb = np.asarray(sc.wall_body)
            if wb.max() >= len(sc.bodies):
                raise ValueError(f"wall_body refers to body {wb.max()} but the scene has {len(sc.bodies)} bodies")
            for b, body in enumerate(sc.bodies):
                sel = wb == b
                if not sel.any():
                    continue
                dlo, dhi = body.motion.extent(0.0, self.t_end)
                xb = sc.wall_x[sel]
                lo = np.minimum(lo, xb.min(axis=0) + dlo)
                hi = np.maximum(hi, xb.max(axis=0) + dhi)
        return lo, hi

    # ---------------------------------------------------------------- callbacks
    def _sample_probes(self):
        row = list(self.probe_set.sample())
        n = self.ps.n
        fl = x = None
        if self.box_probes or self.ground or self.scene.fluid_region is not None:   # one transfer
            fl = self.ps.kind.to_numpy()[:n] == FLUID
            x = self.ps.x.to_numpy()[:n][fl]
        if self.box_probes:
            v = self.ps.v.to_numpy()[:n][fl]
            p = self.ps.p.to_numpy()[:n][fl]
            g = self.cfg.g
            head = p / (self.cfg.rho0 * g) + np.sum(v ** 2, axis=1) / (2 * g) + x[:, 2]
            for pr in self.box_probes:
                lo, hi = np.asarray(pr.point, float), np.asarray(pr.box_hi, float)
                inside = np.all((x >= lo) & (x < hi), axis=1)
                w = box_share(x, lo, hi, self.cfg.d0)
                row += [float(inside.sum()), float(head[inside].sum()), float(w.sum()), float(w @ head)]
        if self.ground:
            row += self.ground.sample(self.scheme.t, x)
        for vwm in self.vwm:
            row += vwm.row()
        if self.vwm:
            row.append(float(self.ps.count(FLUID)))
        row += [float(e) for e in self.scheme.fluid_totals(self.ps.n)]
        self.exits.track(self.scheme.t, fl, x)
        for rec in self.recorders:
            rec.record(self.scheme.t, solved=self.scheme.step_count > 0)
        self.probe_t.append(self.scheme.t)
        self.probe_rows.append(np.array(row))

    def _snapshot(self):
        self.snapshots.write(self.scheme.t, self.ps.to_numpy(), self.ps.n)

    def _progress(self, t0, force=False):
        if self.quiet:
            return
        now = time.perf_counter()
        if not force and now - self._last_progress < 2.0:
            return
        self._last_progress = now
        sch = self.scheme
        el = now - t0
        rate = sch.step_count / el if el > 0 else 0.0
        its = sch.ksp_iterations[-1] if sch.ksp_iterations else 0
        eta = (self.t_end - sch.t) / max(sch.t, 1e-30) * el if sch.t > 0 else float("nan")
        print(f"[{self.case.name}] t = {sch.t:.4f}/{self.t_end:g} s  step {sch.step_count}  "
              f"{rate:.1f} steps/s  KSP its {its}  |v|max {sch.last_max_speed:.3g} m/s  "
              f"Courant {sch.last_max_speed * sch.dt / self.cfg.h:.3f}  ETA {eta:.0f} s",
              file=sys.stderr, flush=True)

    # ---------------------------------------------------------------- main loop
    def run(self) -> RunResult:
        os.makedirs(self.out_dir, exist_ok=True)
        for name, (V, F) in self.scene.surfaces.items():
            write_surface(os.path.join(self.out_dir, f"surface_{name}.vtu"), V, F)
        cfg = self.cfg
        sch = self.scheme
        status, reason = "ok", None
        t_start = time.perf_counter()
        self._last_progress = t_start
        adaptive = cfg.courant_target > 0
        n_steps = int(round(self.t_end / cfg.dt))
        probe_stride = max(1, int(round(self.probe_every / cfg.dt)))
        out_stride = max(1, int(round(self.output_every / cfg.dt))) if self.output_every > 0 else 0
        try:
            sch.prepare()
            sch.wall_pressure(self.ps.n)
            self._sample_probes()
            if out_stride:
                self._snapshot()
            self._setup_s = None
            if adaptive:
                self._run_adaptive(t_start)
            else:
                for k in range(1, n_steps + 1):
                    sch.step()
                    self._after_first_step(k, t_start)
                    if k % probe_stride == 0 or k == n_steps:
                        self._sample_probes()
                    if out_stride and (k % out_stride == 0 or k == n_steps):
                        self._snapshot()
                    self._progress(t_start)
        except (StepFailure, NeighborOverflow) as exc:
            status, reason = "failed", str(exc)
            if not self.quiet:
                print(f"[{self.case.name}] stopped: {reason}", file=sys.stderr, flush=True)
        finally:
            wall = time.perf_counter() - t_start
            for rec in self.recorders:
                rec.close()
            result = self._finish(status, reason, wall)
        return result

    def _after_first_step(self, k, t_start):
        if k == 1:
            # the first step compiles every Taichi kernel: account it (with the set-up) apart, so that the
            # phase shares and rates describe the steady loop
            self._setup_s = time.perf_counter() - t_start
            self._timers_at_setup = dict(self.scheme.timers)

    def _run_adaptive(self, t_start):
        """Steps of dt = min(dt, courant_target h / |v|max) to t_end; probes and snapshots at the first step that
        reaches each of their times. Within 3 dt of t_end the rest is split into equal steps of at most 1.2 dt
        (so the last steps are 0.8-1.2 dt): a short last step would read a pressure spike, because the
        projection's noise pressure scales with 1/dt (the divergence term) and 1/dt^2 (the density term)."""
        sch, cfg = self.scheme, self.cfg
        eps = 1e-9 * max(self.t_end, cfg.dt)
        next_probe = self.probe_every
        next_out = self.output_every
        k = 0
        while sch.t < self.t_end - eps:
            dt = sch.adaptive_dt()
            rest = self.t_end - sch.t
            if rest < 3.0 * dt:
                dt = rest / max(1, math.ceil(rest / (1.2 * dt) - 1e-9))
            sch.set_dt(dt)
            sch.step()
            k += 1
            self._after_first_step(k, t_start)
            last = sch.t >= self.t_end - eps
            if self.probe_each_step or sch.t >= next_probe - eps or last:
                self._sample_probes()
                while next_probe <= sch.t + eps:
                    next_probe += self.probe_every
            if self.output_every > 0 and (sch.t >= next_out - eps or last):
                self._snapshot()
                while next_out <= sch.t + eps:
                    next_out += self.output_every
            self._progress(t_start)

    def _finish(self, status, reason, wall):
        cfg = self.cfg
        sch = self.scheme
        self._progress(0.0, force=False)
        cols = self.ps.to_numpy()
        cols["active"] = self.grid.active.to_numpy()     # wall particles inside some fluid support
        n = self.ps.n
        its = np.array(sch.ksp_iterations or [0])
        setup = getattr(self, "_setup_s", None)
        phases, setup, loop_wall, loop_steps = loop_phases(sch.timers, getattr(self, "_timers_at_setup", {}), setup,
                                                           wall, sch.step_count)
        fluid = cols["kind"][:n] == FLUID
        n_lost = self.exits.n_lost(cols, n)
        summary = {
            "case": self.case.name, "status": status,
            "params": params_to_dict(self.params), "fingerprint": fingerprint(self.case.name, self.params),
            "n_fluid": int(fluid.sum()), "n_wall": int((cols["kind"][:n] == WALL).sum()),
            # wall particles standing for parts thinner than d0 (tisph/geometry/band.py)
            "n_wall_thin": int(self.scene.notes.get("n_wall_thin", 0)),
            "steps": int(sch.step_count), "t_end": float(sch.t), "dt": cfg.dt,
            "dt_adaptive": ({"courant_target": cfg.courant_target, "min": sch.dt_min,
                             "mean": sch.dt_sum / sch.step_count, "steps_below_dt": sch.n_short_steps}
                            if cfg.courant_target > 0 and sch.step_count else None),
            "max_courant": float(sch.max_courant),
            "shifting": ({"A": cfg.shifting, "A_wavemaker_layers": max([float(sp.shifting) for sp in self.vwm_specs
                                                                   if sp.version == 1], default=0.0),
                          "max_shift_d0": sch.max_shift / cfg.d0} if sch.shifting.on else None),
            "wall_time_s": float(wall), "setup_s": float(setup), "time_per_phase_s": phases,
            "ksp": {**self.solver.describe(), "iterations_mean": float(its.mean()),
                    "iterations_max": int(its.max())},
            "ppe": {"sgfgp_level": int(cfg.sgfgp_level), "symmetric": cfg.sgfgp_level == 0,
                    "format": "csr" if cfg.sgfgp_level == 0 else "coo"},
            "versions": metadata.versions(), "threads": self.threads or backend.default_threads(),
            "petsc_options": metadata.petsc_options(), "run": metadata.run_context(),
            "particle_steps_per_s": float(n * loop_steps / loop_wall) if loop_wall > 0 else 0.0,
            "fluid_particle_steps_per_s": float(fluid.sum() * loop_steps / loop_wall) if loop_wall > 0 else 0.0,
            "memory_bytes_per_particle": self._memory_per_particle(n),
            "neighbours": {"max_seen": int(self.grid.max_count_seen), "slots": int(self.grid.max_neighbors)},
            "n_lost": int(n_lost),
            "n_left_domain": int(sch.n_removed),
            "bodies": [{"name": b.name, "motion": b.motion.describe()} for b in self.scene.bodies],
            "wavemakers": [{**sp.describe(), "created": int(vw.n_created), "removed": int(vw.n_removed),
                            "removed_dry": int(vw.n_removed_dry), "dropped": int(vw.n_dropped)}
                           for sp, vw in zip(self.vwm_specs, self.vwm)],
            "capacity": int(self.ps.capacity),
            "metrics": {},
        }
        if reason:
            summary["reason"] = reason
        probe_t = np.array(self.probe_t)
        vals = np.array(self.probe_rows).reshape(len(self.probe_t), -1) if self.probe_rows else \
            np.zeros((0, len(self.probe_names)))
        probe_values = {name: vals[:, i] for i, name in enumerate(self.probe_names)}
        self._write_probes(probe_t, probe_values)
        res = RunResult(self.case, self.params, {k: v[:n] for k, v in cols.items()}, n, probe_t, probe_values,
                        summary, cfg, scheme=sch)
        res.extra["exits"] = self.exits.rows(cols, n)
        res.extra["maps"] = self.ground.write(self.out_dir)
        self.exits.write(self.out_dir, res.extra["exits"])
        try:
            metrics = self.case.metrics(res) if sch.step_count > 0 else {}
            metrics.setdefault("n_lost", int(n_lost))
            summary["metrics"] = metrics
            plot_dir = os.path.join(self.out_dir, "plots")
            if sch.step_count > 0:
                os.makedirs(plot_dir, exist_ok=True)
                summary["plots"] = [os.path.relpath(p, self.out_dir) for p in self.case.plots(res, plot_dir)]
        finally:
            write_summary(os.path.join(self.out_dir, "summary.json"), summary)
        return res

    def _memory_per_particle(self, n):
        """Bytes per live particle of everything the run allocated (Taichi fields, NumPy buffers, PETSc's own
        factor matrices), summed from the allocations (:mod:`tisph.io.memory`)."""
        return float(sum(self.memory_bytes().values()) / max(1, n))

    def memory_bytes(self) -> dict:
        """Allocated bytes by owner: ``ps`` (particle properties), ``grid`` (cells, neighbour lists), ``scheme``
        (the step's scratch and the PPE buffers), ``probes`` and ``petsc``."""
        from ..io.memory import allocated_bytes, petsc_matrix_bytes
        out = allocated_bytes({"ps": self.ps, "grid": self.grid, "scheme": self.scheme,
                               "probes": [self.probe_set, self.recorders, self.vwm]})
        out["petsc"] = petsc_matrix_bytes(self.solver.ksp)
        return out

    def _write_probes(self, t, values):
        write_probes(os.path.join(self.out_dir, "probes.csv"), t, values)

