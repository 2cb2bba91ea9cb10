"""Thacker's planar surface in a paraboloid (moving shoreline, analytic): 200 x 200 cells at dx = 0.02, ~5 s.

Bottom z = -h0 (1 - r^2/a^2) (depth h = -z, land where r > a), frictionless. The exact solution (Thacker,
J. Fluid Mech. 107 (1981) 499-508; SWASHES, Delestre et al. 2013, section 4.2.2) is a tilted plane that
rotates with omega = sqrt(2 g h0)/a:

    eta = sigma h0 / a^2 (2 x cos(omega t) + 2 y sin(omega t) - sigma),  u = -sigma omega sin(omega t),
    v = sigma omega cos(omega t)  where eta > z;

the wet region is the disc of radius a about (sigma cos(omega t), sigma sin(omega t)). Defaults h0 = 0.1 m,
a = 1 m, sigma = 0.5 m on [-2, 2]^2 (walls far from the water). After one period T = 2 pi / omega the
checks are the slope of the plane fitted to eta on wet cells (exact: 2 sigma h0/a^2 = 0.1 in x,
0 in y; ``slope_rel_error`` <= 2 %) and the shoreline on the axes through the disc centre (exact x = -0.5,
1.5 on y = 0 and y = -1, 1 on x = 0.5; ``shoreline_error_cells`` <= 2 at dx = 0.02); ``eta_rel_l2`` is the
error norm whose observed order over three resolutions the validation test reports. After whole periods the
exact state is the initial one, so a solver that froze the water would pass there: the same errors half a
period before the end are reported as ``half_period`` (the plane is then tilted the other way).
"""
from dataclasses import dataclass

import math

import numpy as np

from tisph.case import Probe
from tisph.swe.case import SWECase, SWEParams, SWEScene
from tisph.swe.simulation import cfl_dt


@dataclass
class Params(SWEParams):
    h0: float = 0.1
    a: float = 1.0
    sigma: float = 0.5
    dx: float = 0.02
    L: float = 2.0               # domain [-L, L]^2
    periods: float = 1.0
    t_end: float = 0.0           # 0: ``periods`` periods
    shore_depth: float = 1.0e-4  # a cell counts as wet for the shoreline and the fit when D > this (m)
    eps_dry: float = 1.0e-6
    probe_every: float = 0.01
    # the positivity limit (a face takes at most a quarter of its upstream cell's water per step) binds on the
    # receding film when v dt / dx > 0.25 D_upstream / D_face; Thacker's v dt / dx is 0.25 at cfl 0.5, so the
    # film drains late and leaves a tail (3-4 cells at cfl 0.35-0.5, 2 cells at 0.25-0.3; docs/validation/swe_thacker.md)
    cfl: float = 0.3

    def validate(self):
        errs = SWEParams.validate(SWEParams(t_end=1.0, dt=self.dt, cfl=self.cfl, eps_dry=self.eps_dry))
        if min(self.h0, self.a, self.sigma, self.dx, self.periods) <= 0:
            errs.append("h0, a, sigma, dx and periods must be positive")
        elif self.L < self.a + self.sigma + 2 * self.dx:
            errs.append(f"L = {self.L} must exceed a + sigma (the water reaches r = a + sigma)")
        elif abs(self.L / self.dx - round(self.L / self.dx)) > 1e-6:
            errs.append(f"L = {self.L} must be a multiple of dx = {self.dx}")
        return errs


