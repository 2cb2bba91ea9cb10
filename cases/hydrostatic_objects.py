"""Tank with complex objects (thesis 3.3.1, second test): hemisphere, pyramid, notched block; ~2 min at d0 = 0.01.

0.2 m of still water in the 0.2 x 0.2 m tank over three objects on the bottom, whose wall particles sit on
the fluid lattice without conforming to the curved and inclined surfaces (incompatible boundaries):
a hemisphere (r = 0.04 m), a square pyramid (base 0.07 m, height 0.06 m) and a block with a rectangular
notch cut from its top (concave corners). Thesis Fig. 3.13-3.14 (d0 = 0.005 there; the default here
is 0.01 for a runtime of minutes; ``--d0 0.005`` reproduces the thesis resolution).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tisph.case import Case, ISPHParams, Probe
from tisph.geometry import Box, Container, Hemisphere, Pyramid
from tisph.geometry.scene import band_thickness, solid_scene


@dataclass
class Params(ISPHParams):
    d0: float = 0.01
    t_end: float = 1.0
    L: float = 0.2
    W: float = 0.2
    H: float = 0.2
    freeboard: float = 0.03

    def validate(self):
        errs = super().validate() + self.lattice_errors(("L", "W", "H"), 8)
        if self.L < 0.2 or self.W < 0.2 or self.H < 0.1:
            errs.append("the objects need L, W >= 0.2 m and H >= 0.1 m")
        return errs


def objects():
    """The three objects (solids), resting on z = 0."""
    hemi = Hemisphere((0.06, 0.06, -0.005), 0.045)           # its flat face 5 mm inside the floor
    pyr = Pyramid((0.14, 0.06, -0.005), 0.035, 0.065)
    block = Box((0.05, 0.12, -0.01), (0.15, 0.17, 0.06)) - Box((0.08, 0.11, 0.03), (0.12, 0.18, 0.07))
    return {"hemisphere": hemi, "pyramid": pyr, "notched_block": block}


class HydrostaticObjects(Case):
    name = "hydrostatic_objects"
    Params = Params

    def build(self):
        p = self.params
        t = band_thickness(p.d0, p.h_factor)
        tank = Container((0, 0, 0), (p.L, p.W, p.H))
        obj = objects()
        self.objects = obj
        solid = tank | obj["hemisphere"] | obj["pyramid"] | obj["notched_block"]
        self.solid = solid
        self.object_solid = obj["hemisphere"] | obj["pyramid"] | obj["notched_block"]
        top = p.H + p.freeboard
        sc, band = solid_scene(solid, p.d0, p.h_factor, (0, 0, 0), (p.L, p.W, p.H),
                               (-t, -t, -t), (p.L + t, p.W + t, top),
                               wet_box=((0, 0, 0), (p.L, p.W, top)))
        self.band = band
        return sc

    def probes(self):
        p = self.params
        return [Probe("p_bottom", (0.06, 0.15, 0.0))]     # bare floor between the objects

    def _object_surface(self, run):
        """Wall particles of the objects: their marker pressure p_J = p_j - d_j rho0 f.n_j (3.13)."""
        p = self.params
        c = run.cols
        wall = (c["kind"] == 1) & (c["active"] == 1)
        x, d, n, pr = c["x"][wall], c["d"][wall], c["nw"][wall], c["p"][wall]
        X = x - d[:, None] * n
        on_obj = np.abs(self.object_solid.sdf(X)) < 1e-6 * p.d0 + 1e-9
        sub = X[:, 2] < p.H - 2 * p.h_factor * p.d0 - p.d0
        sel = on_obj & sub & (d > 0)
        f = np.array([0.0, 0.0, -p.g])
        pJ = pr[sel] - d[sel] * p.rho0 * (n[sel] @ f)
        return X[sel], pJ

    def metrics(self, run):
        p = self.params
        rg = p.rho0 * p.g
        c = run.cols
        fl = run.fluid_mask()
        x, pr = c["x"][fl], c["p"][fl]
        interior = c["surface"][fl] == 0
        pth = rg * (p.H - x[:, 2])
        l2 = float(np.sqrt(np.sum((pr[interior] - pth[interior]) ** 2) / np.sum(pth[interior] ** 2)))
        X, pJ = self._object_surface(run)
        pthJ = rg * (p.H - X[:, 2])
        ls = float(np.sqrt(np.sum((pJ - pthJ) ** 2) / np.sum(pthJ ** 2))) if len(X) else float("nan")
        inside = self.object_solid.sdf(x) < -1e-3 * p.d0     # deeper than round-off on a flat face
        speed = np.linalg.norm(c["v"][fl], axis=1)
        return {"p_profile_rel_l2": l2, "p_surface_rel_l2": ls, "n_surface_points": int(len(X)),
                "n_penetrated": int(inside.sum()), "max_speed": float(speed.max()),
                "wall_band_fraction": float(self.band.fraction),
                "n_wall_full_fill": int(self.band.n_full)}

    def plots(self, run, plot_dir):
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        p = self.params
        c = run.cols
        fl = run.fluid_mask()
        X, pJ = self._object_surface(run)
        fig, axs = plt.subplots(1, 2, figsize=(10, 5))
        depth = p.H - c["x"][fl][:, 2]
        axs[0].plot(c["p"][fl], depth, ".", ms=1.5, label="fluid")
        axs[0].plot(pJ, p.H - X[:, 2], ".", ms=2, color="C3", label="object surfaces (markers)")
        zz = np.linspace(0, p.H, 20)
        axs[0].plot(p.rho0 * p.g * zz, zz, "k-", lw=1, label=r"$\rho_0 g (H - z)$")
        axs[0].invert_yaxis()
        axs[0].set_xlabel("pressure (Pa)")
        axs[0].set_ylabel("depth (m)")
        axs[0].legend(fontsize=8)
        mid = fl & (np.abs(c["x"][:, 1] - 0.06) < 0.6 * p.d0)
        sc = axs[1].scatter(c["x"][mid][:, 0], c["x"][mid][:, 2], c=c["p"][mid], s=8, cmap="viridis")
        wl = (c["kind"] == 1) & (np.abs(c["x"][:, 1] - 0.06) < 0.6 * p.d0) & (c["x"][:, 2] < p.H)
        axs[1].scatter(c["x"][wl][:, 0], c["x"][wl][:, 2], c=c["p"][wl], s=8, marker="s", cmap="viridis")
        axs[1].set_aspect("equal")
        axs[1].set_title("section y = 0.06 m (hemisphere, pyramid)")
        fig.colorbar(sc, ax=axs[1], label="p (Pa)")
        fig.suptitle(f"hydrostatic_objects, d0 = {p.d0:g}, SGFGP level {p.sgfgp_level}, eps = {p.epsilon:g}")
        fig.tight_layout()
        path = f"{plot_dir}/pressure_objects.png"
        fig.savefig(path, dpi=120)
        plt.close(fig)
        return [path]


CASE = HydrostaticObjects
