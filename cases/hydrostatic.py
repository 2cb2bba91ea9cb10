"""Hydrostatic tank (thesis 3.3.1, first test): 8,000 fluid particles at d0 = 0.01, about 1 min on 2 cores.

Water 0.2 x 0.2 x 0.2 m at rest in an open tank with SGFGP level-0 walls (three lattice layers behind the
wetted surface). A pressure probe reads the wall pressure at the middle of the bottom. The reference is
the true column p = rho0 g (H - z) with H = 0.2 m (the nominal depth the particles fill).
``--set velocity_noise=V`` gives the particles a seeded random velocity of rms V (m/s): the stability check
(a perturbed resting tank must not gain energy; ``fluid_ke`` + ``fluid_pe`` in probes.csv,
docs/stability.md).
Asai et al. / thesis section 3.3.1, Fig. 3.10-3.12.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tisph.case import Case, ISPHParams, Probe, Scene  # noqa: F401
from tisph.geometry import Container
from tisph.geometry.scene import band_thickness, solid_scene


@dataclass
class Params(ISPHParams):
    d0: float = 0.01
    dt: float = 1.0e-3
    t_end: float = 1.0
    L: float = 0.2           # tank length (x), m
    W: float = 0.2           # tank width (y), m
    H: float = 0.2           # water depth, m
    freeboard: float = 0.05  # wall height above the still water, m
    velocity_noise: float = 0.0   # m/s: rms of a random initial velocity (seeded); the stability check
    seed: int = 1

    def validate(self):
        errs = super().validate() + self.lattice_errors(("L", "W", "H"), 4)
        if self.freeboard < 0:
            errs.append("freeboard must be >= 0")
        if self.velocity_noise < 0:
            errs.append("velocity_noise must be >= 0")
        return errs


class Hydrostatic(Case):
    name = "hydrostatic"
    Params = Params

    def build(self) -> Scene:
        p = self.params
        t = band_thickness(p.d0, p.h_factor)
        top = p.H + p.freeboard
        sc, self.band = solid_scene(Container((0, 0, 0), (p.L, p.W, p.H)), p.d0, p.h_factor, (0, 0, 0),
                                    (p.L, p.W, p.H), (-t, -t, -t), (p.L + t, p.W + t, top),
                                    wet_box=((0, 0, 0), (p.L, p.W, top)))
        if p.velocity_noise > 0:
            # independent Gaussian components of rms velocity_noise / sqrt(3) each: |v| has rms velocity_noise
            rng = np.random.default_rng(p.seed)
            sc.fluid_v = rng.normal(0.0, p.velocity_noise / math.sqrt(3.0), (len(sc.fluid_x), 3))
        return sc

    def probes(self):
        p = self.params
        return [Probe("p_bottom", (p.L / 2, p.W / 2, 0.0))]

    def metrics(self, run) -> dict:
        p = self.params
        rho_g = p.rho0 * p.g
        pth_bottom = rho_g * p.H
        t = run.probe_t
        pb = run.probe_values["p_bottom"]
        last = (t >= t[-1] - 0.1 - 1e-12) & (t > 0)      # t = 0 is the state before any solve
        p_probe = float(np.mean(pb[last]))
        k1 = int(np.argmin(np.abs(t - p.dt)))
        c = run.cols
        fl = run.fluid_mask()
        x, pr = c["x"][fl], c["p"][fl]
        interior = c["surface"][fl] == 0
        pth = rho_g * (p.H - x[:, 2])
        l2 = float(np.sqrt(np.sum((pr[interior] - pth[interior]) ** 2) / np.sum(pth[interior] ** 2)))
        speed = np.linalg.norm(c["v"][fl], axis=1)
        return {
            "p_bottom_rel_error": abs(p_probe - pth_bottom) / pth_bottom,
            "p_bottom_probe_pa": p_probe,
            "p_bottom_theory_pa": pth_bottom,
            # the first projection from rest: the PPE's own discretisation error, before the particles move
            "p_bottom_rel_error_step1": abs(float(pb[k1]) - pth_bottom) / pth_bottom,
            "p_profile_rel_l2": l2,
            "max_speed": float(speed.max()),
            "rms_speed": float(np.sqrt(np.mean(speed ** 2))),
            "wall_band_fraction": float(self.band.fraction),
        }

    def plots(self, run, plot_dir):
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        p = self.params
        c = run.cols
        fl = run.fluid_mask()
        depth = p.H - c["x"][fl][:, 2]
        fig, ax = plt.subplots(figsize=(5, 5))
        surf = c["surface"][fl] == 1
        ax.plot(c["p"][fl][~surf], depth[~surf], ".", ms=2, label="fluid particles")
        ax.plot(c["p"][fl][surf], depth[surf], "x", ms=3, label="surface (Dirichlet)")
        wl = c["kind"] == 1
        ax.plot(c["p"][wl], p.H - c["x"][wl][:, 2], ".", ms=1, color="0.6", label="wall (mapped)")
        zz = np.linspace(-0.03, p.H, 50)
        ax.plot(p.rho0 * p.g * zz, zz, "k-", lw=1, label=r"$\rho_0 g (H - z)$")
        ax.set_xlabel("pressure (Pa)")
        ax.set_ylabel("depth H - z (m)")
        ax.invert_yaxis()
        ax.set_title(f"hydrostatic, d0 = {p.d0:g} m, t = {run.summary['t_end']:.3g} s")
        ax.legend(fontsize=8)
        fig.tight_layout()
        path = f"{plot_dir}/pressure_vs_depth.png"
        fig.savefig(path, dpi=120)
        plt.close(fig)
        return [path]


CASE = Hydrostatic
