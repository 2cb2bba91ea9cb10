"""Solitary-wave run-up on a 1:19.85 plane beach, H/d = 0.019 (NTHMP BP1/BP4): 1D strip, ~15 s at dx = 0.0125 d.

Synolakis (1987) canonical problem: still depth d offshore of the toe X0 = d cot(beta), a plane beach
h = x tan(beta) shoreward (x positive offshore, x = 0 the still shoreline, as in the BP1 files), and a
solitary wave eta = H sech^2(gamma (x - X1)), u = -sqrt(g/d) eta, centred at X1 = X0 + arccosh(sqrt(20))/gamma,
gamma = sqrt(3H/4d^3) (NTHMP BP1 description). Frictionless; the land end is a wall far above the run-up, the
offshore end is open. The grid is a strip of ``ny`` cells with walls at its sides.

Checks: maximum run-up R/d against the run-up law R/d = 2.831 sqrt(cot beta) (H/d)^(5/4) (Synolakis 1987,
eq. 4.5; 0.0890 here) and the lab run-up at H/d = 0.019 (NTHMP BP4 ``Lab_runup.txt``: mean of the two runs,
0.077); surface profiles against the analytic BP1 profiles at t/tau = 35..70, tau = sqrt(d/g)
(``profile_rel_l2``); the shoreline gauge x/d = 0.25 against the analytic series.
NTHMP (2012) benchmark problems BP1 and BP4; Synolakis, J. Fluid Mech. 185 (1987) 523-545.
"""
from dataclasses import dataclass

import math

import numpy as np

from tisph import data
from tisph.case import Probe
from tisph.swe.case import SWECase, SWEParams, SWEScene
from tisph.swe.sources import solitary_wave

PROFILE_TIMES = (35, 40, 45, 50, 55, 60, 65, 70)


def read_table(path):
    """Rows of numbers of a text table (header lines skipped; 'NaN' allowed)."""
    rows = []
    with open(path) as fh:
        for line in fh:
            s = line.split()
            if not s or s[0].startswith("#"):
                continue
            try:
                rows.append([float(v) for v in s])
            except ValueError:
                continue
    w = max(len(r) for r in rows)
    return np.array([r + [np.nan] * (w - len(r)) for r in rows])


def runup_law(H_over_d, cot_beta):
    return 2.831 * math.sqrt(cot_beta) * H_over_d ** 1.25


@dataclass
class Params(SWEParams):
    d: float = 1.0               # offshore still depth, m
    H_over_d: float = 0.019
    cot_beta: float = 19.85
    dx_over_d: float = 0.0125
    x_land: float = -4.0         # landward end (x/d)
    x_off: float = 70.0          # offshore end (x/d)
    ny: int = 1
    t_end: float = 0.0           # 0: t/tau = 72 (after the last BP1 profile)
    eps_dry: float = 1.0e-6
    probe_every: float = 0.02    # s (BP1 series: 0.1 tau = 0.032 s at d = 1 m)
    data_dir: str = ""

    def validate(self):
        errs = super().validate() if self.t_end != 0 else SWEParams.validate(
            SWEParams(t_end=1.0, dt=self.dt, cfl=self.cfl, manning=self.manning, eps_dry=self.eps_dry))
        if not (0 < self.H_over_d < 0.1 and self.cot_beta > 1 and self.d > 0 and self.dx_over_d > 0):
            errs.append("need 0 < H_over_d < 0.1, cot_beta > 1, d > 0, dx_over_d > 0")
        if self.x_land >= -1.0 or self.x_off <= self.cot_beta + 10:
            errs.append("x_land must be < -1 and x_off > cot_beta + 10 (in units of d)")
        if self.ny < 1:
            errs.append("ny must be >= 1")
        return errs


