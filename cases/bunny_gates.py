"""Water released onto the Stanford bunny by two gates that slide open (thesis 3.3.3); settles to within 3.4 % / 2.0 % at d0 = 0.02 / 0.01 (docs/validation/bunny_gates.md).

The bunny (``stanford_bunny/bun_zipper.ply`` through the data registry, z-up, holes closed) stands on the
floor of a 0.3 x 0.3 m tank. Above it a 0.20 m deep layer of water rests on two horizontal gate plates
(moving wall bodies) that slide apart along x at constant speed and leave through the end walls; the water
falls onto the bunny and settles. The gates leave through slots in the end walls (no tank wall particles
in the gates' height range there), so that a moving gate never overlaps the tank's wall band; each end
wall above its slot is a body ("shutter") that starts lifted by the slot height and slides down to close
the slot once the gate has passed, and the tank has a lid (``lid``), so the splash stays in. The pressure at six points on the bunny's surface, averaged over the last
``average_window`` seconds, is compared with hydrostatics under the level that the water in the tank and
the submerged bunny fill (``level_theory``): ``p_points_max_rel_error``. Four water-level gauges give the
settled surface (``settled_level``, ``settled_level_error``) and the same error under it
(``p_points_max_rel_error_measured_level``). ``n_penetrated`` counts fluid particles inside the bunny
or the tank walls at the end. Snapshots for ParaView every ``output_every`` s (default 0.05 s).
Stanford 3D Scanning Repository; thesis Figs. 3.21-3.25.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tisph.case import CaseError, ISPHParams, Probe
from tisph.geometry import Box, Container
from tisph.geometry.scene import append_body, band_thickness, solid_scene
from tisph.motion import Body, Linear

from cases.bunny_static import POINT_DIRECTIONS, BunnyStatic
from cases.bunny_static import Params as _StaticParams


@dataclass
class Params(ISPHParams):
    d0: float = 0.01
    dt: float = 0.0                 # 0: 0.05 d0 s/m (1e-3 at d0 = 0.02; the fixed 1e-3 hit Courant 0.5 at 0.01)
    t_end: float = 3.0
    # adaptive dt: the falling water's impact throws a few particles off at 12 m/s, which stopped
    # the fixed-dt run at d0 = 0.01 on the Courant guard; the step shortens there instead
    courant_target: float = 0.25
    output_every: float = 0.05
    clip_negative_pressure: bool = True   # falling water and splash: no tension
    lost_particles: str = "remove"        # splash that leaves the box is counted in n_lost, the run goes on
    L: float = 0.3
    W: float = 0.3
    H: float = 0.2                  # depth of the water held above the gates
    gate_z: float = 0.24            # height of the gates' upper face above the floor
    gate_speed: float = 1.0         # m/s, each gate outward along x
    freeboard: float = 0.05
    lid: bool = True                # a closed tank: the splash off the walls stays in it
    shutter_speed: float = 1.0      # m/s, the end walls above the slots slide down once the gates have passed
    average_window: float = 0.5     # s, the pressure averaging window at the end of the run
    mesh: str = "bun_zipper.ply"
    scale: float = 1.0
    data_dir: str = ""

    def auto_dt(self):
        return 0.05 * self.d0

    def validate(self):
        errs = super().validate() + self.lattice_errors(("L", "W", "H", "gate_z"), 8)
        if self.gate_speed <= 0 or self.shutter_speed <= 0:
            errs.append("gate_speed and shutter_speed must be positive")
        if not 0 < self.average_window < self.t_end:
            errs.append("average_window must lie between 0 and t_end")
        if self.scale <= 0:
            errs.append("scale must be positive")
        return errs


class BunnyGates(BunnyStatic):
    name = "bunny_gates"
    Params = Params

    def build(self):
        p = self.params
        sp = _StaticParams(d0=p.d0, L=p.L, W=p.W, H=p.gate_z, mesh=p.mesh, scale=p.scale, data_dir=p.data_dir)
        m, path = BunnyStatic(sp)._mesh()
        self.mesh, self.mesh_path = m, path
        lo, hi = m.bounds()
        t = band_thickness(p.d0, p.h_factor)
        if hi[2] > p.gate_z - t - p.d0:
            raise CaseError("the bunny reaches the gates; raise gate_z or lower scale")
        top = p.gate_z + p.H + p.freeboard
        tank = Container((0, 0, 0), (p.L, p.W, top), open_top=not p.lid) | m
        # water above the gates only: the fill box starts on the gates' upper face
        sc, band = solid_scene(tank, p.d0, p.h_factor, (0, 0, p.gate_z), (p.L, p.W, p.gate_z + p.H),
                               (-t, -t, -t), (p.L + t, p.W + t, top + (t if p.lid else 0.0)),
                               wet_box=((0, 0, 0), (p.L, p.W, top)))
        self.band = band
        self.n_removed = sc.notes["n_fluid_enclosed_removed"]
        # the gates leave through slots in the end walls, so that a moving gate never overlaps the tank's own
        # wall band; each end wall above the slot is a body of its own ("shutter") that starts lifted by the
        # slot height and slides down to close the slot once its gate has passed (the settled water and the
        # splash against the end walls then see a closed wall)
        t_gate = (p.L / 2 + t) / p.gate_speed          # each gate leaves the tank through its end wall
        xw, zw = sc.wall_x[:, 0], sc.wall_x[:, 2]
        wb = np.full(len(sc.wall_x), -1, dtype=np.int32)
        for name, side in (("shutter_left", xw < 0), ("shutter_right", xw > p.L)):
            sel = side & (zw > p.gate_z - t)
            if not sel.any():
                raise CaseError("no end-wall particle above the gates: the tank is too low")
            sc.wall_x[sel, 2] += t                     # lifted: the slot [gate_z - t, gate_z] is open
            wb[sel] = len(sc.bodies)
            sc.bodies.append(Body(name, Linear((0.0, 0.0, -p.shutter_speed), t_gate, t_gate + t / p.shutter_speed)))
        sc.wall_body = wb
        self.t_closed = t_gate + t / p.shutter_speed
        for name, x0, x1, sgn in (("gate_left", 0.0, p.L / 2, -1.0), ("gate_right", p.L / 2, p.L, 1.0)):
            # a slab longer than the tank along y so that only its upper, lower and inner faces are wetted
            slab = Box((x0 - (1.0 if sgn < 0 else 0.0), -1.0, p.gate_z - t),
                       (x1 + (1.0 if sgn > 0 else 0.0), p.W + 1.0, p.gate_z))
            mot = Linear((sgn * p.gate_speed, 0.0, 0.0), 0.0, t_gate)
            append_body(sc, slab, Body(name, mot), p.d0, p.h_factor, (x0, 0.0, p.gate_z - t), (x1, p.W, p.gate_z))
        self.top = top
        sc.box_hi = np.array([p.L + t, p.W + t, top + 1.5])       # room for splash above the walls
        ctr = 0.5 * (lo + hi)
        pts = {}
        for name, u in POINT_DIRECTIONS.items():
            u = np.asarray(u, float) / np.linalg.norm(u)
            m.near = np.inf
            _, c = m.sdf_closest((ctr + 0.3 * u)[None, :])
            m.near = None
            pts[name] = c[0]
        self.points = pts
        return sc

    def probes(self):
        p = self.params
        out = [Probe(f"p_{k}", tuple(v)) for k, v in self.points.items()]
        for i, (x, y) in enumerate(((0.05, 0.05), (p.L - 0.05, 0.05), (0.05, p.W - 0.05), (p.L - 0.05, p.W - 0.05))):
            out.append(Probe(f"level{i + 1}", (x, y, 0.0), "elevation", z_range=(0.0, self.top)))
        return out

    def _bunny_volume_below(self, z):
        """Volume of the bunny between the floor (z = 0) and height z, from a 2 mm occupancy profile scaled to
        the mesh's exact volume (computed once)."""
        m = self.mesh
        if getattr(self, "_vol_profile", None) is None:
            lo, hi = m.bounds()
            hs = 2e-3 * self.params.scale
            ax = [np.arange(lo[k] + hs / 2, hi[k], hs) for k in range(3)]
            g = np.stack(np.meshgrid(*ax, indexing="ij"), -1).reshape(-1, 3)
            m.near = 2 * hs
            inside = (m.sdf(g) < 0).reshape(len(ax[0]), len(ax[1]), len(ax[2]))
            m.near = None
            cum = np.concatenate([[0.0], np.cumsum(inside.sum(axis=(0, 1)))])
            zt = np.concatenate([[ax[2][0] - hs / 2], ax[2] + hs / 2])
            self._vol_profile = (zt, cum * m.volume() / max(cum[-1], 1))
        zt, cum = self._vol_profile
        return max(0.0, float(np.interp(z, zt, cum) - np.interp(0.0, zt, cum)))

    def level_theory(self, n_fluid, particle_volume):
        """The still-water level the fluid's volume and the submerged bunny fill in the L x W tank."""
        p = self.params
        area = p.L * p.W
        z = n_fluid * particle_volume / area
        for _ in range(30):                      # fixed point: the bunny displaces water below the level
            z_new = (n_fluid * particle_volume + self._bunny_volume_below(z)) / area
            if abs(z_new - z) < 1e-9:
                break
            z = z_new
        return z_new

    def metrics(self, run):
        p = self.params
        t = run.probe_t
        last = (t >= t[-1] - p.average_window - 1e-12) & (t > 0)
        level = float(np.mean([np.mean(run.probe_values[f"level{i}"][last]) for i in range(1, 5)]))
        c = run.cols
        fl = run.fluid_mask()
        x = c["x"][fl]
        in_tank = np.all((x[:, :2] > 0) & (x[:, :2] < [p.L, p.W]), axis=1) & (x[:, 2] > 0) & (x[:, 2] < self.top)
        # hydrostatics of the water the tank holds: the level its volume and the submerged bunny fill
        # (docs/validation/bunny_gates.md); the level the gauges read is reported beside it
        # each particle stands for d0^3 of water (the fill box holds exactly its volume / d0^3 particles); its
        # mass is rho0 d0^3 over the lattice kernel sum d0^3 sum W (1.0008 at h = 1.2 d0)
        theory = self.level_theory(int(in_tank.sum()), p.d0 ** 3)
        errs, errs_meas = {}, {}
        for k, v in self.points.items():
            pm = float(np.mean(run.probe_values[f"p_{k}"][last]))
            pth = p.rho0 * p.g * (theory - v[2])
            errs[k] = abs(pm - pth) / pth
            pth = p.rho0 * p.g * (level - v[2])
            errs_meas[k] = abs(pm - pth) / pth
        inside = (self.mesh.sdf(x) < -1e-3 * p.d0) | (x[:, 2] < 0) | np.any((x[:, :2] < 0) | (x[:, :2] > [p.L, p.W]), axis=1)
        out = {"p_points_max_rel_error": max(errs.values()), "n_penetrated": int(inside.sum()),
               "p_points_max_rel_error_measured_level": max(errs_meas.values()),
               "level_theory": theory, "settled_level": level, "settled_level_error": level - theory,
               "max_speed": float(np.linalg.norm(c["v"][fl], axis=1).max()),
               "wall_band_fraction": float(self.band.fraction)}
        out.update({f"p_{k}_rel_error": v for k, v in errs.items()})
        return out

    def plots(self, run, plot_dir):
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        p = self.params
        t = run.probe_t
        last = (t >= t[-1] - p.average_window - 1e-12) & (t > 0)
        level = float(np.mean([np.mean(run.probe_values[f"level{i}"][last]) for i in range(1, 5)]))
        theory = getattr(run, "summary", {}).get("metrics", {}).get("level_theory", level)
        fig, axs = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
        for k, v in self.points.items():
            axs[0].plot(t, run.probe_values[f"p_{k}"], lw=0.8, label=k)
            axs[0].axhline(p.rho0 * p.g * (theory - v[2]), color="0.5", lw=0.5, ls="--")
        axs[0].set_ylabel("p (Pa)")
        axs[0].set_title("bunny surface points (dashed: hydrostatic under the level the water's volume fills)")
        axs[0].legend(fontsize=7, ncol=3)
        for i in range(1, 5):
            axs[1].plot(t, run.probe_values[f"level{i}"], lw=0.8, label=f"level{i}")
        axs[1].axhline(theory, color="k", lw=0.6, ls="--", label="volume")
        axs[1].set_ylabel("free surface z (m)")
        axs[1].set_xlabel("t (s)")
        axs[1].legend(fontsize=7)
        fig.tight_layout()
        path = f"{plot_dir}/bunny_gates.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        return [path]


CASE = BunnyGates
