"""Five-plate physical wave maker, the Level-0 reference of the wave-maker tests (thesis 4.3.1): about 6 min at
defaults (d0 = 0.1 m, 14,000 fluid particles, 6 s) on 2 cores; 40 s at d0 = 0.2 m.

Still water 1 m deep in a 2 m wide tank with a 1:2 run-up slope; five piston plates across the width move
with v = 1.57 sin(pi (t + theta)) m/s, theta = 0, 2/5, 4/5, 6/5, 8/5 (thesis Fig. 4.8; the speed is ramped
in over ``ramp`` = 0.5 s, ``--set ramp=0`` is the thesis' impulsive start). The run records, with a
``vwm_recorder`` probe, the velocity and water level at the wave-maker plane x = 4 m (and, for version 1,
the pressure in the three cell columns and 20 transition layers ahead of it) into
``vwm_record_inflow.h5``, which ``vwm_coupling`` and ``vwm_zoom`` read. The measurement box
x in [6, 8] m gives the particle count and total water head (4.6) they are compared against.
The thesis used d0 = 0.1 m with dt = 1e-3 s; here dt = 0.05 d0 s/m (5e-3 s at d0 = 0.1; dt = 2.5e-3 gave the
same peak speeds). With the adjoint wall pair the plates' velocity enters div(v*), so the water follows a
retreating plate; the case clips
negative pressures, because retreating plates opened
cavities at their bottom corners with p down to -80 kPa and jets of 8-10 m/s (measured at d0 = 0.1; with
both, the run completes 6 s, but particles near the plates still reach 5-7 m/s and the pressure in the
measurement box carries a +-15 % noise after t = 3 s, the reason the coupling metrics are also given
smoothed).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cases import _wavetank as wt
from tisph.case import Case, ISPHParams, Probe
from tisph.vwm import InflowPlane


@dataclass
class Params(ISPHParams):
    d0: float = 0.1
    dt: float = 0.0               # 0: 0.05 d0 s/m
    t_end: float = 6.0
    rho0: float = 1000.0
    nu: float = 1.0e-6
    ramp: float = 0.5             # s: smooth start of the plate speed (0: impulsive, as in the thesis)
    theta_scale: float = 1.0      # multiplies the plate phases theta (0: all plates in phase, a 2D wave)
    theta_shift: float = 0.0      # added to every theta
    record_layers: int = 20       # transition layers with recorded pressure (version 1 needs 5 + 15)
    probe_every: float = 0.02
    lost_particles: str = "remove"
    clip_negative_pressure: bool = True

    def auto_dt(self):
        return 0.05 * self.d0

    def validate(self):
        errs = super().validate()
        for v in (0.2, 0.4, 1.0):
            if abs(v / self.d0 - round(v / self.d0)) > 1e-6:
                errs.append(f"d0 = {self.d0} must divide 0.2 m (the tank's lengths), e.g. 0.2, 0.1, 0.05")
                break
        if self.ramp < 0:
            errs.append("ramp must be >= 0")
        if self.record_layers < 0:
            errs.append("record_layers must be >= 0")
        return errs


def inflow_plane(d0):
    return InflowPlane((wt.X_WM, 0.0, 0.0), (1.0, 0.0, 0.0), wt.W, wt.H_WM, d0)


class WavemakerReference(Case):
    name = "wavemaker_reference"
    Params = Params

    def build(self):
        p = self.params
        sc, self.band = wt.build(p.d0, p.h_factor, wt.X_PLATE, plates=True, ramp=p.ramp, x_wet_lo=1.0,
                                  theta_scale=p.theta_scale, theta_shift=p.theta_shift)
        return sc

    def probes(self):
        p = self.params
        return wt.interface_probes(p.d0) + [
            Probe("inflow", (wt.X_WM, 0.0, 0.0), kind="vwm_recorder", plane=inflow_plane(p.d0),
                  layers=p.record_layers)]

    def metrics(self, run):
        pv = run.probe_values
        t = run.probe_t
        out = {"box_count_mean": float(np.mean(pv["box_count"])), "box_head_mean": float(np.mean(pv["box_head"])),
               "eta_max": float(max(np.max(pv[f"eta{k + 1}"]) for k in range(wt.N_PLATES)) - wt.DEPTH),
               "record": "vwm_record_inflow.h5", "t_recorded": float(t[-1]) if len(t) else 0.0}
        return out

    def plots(self, run, plot_dir):
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        t = run.probe_t
        pv = run.probe_values
        fig, ax = plt.subplots(3, 1, figsize=(7, 8), sharex=True)
        for k in range(wt.N_PLATES):
            ax[0].plot(t, pv[f"eta{k + 1}"] - wt.DEPTH, label=f"line {k + 1}")
        ax[0].set_ylabel("eta at x = 5 m (m)")
        ax[0].legend(fontsize=7, ncol=5)
        ax[1].plot(t, pv["box_count"])
        ax[1].set_ylabel("particles in box")
        ax[2].plot(t, pv["box_head"])
        ax[2].set_ylabel("total head in box (m)")
        ax[2].set_xlabel("t (s)")
        fig.tight_layout()
        path = f"{plot_dir}/reference.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        return [path]


CASE = WavemakerReference
