"""Uniform flow through a channel between two virtual wave makers: about 1 min at defaults on 2 cores.

Water of depth H flows at U through a straight channel (slip floor and side walls) of length L, fed by an
inflow wave maker at x = 0 and drained by an outflow wave maker at x = L (both driven by the steady state
U, H). The exact solution is the uniform flow itself: velocity U, level H, hydrostatic pressure, and a
constant number of fluid particles. With U = 0 (``--set U=0``) the two wave makers stand as walls.
Checks the cell queue of thesis 4.1 (release, wrap, removal) and the version-2 pressure closure (4.2.2).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tisph.case import Case, CaseError, ISPHParams, Probe, Scene  # noqa: F401
from tisph.geometry import Box
from tisph.geometry.band import fluid_lattice, wall_band
from tisph.geometry.scene import band_thickness
from tisph.geometry.solids import Union
from tisph.vwm import InflowPlane, UniformSource, WaveMakerSpec


@dataclass
class Params(ISPHParams):
    d0: float = 0.02
    dt: float = 1.0e-3
    t_end: float = 1.0
    L: float = 0.6           # channel length between the wave makers (x), m
    W: float = 0.2           # width (y), m
    H: float = 0.2           # depth, m
    U: float = 0.2           # flow speed, m/s
    version: int = 2         # wave-maker version (1: Level-0 pressure in layers I/II, 2: SGFGP)
    layers_a: int = 2
    layers_b: int = 3
    layer_i: str = "dirichlet"  # version 1: layer I as known values in the PPE, or "overwrite" after the solve
    layer_shifting: float = 2.0  # version 1: particle shifting coefficient A in layers I and II (0 = off)
    probe_every: float = 0.01
    ends: str = "vwm"        # "vwm": wave makers at both ends; "wall": closed tank (the reference for U = 0)

    def validate(self):
        errs = super().validate() + self.lattice_errors(("L", "W", "H"), 4)
        if self.version not in (1, 2):
            errs.append(f"version must be 1 or 2 (got {self.version})")
        if self.ends not in ("vwm", "wall"):
            errs.append(f"ends must be vwm or wall (got {self.ends!r})")
        if self.ends == "wall" and self.U != 0:
            errs.append("ends = wall needs U = 0")
        if abs(self.U) * self.effective_dt() >= self.d0:
            errs.append("U dt must be below d0")
        return errs


class VWMChannel(Case):
    name = "vwm_channel"
    Params = Params

    def build(self) -> Scene:
        p = self.params
        d0, t = p.d0, band_thickness(p.d0, p.h_factor)
        ext = 5 * d0 + t
        top = p.H + 6 * d0
        # solid boxes reach far past the domain box: their outer faces must not be the nearest surface
        # of any wall particle (a wall band only keeps particles whose marker is on a wetted surface)
        b = 1.0 + 10 * t
        parts = [Box((-b, -b, -b), (p.L + b, p.W + b, 0.0)),
                 Box((-b, -b, -b), (p.L + b, 0.0, top + b)),
                 Box((-b, p.W, -b), (p.L + b, p.W + b, top + b))]
        if p.ends == "wall":
            parts += [Box((-b, -b, -b), (0.0, p.W + b, top + b)), Box((p.L, -b, -b), (p.L + b, p.W + b, top + b))]
        solid = Union(*parts)
        lo, hi = np.array([-ext, -t, -t]), np.array([p.L + ext, p.W + t, top])
        fluid = fluid_lattice(solid, d0, (0, 0, 0), (p.L, p.W, p.H))
        band = wall_band(solid, d0, lo, hi, t, ((-ext, 0, 0), (p.L + ext, p.W, top)))
        self.band = band
        sc = Scene(fluid, band.x, band.d, band.n, box_lo=lo, box_hi=hi)
        sc.fluid_v = np.array([p.U, 0.0, 0.0])
        if p.ends == "wall":
            return sc
        src = UniformSource(u=(p.U, 0.0, 0.0), level=p.H, rho0=p.rho0, g=p.g)
        height = p.H + 4 * d0
        kw = dict(version=p.version, layers_a=p.layers_a, layers_b=p.layers_b, layer_i=p.layer_i,
                  shifting=p.layer_shifting)
        sc.wavemaker = [
            WaveMakerSpec(InflowPlane((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), p.W, height, d0), src, **kw),
            WaveMakerSpec(InflowPlane((p.L, p.W, 0.0), (-1.0, 0.0, 0.0), p.W, height, d0), src, **kw)]
        return sc

    def probes(self):
        p = self.params
        return [Probe("p_bottom", (p.L / 2, p.W / 2, 0.0), normal=(0, 0, -1)),
                Probe("level", (p.L / 2, p.W / 2, 0.0), kind="elevation", z_range=(0.0, p.H + 4 * p.d0)),
                Probe("u_mid", (p.L / 2, p.W / 2, p.H / 2), kind="velocity"),
                Probe("box", (p.L / 4, 0.0, 0.0), kind="box", box_hi=(3 * p.L / 4, p.W, p.H + 4 * p.d0))]

    def metrics(self, run) -> dict:
        p = self.params
        t = run.probe_t
        pv = run.probe_values
        n = pv["n_fluid"] if "n_fluid" in pv else np.full(len(t), float(run.fluid_mask().sum()))
        late = t >= 0.5 * t[-1]
        c = run.cols
        fl = run.fluid_mask()
        v = c["v"][fl]
        x = c["x"][fl]
        mid = (x[:, 0] > p.L / 4) & (x[:, 0] < 3 * p.L / 4)
        Uref = max(abs(p.U), 0.1 * np.sqrt(p.g * p.H) * 0.01)     # scale for U = 0
        rg = p.rho0 * p.g * p.H
        return {
            "count_rel_drift": float(abs(n[-1] - n[0]) / n[0]),
            "count_max_rel_dev": float(np.max(np.abs(n - n[0])) / n[0]),
            "u_mid_rel_error": float(abs(np.mean(pv["u_mid_u"][late]) - p.U) / Uref),
            "u_box_rel_error": float(abs(np.mean(v[mid, 0]) - p.U) / Uref),
            "v_dev_rms": float(np.sqrt(np.mean(np.sum((v[mid] - [p.U, 0, 0]) ** 2, axis=1)))),
            "p_bottom_rel_error": float(abs(np.mean(pv["p_bottom"][late]) - rg) / rg),
            "level_error_d0": float(abs(np.mean(pv["level"][late]) - p.H) / p.d0),
        } | ({} if p.ends == "wall" else {
            "created": int(pv["vwm_created"][-1]),
            "removed": int(pv["vwm_removed_1"][-1] + pv["vwm_removed"][-1])})

    def plots(self, run, plot_dir):
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        t = run.probe_t
        pv = run.probe_values
        fig, ax = plt.subplots(3, 1, figsize=(6, 7), sharex=True)
        if "n_fluid" in pv:
            ax[0].plot(t, pv["n_fluid"], label="fluid particles")
        ax[0].set_ylabel("count")
        ax[1].plot(t, pv["u_mid_u"], label="u at mid-depth")
        ax[1].axhline(self.params.U, color="k", lw=0.8)
        ax[1].set_ylabel("u (m/s)")
        ax[2].plot(t, pv["p_bottom"], label="bottom pressure")
        ax[2].axhline(self.params.rho0 * self.params.g * self.params.H, color="k", lw=0.8)
        ax[2].set_ylabel("p (Pa)")
        ax[2].set_xlabel("t (s)")
        fig.tight_layout()
        path = f"{plot_dir}/channel.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        return [path]


CASE = VWMChannel