class SWEPlaneBeach(SWECase):
    name = "swe_plane_beach"
    Params = Params

    def __init__(self, params):
        if params.t_end == 0:
            import dataclasses
            params = dataclasses.replace(params, t_end=72.0 * math.sqrt(params.d / params.g))
        super().__init__(params)

    @property
    def tau(self):
        return math.sqrt(self.params.d / self.params.g)

    def geometry(self):
        p = self.params
        dx = p.dx_over_d * p.d
        n = int(round((p.x_off - p.x_land) * p.d / dx)) + 1
        x = p.x_land * p.d + dx * np.arange(n)
        depth = np.minimum(x / p.cot_beta, p.d)
        return x, dx, depth

    def build(self):
        p = self.params
        x, dx, depth1 = self.geometry()
        H = p.H_over_d * p.d
        gam = math.sqrt(3 * H / (4 * p.d ** 3))
        X1 = p.cot_beta * p.d + math.acosh(math.sqrt(20.0)) / gam
        eta1, _ = solitary_wave(x, H, p.d, X1, p.g)
        eta1 = np.where(depth1 > 0, eta1, -depth1)
        xf = x[0] - 0.5 * dx + dx * np.arange(len(x) + 1)      # x-faces
        eta_f, u_f = solitary_wave(xf, H, p.d, X1, p.g)
        hf = np.minimum(xf / p.cot_beta, p.d)
        Mf = np.where(hf > 0, (hf + eta_f) * u_f, 0.0)
        ny = p.ny
        depth = np.repeat(depth1[:, None], ny, axis=1)
        eta = np.repeat(eta1[:, None], ny, axis=1)
        M = np.repeat(Mf[:, None], ny, axis=1)
        self.X1 = X1
        return SWEScene(x0=float(x[0]), y0=0.0, dx=dx, dy=dx, depth=depth, eta=eta, M=M,
                        bc={"left": "wall", "right": "open", "bottom": "wall", "top": "wall"},
                        notes={"X1": X1})

    def capture_times(self):
        return [T * self.tau for T in PROFILE_TIMES]

    def probes(self):
        p = self.params
        y = 0.5 * p.dx_over_d * p.d * (p.ny - 1)
        return [Probe("x_d_0.25", (0.25 * p.d, y), kind="elevation"), Probe("x_d_9.95", (9.95 * p.d, y), kind="elevation")]

    # ------------------------------------------------------------------ post-processing
    def _ref(self):
        p = self.params
        dd = p.data_dir or None
        prof = read_table(data.path("nthmp_bp01", "canonical_profiles.txt", dd))
        ts = read_table(data.path("nthmp_bp01", "canonical_ts.txt", dd))
        lab = read_table(data.path("nthmp_bp04", "Lab_runup.txt", dd))
        return prof, ts, lab

    def runup(self, run):
        """Max run-up R: the highest water level reached on cells that were dry land at rest (their eta_max,
        i.e. ground + flow depth, over cells wetted by more than 10 eps_dry)."""
        p = self.params
        land = run.depth[:, 0] <= 0
        em = run.maps["eta_max"][:, 0]
        dm = run.maps["D_max"][:, 0]
        ok = land & (dm > 10 * p.eps_dry) & np.isfinite(em)
        R = float(np.max(em[ok])) if ok.any() else 0.0
        x_max = float(np.min(run.x[ok])) if ok.any() else 0.0
        return R, x_max

    def metrics(self, run):
        p = self.params
        R, x_in = self.runup(run)
        law = runup_law(p.H_over_d, p.cot_beta)
        out = {"runup_R_over_d": R / p.d, "runup_law_R_over_d": law, "runup_rel_error": abs(R / p.d - law) / law,
               "inundation_x_over_d": x_in / p.d}
        try:
            prof, ts, lab = self._ref()
        except data.DataError as exc:
            out["reference_data"] = str(exc)
            return out
        sel = np.abs(lab[:, 0] - p.H_over_d) < 0.0005
        if sel.any():
            R_lab = float(np.mean(lab[sel, 1]))
            out["runup_lab_R_over_d"] = R_lab
            out["runup_lab_rel_error"] = abs(R / p.d - R_lab) / R_lab
        num = den = 0.0
        per = {}
        xr = prof[:, 0]
        for k, T in enumerate(PROFILE_TIMES):
            cap = run.extra["captures"].get(T * self.tau)
            if cap is None:
                continue
            ref = prof[:, k + 1]
            ok = np.isfinite(ref)
            sim = np.interp(xr[ok] * p.d, run.x, cap["eta"][:, 0]) / p.d
            e2 = float(np.sum((sim - ref[ok]) ** 2))
            r2 = float(np.sum(ref[ok] ** 2))
            per[f"t{T}"] = math.sqrt(e2 / r2)
            num += e2
            den += r2
        if den > 0:
            out["profile_rel_l2"] = math.sqrt(num / den)
            out["profile_rel_l2_per_time"] = per
        # shoreline gauge x/d = 0.25 against the analytic series (t/tau <= 70)
        tg = run.probe_t / self.tau
        g = run.probe_values["x_d_0.25"] / p.d
        t_ref, e_ref = ts[:, 0], ts[:, 1]
        ok = np.isfinite(e_ref) & (t_ref <= tg[-1])
        sim = np.interp(t_ref[ok], tg, g)
        out["gauge_0.25_peak_rel_error"] = abs(sim.max() - e_ref[ok].max()) / e_ref[ok].max()
        out["gauge_0.25_rel_l2"] = float(np.sqrt(np.sum((sim - e_ref[ok]) ** 2) / np.sum(e_ref[ok] ** 2)))
        return out

    def plots(self, run, plot_dir):
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        p = self.params
        try:
            prof, ts, lab = self._ref()
        except data.DataError:
            return []
        fig, axs = plt.subplots(4, 2, figsize=(10, 10), sharex=True)
        for k, T in enumerate(PROFILE_TIMES):
            ax = axs.flat[k]
            cap = run.extra["captures"].get(T * self.tau)
            ax.plot(prof[:, 0], prof[:, k + 1], "k-", lw=1.5, label="analytic (BP1)")
            if cap is not None:
                wet = cap["D"][:, 0] > 10 * p.eps_dry
                ax.plot(run.x[wet] / p.d, cap["eta"][wet, 0] / p.d, "r--", lw=1, label="Level-0")
            ax.plot(run.x / p.d, -run.depth[:, 0] / p.d, color="0.5", lw=0.8)
            ax.set_xlim(-3, 20)
            ax.set_ylim(-0.03, 0.1)
            ax.set_title(f"t/tau = {T}", fontsize=9)
            if k == 0:
                ax.legend(fontsize=7)
        for ax in axs[-1]:
            ax.set_xlabel("x/d")
        fig.tight_layout()
        path1 = f"{plot_dir}/profiles_vs_bp1.png"
        fig.savefig(path1, dpi=110)
        plt.close(fig)
        fig, ax = plt.subplots(figsize=(6, 4))
        ax.plot(lab[:, 0], lab[:, 1], "o", ms=3, label="lab (Synolakis 1987)")
        hh = np.linspace(0.005, 0.06, 50)
        ax.plot(hh, [runup_law(v, p.cot_beta) for v in hh], "k-", label="run-up law")
        R, _ = self.runup(run)
        ax.plot([p.H_over_d], [R / p.d], "r*", ms=12, label="Level-0")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("H/d")
        ax.set_ylabel("R/d")
        ax.legend(fontsize=8)
        fig.tight_layout()
        path2 = f"{plot_dir}/runup_law.png"
        fig.savefig(path2, dpi=110)
        plt.close(fig)
        fig, ax = plt.subplots(figsize=(7, 3.5))
        ax.plot(ts[:, 0], ts[:, 1], "k-", label="analytic x/d = 0.25")
        ax.plot(run.probe_t / self.tau, run.probe_values["x_d_0.25"] / p.d, "r--", label="Level-0")
        ax.set_xlabel("t/tau")
        ax.set_ylabel("eta/d")
        ax.legend(fontsize=8)
        fig.tight_layout()
        path3 = f"{plot_dir}/gauge_x0.25.png"
        fig.savefig(path3, dpi=110)
        plt.close(fig)
        return [path1, path2, path3]


CASE = SWEPlaneBeach
