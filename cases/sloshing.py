"""Sloshing in a closed rectangular tank shaken harmonically along its length, against linear potential theory.

Water of depth H in a closed tank L x W (lid at ``tank_height``), the whole tank a moving wall body with the
displacement X(t) = A r(t) sin(omega t) along x (:class:`tisph.motion.Harmonic`, ramped in over ``ramp``
seconds). ``omega_ratio`` is omega over the first natural frequency omega_1 = sqrt(g k_1 tanh(k_1 H)),
k_1 = pi / L. An elevation gauge rides with the tank ``gauge_x`` from its left wall (a lab-fixed gauge at the
built position, read at the tank-fixed position gauge_x - X(t)).

Reference: linear potential theory of the tank from rest (Faltinsen & Timokha 2009, ch. 5): the free surface
eta(x, t) = sum over odd n of beta_n(t) cos(k_n x), x from the left wall, k_n = n pi / L, with
beta_n'' + omega_n^2 beta_n = (omega_n^2 / g) (4 L / (n pi)^2) X''(t), beta_n(0) = beta_n'(0) = 0 (no damping);
:func:`linear_elevation` integrates these for the case's own motion. The metrics compare the gauge after the
ramp: the amplitude and phase of the response at the forcing frequency (a least-squares fit with the first
natural mode, the start-up transient, fitted beside it: the theory keeps that transient undamped for ever), the
phase lag as a fraction of the forcing period, and half the gauge's range for reference.

Below resonance at small amplitude the two must agree; at omega_ratio = 1 the linear response grows without
bound and the run is a stability test (energy, nothing lost, nothing inside the walls).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tisph.case import Case, ISPHParams, Probe
from tisph.geometry import Container
from tisph.geometry.scene import band_thickness, solid_scene
from tisph.motion import Body, Harmonic
from tisph.signals import harmonic_fit


def natural_frequency(n, L, H, g):
    """omega_n (rad/s) of the n-th sloshing mode of a rectangular tank of length L and depth H."""
    k = n * math.pi / L
    return math.sqrt(g * k * math.tanh(k * H))


def linear_elevation(motion, L, H, g, x, t, n_modes=25):
    """Linear free-surface elevation eta(x, t) (m above the still level) in a tank shaken by ``motion``
    (a :class:`tisph.motion.Motion` along x; its x acceleration is the forcing) from rest; ``x`` from the left
    wall, a scalar or an array of the same length as ``t`` (a gauge moving in the tank frame)."""
    from scipy.integrate import solve_ivp
    t = np.asarray(t, float)
    x = np.broadcast_to(np.asarray(x, float), t.shape)
    odd = np.arange(1, 2 * n_modes, 2)
    w2 = np.array([natural_frequency(n, L, H, g) ** 2 for n in odd])
    c = w2 / g * 4.0 * L / (odd * math.pi) ** 2

    def rhs(tt, y):
        acc = motion.state(tt)[2][0]
        b, db = y[: len(odd)], y[len(odd):]
        return np.concatenate([db, -w2 * b + c * acc])

    tu, inv = np.unique(np.clip(t, 0.0, None), return_inverse=True)
    step = 2 * math.pi / math.sqrt(w2[-1]) / 8.0
    sol = solve_ivp(rhs, (0.0, max(float(tu[-1]), 1e-12)), np.zeros(2 * len(odd)), t_eval=tu,
                    rtol=1e-9, atol=1e-12, max_step=step)
    beta = sol.y[: len(odd)][:, inv.ravel()]                        # (modes, times)
    return np.sum(beta * np.cos(np.outer(odd * math.pi / L, x)), axis=0)


def forced_response(t, sim, ref, omega, omega_1):
    """The response at the forcing frequency of ``sim`` against ``ref`` (same samples): both fitted with a
    mean and sinusoids at omega and at the first natural frequency omega_1 (the start-up transient, which the
    undamped theory keeps for ever and a real or simulated fluid damps). Returns a dict: forced amplitudes,
    their relative error, the phase lag of sim as a fraction of the forcing period (positive: sim lags), the
    free-mode amplitudes and the mean offset."""
    cs, a_s, p_s = harmonic_fit(t, sim, (omega, omega_1))
    cr, a_r, p_r = harmonic_fit(t, ref, (omega, omega_1))
    lag = (p_s[0] - p_r[0]) / (2 * math.pi)
    lag -= round(lag)
    return {"amplitude_sim": a_s[0], "amplitude_theory": a_r[0], "amplitude_rel_error": a_s[0] / a_r[0] - 1.0,
            "phase_error": lag, "free_mode_sim": a_s[1], "free_mode_theory": a_r[1], "mean_offset": cs - cr}


@dataclass
class Params(ISPHParams):
    d0: float = 0.01
    dt: float = 1.0e-3
    t_end: float = 0.0            # 0: ``periods`` forcing periods after the ramp
    L: float = 0.4                # tank length along the motion (x), m
    W: float = 0.04               # tank width (y), m: the theory is 2D, the side walls slip
    H: float = 0.15               # still-water depth, m
    tank_height: float = 0.3      # the lid, m (a closed tank)
    amplitude: float = 0.02       # tank displacement amplitude A, m
    omega_ratio: float = 0.6      # forcing frequency over the first natural frequency
    ramp: float = 0.0             # s the amplitude takes to rise (0: one forcing period)
    periods: float = 5.0          # forcing periods after the ramp (with t_end = 0)
    gauge_x: float = 0.05         # elevation gauge, m from the left wall (tank frame)

    def omega(self) -> float:
        return self.omega_ratio * natural_frequency(1, self.L, self.H, self.g)

    def ramp_time(self) -> float:
        return self.ramp if self.ramp > 0 else 2 * math.pi / self.omega()

    def auto_t_end(self) -> float:
        return self.ramp_time() + self.periods * 2 * math.pi / self.omega()

    def validate(self):
        errs = super().validate() + self.lattice_errors(("L", "H"), 8) + self.lattice_errors(("W",), 3)
        if errs:
            return errs
        if not self.tank_height > self.H + 2 * self.d0:
            errs.append(f"tank_height = {self.tank_height} must exceed H + 2 d0 = {self.H + 2 * self.d0:g}")
        if not self.omega_ratio > 0 or self.periods <= 0 or self.ramp < 0:
            errs.append("omega_ratio and periods must be positive and ramp >= 0")
        if self.amplitude < 0:
            errs.append(f"amplitude must be >= 0 (got {self.amplitude})")
        if not self.amplitude + 2 * self.d0 <= self.gauge_x <= self.L / 2:
            errs.append(f"gauge_x = {self.gauge_x} must lie between amplitude + 2 d0 = "
                        f"{self.amplitude + 2 * self.d0:g} and L/2 = {self.L / 2:g} m (the gauge stays in the water)")
        return errs


class Sloshing(Case):
    name = "sloshing"
    Params = Params

    def __init__(self, params):
        super().__init__(params)
        p = params
        self.motion = Harmonic(amplitude=p.amplitude, omega=p.omega(), ramp=p.ramp_time(), direction=(1, 0, 0))

    def build(self):
        p = self.params
        t = band_thickness(p.d0, p.h_factor)
        tank = Container((0, 0, 0), (p.L, p.W, p.tank_height), open_top=False)
        lo, hi = (-t, -t, -t), (p.L + t, p.W + t, p.tank_height + t)
        sc, self.band = solid_scene(tank, p.d0, p.h_factor, (0, 0, 0), (p.L, p.W, p.H), lo, hi,
                                    wet_box=((0, 0, 0), (p.L, p.W, p.tank_height)))
        # the whole tank is one moving body; the grid box covers its travel
        sc.wall_body = np.zeros(len(sc.wall_x), dtype=np.int32)
        sc.bodies.append(Body("tank", self.motion))
        reach = p.amplitude * 1.01 + p.d0
        sc.box_lo = np.array([lo[0] - reach, lo[1], lo[2]])
        sc.box_hi = np.array([hi[0] + reach, hi[1], hi[2]])
        sc.fluid_region = None            # the tank moves: lost fluid is what leaves the grid box
        return sc

    def probes(self):
        p = self.params
        return [Probe("eta", (p.gauge_x, p.W / 2, 0.0), "elevation", z_range=(0.0, p.tank_height))]

    def _series(self, run):
        """(t, gauge elevation, linear theory at the gauge); the theory's integration is done once per run."""
        if getattr(self, "_series_of", (None,))[0] is run:
            return self._series_of[1]
        p = self.params
        t = np.asarray(run.probe_t)
        eta = np.asarray(run.probe_values["eta"]) - p.H
        xg = p.gauge_x - np.array([self.motion.state(float(tt))[0][0] for tt in t])   # tank frame
        ref = linear_elevation(self.motion, p.L, p.H, p.g, xg, t)
        self._series_of = (run, (t, eta, ref))
        return t, eta, ref

    def metrics(self, run):
        p = self.params
        c = run.cols
        fl = run.fluid_mask()
        shift = self.motion.state(float(run.summary["t_end"]))[0]
        x = c["x"][fl] - shift                                      # tank frame at the end
        inside_walls = ((x[:, 0] < 0) | (x[:, 0] > p.L) | (x[:, 1] < 0) | (x[:, 1] > p.W) | (x[:, 2] < 0)
                        | (x[:, 2] > p.tank_height))
        out = {"omega": p.omega(), "omega_1": natural_frequency(1, p.L, p.H, p.g),
               "n_penetrated": int(inside_walls.sum())}
        t, eta, ref = self._series(run)
        win = t >= p.ramp_time() - 1e-12
        if win.sum() > 10:
            fr = forced_response(t[win], eta[win], ref[win], p.omega(), natural_frequency(1, p.L, p.H, p.g))
            for k, v in fr.items():
                out[f"eta_{k}"] = float(v)
            # half the range of the gauge: forced response, start-up transient and particle-scale noise together
            out["eta_half_range_sim"] = float(0.5 * np.ptp(eta[win]))
            out["eta_half_range_theory"] = float(0.5 * np.ptp(ref[win]))
        e = np.asarray(run.probe_values["fluid_ke"]) + np.asarray(run.probe_values["fluid_pe"])
        if len(e):
            # the energy the water gains against the potential energy of its whole mass lifted by H: a wave
            # that stays inside the tank has less
            out["energy_gain_rel"] = float((e.max() - e[0]) / (p.rho0 * p.L * p.W * p.H * p.g * p.H))
        return out

    def plots(self, run, plot_dir):
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        p = self.params
        t, eta, ref = self._series(run)
        fig, ax = plt.subplots(figsize=(7, 3.2))
        ax.plot(t, 1e3 * eta, lw=1, label=f"tisph, d0 = {p.d0:g} m")
        ax.plot(t, 1e3 * ref, "k--", lw=1, label="linear potential theory")
        ax.axvline(p.ramp_time(), color="0.7", lw=0.8)
        ax.set_xlabel("t (s)")
        ax.set_ylabel(f"elevation at {p.gauge_x:g} m (mm)")
        ax.set_title(f"sloshing, omega / omega_1 = {p.omega_ratio:g}, A = {p.amplitude:g} m")
        ax.legend(fontsize=8)
        fig.tight_layout()
        path = f"{plot_dir}/elevation_vs_theory.png"
        fig.savefig(path, dpi=120)
        plt.close(fig)
        return [path]


CASE = Sloshing