class SWEThacker(SWECase):
    name = "swe_thacker"
    Params = Params

    def __init__(self, params):
        import dataclasses
        p = params
        om = math.sqrt(2 * p.g * p.h0) / p.a
        T = 2 * math.pi / om * p.periods
        t_end = p.t_end if p.t_end > 0 else T
        dt = p.dt if p.dt > 0 else cfl_dt(p.dx, p.dx, p.h0 + p.sigma * p.h0, p.g, p.cfl)
        n = int(math.ceil(t_end / dt - 1e-9))
        super().__init__(dataclasses.replace(p, t_end=t_end, dt=t_end / n))
        self.omega = om
        # half a period before the end: at whole periods the exact state is the initial one, so a solver
        # that did not move the water at all would pass there; half a period off, the plane is reversed
        self.t_half = t_end - math.pi / om

    def exact(self, X, Y, t):
        p = self.params
        z = -p.h0 * (1 - (X ** 2 + Y ** 2) / p.a ** 2)
        eta = p.sigma * p.h0 / p.a ** 2 * (2 * X * math.cos(self.omega * t) + 2 * Y * math.sin(self.omega * t)
                                           - p.sigma)
        D = np.maximum(eta - z, 0.0)
        u = -p.sigma * self.omega * math.sin(self.omega * t)
        v = p.sigma * self.omega * math.cos(self.omega * t)
        return np.where(D > 0, eta, z), D, u, v

    def build(self):
        p = self.params
        n = int(round(2 * p.L / p.dx)) + 1
        x = -p.L + p.dx * np.arange(n)
        X, Y = np.meshgrid(x, x, indexing="ij")
        depth = p.h0 * (1 - (X ** 2 + Y ** 2) / p.a ** 2)
        eta, _, _, _ = self.exact(X, Y, 0.0)
        t_half = 0.5 * p.dt                     # fluxes live at half steps
        xf = -p.L - 0.5 * p.dx + p.dx * np.arange(n + 1)
        XM, YM = np.meshgrid(xf, x, indexing="ij")
        _, DM, u, _ = self.exact(XM, YM, t_half)
        XN, YN = np.meshgrid(x, xf, indexing="ij")
        _, DN, _, v = self.exact(XN, YN, t_half)
        return SWEScene(x0=-p.L, y0=-p.L, dx=p.dx, dy=p.dx, depth=depth, eta=eta, M=DM * u, N=DN * v,
                        bc={s: "wall" for s in ("left", "right", "bottom", "top")})

    def capture_times(self):
        return [self.params.t_end] + ([self.t_half] if self.t_half > 0 else [])

    def probes(self):
        return [Probe("centre", (0.0, 0.0), kind="elevation"), Probe("x0.5", (0.5, 0.0), kind="elevation")]

    def errors(self, x, y, eta, D, t):
        """Fitted-plane slope, shoreline and eta errors of the state (eta, D) at time t against the exact one."""
        p = self.params
        X, Y = np.meshgrid(x, y, indexing="ij")
        e_ex, D_ex, _, _ = self.exact(X, Y, t)
        wet = D > p.shore_depth
        A = np.stack([np.ones(wet.sum()), X[wet], Y[wet]], axis=1)
        coef, *_ = np.linalg.lstsq(A, eta[wet], rcond=None)
        sx = 2 * p.sigma * p.h0 / p.a ** 2 * math.cos(self.omega * t)
        sy = 2 * p.sigma * p.h0 / p.a ** 2 * math.sin(self.omega * t)
        slope_err = math.hypot(coef[1] - sx, coef[2] - sy) / math.hypot(sx, sy)
        # shoreline on the two axes through the exact disc centre
        cx, cy = p.sigma * math.cos(self.omega * t), p.sigma * math.sin(self.omega * t)
        errs = []
        j = int(np.argmin(np.abs(y - cy)))
        wl = np.where(wet[:, j])[0]
        i = int(np.argmin(np.abs(x - cx)))
        wc = np.where(wet[i, :])[0]
        half_x = math.sqrt(max(p.a ** 2 - (y[j] - cy) ** 2, 0.0))
        half_y = math.sqrt(max(p.a ** 2 - (x[i] - cx) ** 2, 0.0))
        shore = {}
        if len(wl) and len(wc):
            shore = {"x_left": float(x[wl[0]]), "x_right": float(x[wl[-1]]),
                     "y_bottom": float(y[wc[0]]), "y_top": float(y[wc[-1]])}
            exact = {"x_left": cx - half_x, "x_right": cx + half_x, "y_bottom": cy - half_y, "y_top": cy + half_y}
            errs = [abs(shore[k] - exact[k]) / p.dx for k in shore]
        both = wet & (D_ex > p.shore_depth)
        l2 = float(np.sqrt(np.sum((eta[both] - e_ex[both]) ** 2) / np.sum((e_ex[both] - e_ex[both].mean()) ** 2
                                                                          + 1e-300)))
        return {"slope_x": float(coef[1]), "slope_y": float(coef[2]), "slope_exact": float(math.hypot(sx, sy)),
                "slope_rel_error": float(slope_err),
                "shoreline_error_cells": float(max(errs)) if errs else float("inf"),
                "shoreline": shore,
                "wet_mismatch_cells": int(np.sum(wet != (D_ex > p.shore_depth))),
                "eta_rel_l2": l2}

    def metrics(self, run):
        p = self.params
        out = self.errors(run.x, run.y, run.state["eta"], run.state["D"], run.summary["t_end"])
        c = run.extra.get("captures", {}).get(self.t_half)
        if c is not None:
            e = self.errors(run.x, run.y, c["eta"], c["D"], c["t"])
            out["half_period"] = {"t": float(c["t"]), **{k: e[k] for k in ("slope_rel_error",
                                                                         "shoreline_error_cells", "eta_rel_l2")}}
        vol0 = float(np.sum(np.maximum(run.scene.eta + run.depth, 0.0)))
        out.update({"volume_rel_change": float(abs(np.sum(run.state["D"]) - vol0) / vol0),
                    "periods": p.periods, "dx": p.dx})
        return out

    def plots(self, run, plot_dir):
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        p = self.params
        t = run.summary["t_end"]
        j = int(np.argmin(np.abs(run.y)))
        X, Y = np.meshgrid(run.x, run.y, indexing="ij")
        e_ex, _, _, _ = self.exact(X, Y, t)
        fig, ax = plt.subplots(figsize=(7, 4))
        ax.plot(run.x, -run.depth[:, j], color="0.5", lw=0.8, label="bottom")
        ax.plot(run.x, e_ex[:, j], "k-", label="exact")
        wet = run.state["D"][:, j] > p.shore_depth
        ax.plot(run.x[wet], run.state["eta"][wet, j], "r.", ms=3, label="Level-0")
        ax.set_ylim(-0.12, 0.12)
        ax.set_xlabel("x (m), y = 0")
        ax.set_ylabel("eta (m)")
        ax.set_title(f"Thacker planar surface, t = {t:.3f} s ({p.periods:g} period), dx = {p.dx:g}")
        ax.legend(fontsize=8)
        fig.tight_layout()
        path = f"{plot_dir}/thacker_section.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        return [path]


CASE = SWEThacker
