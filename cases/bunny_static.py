"""Stanford bunny resting on the bottom of a tank under still water (thesis 3.3.3 layout); ~3 min at d0 = 0.01.

The zippered Stanford bunny (``stanford_bunny/bun_zipper.ply`` through the data registry; its five holes in
the base are closed with centroid fans, see tisph.geometry.mesh) is turned z-up and set on the floor of a
0.3 x 0.3 m tank with H = 0.25 m of water. Six pressure points on its surface (front, back, left, right,
top of the back, and the head), found as the closest surface points to six directions from the bunny's
centre, are compared with rho0 g (H - z). Stanford 3D Scanning Repository; thesis Fig. 3.23.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tisph import data
from tisph.case import Case, ISPHParams, Probe
from tisph.geometry import Container, Mesh
from tisph.geometry.scene import band_thickness, solid_scene


@dataclass
class Params(ISPHParams):
    d0: float = 0.01
    t_end: float = 1.0
    L: float = 0.3
    W: float = 0.3
    H: float = 0.25
    freeboard: float = 0.03
    mesh: str = "bun_zipper.ply"    # any of the registry's bunny files, or a path to your own STL/PLY/OBJ
    scale: float = 1.0
    data_dir: str = ""

    def validate(self):
        errs = super().validate() + self.lattice_errors(("L", "W", "H"), 8)
        if self.scale <= 0:
            errs.append("scale must be positive")
        return errs


# directions from the bunny centre to its six pressure points (after the z-up rotation)
POINT_DIRECTIONS = {"front": (1, 0, -0.3), "back": (-1, 0, -0.3), "left": (0, 1, -0.3), "right": (0, -1, -0.3),
                    "top": (-0.4, 0, 1), "head": (0.6, 0, 0.8)}


class BunnyStatic(Case):
    name = "bunny_static"
    Params = Params

    def _mesh(self):
        p = self.params
        if p.mesh.startswith("bun_zipper"):
            path = data.path("stanford_bunny", p.mesh, p.data_dir or None)
        else:
            path = p.mesh
        m = Mesh(path, scale=p.scale, rotate=(90, 0, 0))     # PLY is y-up; turn it z-up
        lo, hi = m.bounds()
        ctr = 0.5 * (lo + hi)
        # centre it in the tank, resting on the floor with 2 mm of its base inside the floor (contact)
        shift = np.array([p.L / 2 - ctr[0], p.W / 2 - ctr[1], -lo[2] - 0.002])
        m = Mesh(V=m.V + shift, F=m.F, holes="refuse")
        m.n_holes_filled = 5
        return m, path

    def build(self):
        p = self.params
        m, path = self._mesh()
        self.mesh, self.mesh_path = m, path
        lo, hi = m.bounds()
        if np.any(hi[:2] > [p.L, p.W]) or hi[2] > p.H:
            from tisph.case import CaseError
            raise CaseError("the bunny does not fit under the water in the tank; lower scale or enlarge L, W, H")
        t = band_thickness(p.d0, p.h_factor)
        self.solid = Container((0, 0, 0), (p.L, p.W, p.H)) | m
        top = p.H + p.freeboard
        sc, band = solid_scene(self.solid, p.d0, p.h_factor, (0, 0, 0), (p.L, p.W, p.H), (-t, -t, -t),
                               (p.L + t, p.W + t, top), wet_box=((0, 0, 0), (p.L, p.W, top)))
        self.band = band
        self.n_removed = sc.notes["n_fluid_enclosed_removed"]
        ctr = 0.5 * (lo + hi)
        pts = {}
        for name, u in POINT_DIRECTIONS.items():
            u = np.asarray(u, float) / np.linalg.norm(u)
            far = ctr + 0.3 * u
            m.near = np.inf                                    # exact closest point for far queries
            _, c = m.sdf_closest(far[None, :])
            m.near = None
            pts[name] = c[0]
        self.points = pts
        return sc

    def probes(self):
        return [Probe(f"p_{k}", tuple(v)) for k, v in self.points.items()]

    def metrics(self, run):
        p = self.params
        t = run.probe_t
        last = (t >= t[-1] - 0.1 - 1e-12) & (t > 0)
        errs = {}
        for k, v in self.points.items():
            pth = p.rho0 * p.g * (p.H - v[2])
            errs[k] = abs(float(np.mean(run.probe_values[f"p_{k}"][last])) - pth) / pth
        c = run.cols
        fl = run.fluid_mask()
        x = c["x"][fl]
        inside = self.mesh.sdf(x) < -1e-3 * p.d0
        pr = c["p"][fl]
        interior = c["surface"][fl] == 0
        pth = p.rho0 * p.g * (p.H - x[:, 2])
        l2 = float(np.sqrt(np.sum((pr[interior] - pth[interior]) ** 2) / np.sum(pth[interior] ** 2)))
        out = {"p_points_max_rel_error": max(errs.values()), "n_penetrated": int(inside.sum()),
               "p_profile_rel_l2": l2, "max_speed": float(np.linalg.norm(c["v"][fl], axis=1).max()),
               "wall_band_fraction": float(self.band.fraction), "n_wall_full_fill": int(self.band.n_full),
               "n_fluid_enclosed_removed": int(self.n_removed)}
        out.update({f"p_{k}_rel_error": v for k, v in errs.items()})
        return out

    def plots(self, run, plot_dir):
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        p = self.params
        c = run.cols
        fig, axs = plt.subplots(1, 2, figsize=(11, 4.5))
        for k, v in self.points.items():
            axs[0].plot(run.probe_t, run.probe_values[f"p_{k}"], label=k)
            axs[0].axhline(p.rho0 * p.g * (p.H - v[2]), color="0.5", lw=0.6, ls="--")
        axs[0].set_xlabel("t (s)")
        axs[0].set_ylabel("p (Pa)")
        axs[0].set_title("bunny surface points (dashed: hydrostatic)")
        axs[0].legend(fontsize=7)
        sec = np.abs(c["x"][:, 1] - p.W / 2) < 0.6 * p.d0
        fl = sec & (c["kind"] == 0)
        wl = sec & (c["kind"] == 1) & (c["active"] == 1)
        sc = axs[1].scatter(c["x"][fl][:, 0], c["x"][fl][:, 2], c=c["p"][fl], s=6)
        axs[1].scatter(c["x"][wl][:, 0], c["x"][wl][:, 2], c=c["p"][wl], s=6, marker="s")
        axs[1].set_aspect("equal")
        axs[1].set_title("pressure in the section y = W/2 (squares: wall particles)")
        fig.colorbar(sc, ax=axs[1], label="p (Pa)")
        fig.tight_layout()
        path = f"{plot_dir}/bunny_pressure.png"
        fig.savefig(path, dpi=120)
        plt.close(fig)
        return [path]


CASE = BunnyStatic
