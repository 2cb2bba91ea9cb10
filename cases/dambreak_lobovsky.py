"""Dam break with a lifted gate against Lobovsky et al. 2014 (thesis 3.3.2); 27,000 fluid particles at d0 = 0.01, ~9 min on one core.

Tank 1.610 x 0.150 x 0.600 m; a water column 0.600 m long and H = 0.3 m deep held by a gate that is lifted
at the experiment's median speed (thesis: 3.46 m/s for H = 0.3 m, 4.53 m/s for H = 0.6 m) from t = 0.
Pressure sensors on the downstream wall at 3, 15, 30 and 80 mm above the floor on the centre line
(sensors 1, 2, 3, 4) and sensor 2L at 15 mm half way to the side wall; water-level gauges H1-H4 at
x = 0.300, 0.865, 1.114, 1.3625 m on the centre line. Compared non-dimensionally (t* = t sqrt(g/H),
p* = p/(rho0 g H), h* = h/H) with the single "peak event" run and the sensor-2 2.5-97.5 % band of the
repeat runs, and with the measured water levels (H = 0.3 m data only: ``--set H=0.6`` builds the 600 mm
geometry and runs without the comparison). L. Lobovsky et al., J. Fluids Struct. 48 (2014) 407-434.

Model choices (docs/validation/dambreak_lobovsky.md): the gate is a moving wall body ``gate_thickness`` thick (default:
the wall band, 3 d0) whose upstream face is at x = 0.6 m; it starts at full speed (the motion is tangential
to its wetted face, so the Neumann term needs no acceleration) and stops once its lower edge is at the tank
top. The tank width need not be a multiple of d0: the column is filled with the lattice rows that fit,
centred across the width, and ``fluid_volume_ratio`` in the metrics says how much water that is.
With the scheme's walls (the adjoint wall pair and pair collisions) the total energy never rises above its
initial value (docs/stability.md). The slip walls carry the
turbulent wall stress (``wall_friction = werner_wengle``; ``--set wall_friction=none`` for frictionless walls)
and dt = 0.075 d0 s/m shortens where the Courant number would pass 0.3.
The tank is closed by a lid at its top (``lid``), with a slot the gate is lifted through,
which the lifted gate closes: the jet up the downstream wall climbs above 0.6 m (1.1 m in the open tank at
d0 = 0.01) and the experimenters' own group models the tank closed at 0.6 m (AQUAgpusph's 2D
``lobovsky_etal_2014`` example has a top wall there; the data README does not say). ``--set lid=false``
gives the open tank, whose spray over the rim is ``n_lost_over_rim``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tisph import data
from tisph.case import Case, CaseError, ISPHParams, Probe
from tisph.geometry import Box, Container
from tisph.geometry.scene import append_body, band_thickness, solid_scene
from tisph.motion import Body, Linear
from tisph.signals import peak_running_mean, total_variation_rate

GATE_SPEED = {0.3: 3.46, 0.6: 4.53}          # thesis 3.3.2, median of the experiment
IMPACT_P = 0.1                                # the impact: the first t* with sensor-1 p* above this
SENSOR_FILES = {"sensor1": "sensors_5", "sensor2": "sensors_4", "sensor2L": "sensors_3",
                "sensor3": "sensors_2", "sensor4": "sensors_1"}     # file names are numbered in reverse
NOISE_WINDOW = (3.0, 7.0)   # t*: after the impact, where the experiment's pressure is a plateau with its own noise
NOISE_RATE = 1000.0         # Hz: both series are compared at this rate (the box filter of tisph.signals)
PEAK_WINDOW = 0.05          # t* (8.7 ms): the impact peak as the largest mean over this window, which converges
#                             with the step where the one-sample peak does not (docs/stability.md)
GAUGE_FILES = {"H1": ["H1_2"], "H2": ["H2_3", "H2_4"], "H3": ["H3_3", "H3_4"], "H4": ["H4_4", "H4_5"]}


def exp_impact_t(data_dir=None):
    """The experiment's impact time: the first t* at which sensor 1 of the peak-event run reads p* > IMPACT_P
    (t* = 2.44375)."""
    f = SENSOR_FILES["sensor1"]
    e = np.loadtxt(data.path("lobovsky2014", f"H300_single_run_pressure/Fig18_peak_event_5_{f}.dat", data_dir))
    return float(e[np.argmax(e[:, 1] > IMPACT_P), 0])


@dataclass
class Params(ISPHParams):
    d0: float = 0.01
    dt: float = 0.0              # 0: 0.075 s/m x d0 (thesis: 0.1 s/m, 2e-4 s at d0 = 0.002)
    courant_target: float = 0.3  # adaptive: the step shortens where |v|max dt / h would pass 0.3
    t_end: float = 0.0           # 0: t* = 7
    rho0: float = 997.0
    nu: float = 8.9e-7
    epsilon: float = 0.0
    les: bool = True
    # the turbulent wall stress on the slip walls: the flow into the corner after the impact keeps less head
    wall_friction: str = "werner_wengle"
    clip_negative_pressure: bool = False  # clipping delays the front (impact 0.14 t* late at d0 = 0.01)
    lost_particles: str = "remove"        # spray that leaves the box is counted in n_lost, the run goes on
    probe_every: float = 0.0     # every step
    L: float = 1.61              # tank length (x)
    W: float = 0.15              # tank width (y)
    tank_height: float = 0.0     # m; 0: 0.6 m (the experiment's tank) or H + 0.3 m for deeper columns
    # the tank is closed at tank_height, with a slot the gate is lifted through;
    # false: the open tank, where the jet climbs over the walls (n_lost_over_rim)
    lid: bool = True
    # the gauges read the highest surface in their column ("top"); "bed": the top of the water standing on
    # the floor, not a sheet under the lid above an air gap, but also not a plunging bore over its air
    # cavity (docs/validation/dambreak_lobovsky.md)
    gauge_layer: str = "top"
    column: float = 0.6          # water column length
    H: float = 0.3               # water depth
    gate_speed: float = 0.0      # m/s; 0: the thesis' median speed for H = 0.3 or 0.6
    gate_thickness: float = 0.0  # m; 0: the wall band (3 d0)
    sensor_radius: float = 0.0   # m; sensor face radius (0: a point; a face below d0 reads like a point)
    data_dir: str = ""

    def auto_dt(self):
        return 0.075 * self.d0

    def tank(self):
        return self.tank_height if self.tank_height > 0 else max(0.6, self.H + 0.3)

    def auto_t_end(self):
        return 7.0 / math.sqrt(self.g / self.H)

    def validate(self):
        errs = super().validate() + self.lattice_errors(("column", "H"), 4)
        if not self.W >= 3 * self.d0:
            errs.append(f"W = {self.W} must hold at least 3 particles across (d0 = {self.d0})")
        if not self.L > self.column + 0.1:
            errs.append("L must exceed the column length by at least 0.1 m")
        if not self.tank() > self.H:
            errs.append("tank_height must exceed H")
        if self.gate_speed < 0 or self.gate_thickness < 0 or self.sensor_radius < 0:
            errs.append("gate_speed, gate_thickness and sensor_radius must be >= 0")
        if self.gauge_layer not in ("bed", "top"):
            errs.append(f"gauge_layer must be 'bed' or 'top' (got {self.gauge_layer!r})")
        if self.gate_speed == 0 and not any(abs(self.H - k) < 1e-9 for k in GATE_SPEED):
            errs.append(f"no measured gate speed for H = {self.H}; give --set gate_speed=M/S")
        return errs


class DamBreakLobovsky(Case):
    name = "dambreak_lobovsky"
    Params = Params

    def __init__(self, params):
        super().__init__(params)
        p = params
        # centre the lattice rows across the width: the gap to each side wall is the same
        n_y = int(math.floor(p.W / p.d0 + 1e-9))
        self.y0 = -0.5 * (p.W - n_y * p.d0)
        self.n_y = n_y
        self.gate_speed = p.gate_speed or next(v for k, v in GATE_SPEED.items() if abs(p.H - k) < 1e-9)
        self.t_scale = math.sqrt(p.H / p.g)          # t = t* t_scale

    # ---------------------------------------------------------------- scene
    def build(self):
        p = self.params
        t = band_thickness(p.d0, p.h_factor)
        y0, y1 = self.y0, self.y0 + p.W
        tg = p.gate_thickness or t
        tank = Container((0, y0, 0), (p.L, y1, p.tank()), open_top=not p.lid)
        if p.lid:
            # the slot the gate is lifted through; once the gate stops, its lower face closes it, flush with
            # the lid's lower face
            tank = tank - Box((p.column, y0 - 1.0, p.tank()), (p.column + tg, y1 + 1.0, p.tank() + t + 1.0))
        top_hi = p.tank() + (t if p.lid else 0.0)
        sc, self.band = solid_scene(tank, p.d0, p.h_factor, (0, y0, 0), (p.column, y1, p.H),
                                    (-t, y0 - t, -t), (p.L + t, y1 + t, top_hi),
                                    wet_box=((0, y0, 0), (p.L, y1, p.tank())))
        # the neighbour grid reaches 2.5 m above the walls: the lifted gate, and spray at coarse d0 in the open tank
        sc.box_hi = np.array([p.L + t, y1 + t, p.tank() + 2.5])
        # the open tank: a jet may rise above its walls and fall back, it is lost only when it leaves the tank's
        # footprint; with the lid, fluid above the lid went through it
        z_top = p.tank() if p.lid else np.inf
        sc.fluid_region = lambda x: ((x[:, 0] >= 0) & (x[:, 0] <= p.L) & (x[:, 1] >= y0) & (x[:, 1] <= y1)
                                     & (x[:, 2] >= 0) & (x[:, 2] <= z_top))
        top = p.H + max(0.1, 3 * p.d0)
        gate = Box((p.column, y0 - 1.0, 0.0), (p.column + tg, y1 + 1.0, top))   # side faces outside the tank
        lift = p.tank()
        motion = Linear(velocity=(0.0, 0.0, self.gate_speed), t_start=0.0, t_stop=lift / self.gate_speed)
        self.gate_band = append_body(sc, gate, Body("gate", motion), p.d0, p.h_factor,
                                     (p.column, y0, 0.0), (p.column + tg, y1, top))
        self.gate_box = (p.column, p.column + tg, top)
        self.n_fluid_built = len(sc.fluid_x)
        return sc

    def probes(self):
        p = self.params
        yc = self.y0 + p.W / 2
        x = p.L
        nrm = (1.0, 0.0, 0.0)
        sensors = {"sensor1": (yc, 0.003), "sensor2": (yc, 0.015), "sensor2L": (self.y0 + p.W / 4, 0.015),
                   "sensor3": (yc, 0.030), "sensor4": (yc, 0.080)}
        out = [Probe(k, (x, y, z), "pressure", radius=p.sensor_radius, normal=nrm) for k, (y, z) in sensors.items()]
        for k, xg in (("H1", 0.300), ("H2", 0.865), ("H3", 1.114), ("H4", 1.3625)):
            out.append(Probe(k, (xg, yc, 0.0), "elevation", z_range=(0.0, p.tank()), layer=p.gauge_layer))
        return out

    # ---------------------------------------------------------------- reference data
    def _exp(self):
        p = self.params
        dd = p.data_dir or None
        sens = {}
        for k, f in SENSOR_FILES.items():
            sens[k] = np.loadtxt(data.path("lobovsky2014", f"H300_single_run_pressure/Fig18_peak_event_5_{f}.dat", dd))
        band = np.loadtxt(data.path("lobovsky2014", "H300_pressure_percentiles/"
                                    "Fig31_Wemmenhove_sensor2_compared_graph.csv", dd), delimiter=",", skiprows=1)
        gauges = {}
        for k, files in GAUGE_FILES.items():
            gauges[k] = [np.loadtxt(data.path("lobovsky2014", f"H300_water_levels/Fig16_WaterLevels_{f}.dat", dd))
                         for f in files]
        return sens, band, gauges

    def _series(self, run):
        p = self.params
        ts = run.probe_t / self.t_scale
        pst = {k: run.probe_values[k] / (p.rho0 * p.g * p.H) for k in SENSOR_FILES}
        hst = {k: run.probe_values[k] / p.H for k in GAUGE_FILES}
        return ts, pst, hst

    # ---------------------------------------------------------------- metrics and plots
    def metrics(self, run):
        p = self.params
        ts, pst, hst = self._series(run)
        c = run.cols
        fl = run.fluid_mask()
        x = c["x"][fl]
        over, through = self.lost_split(run.extra.get("exits", []))
        out = {"fluid_volume_ratio": self.n_fluid_built * p.d0 ** 3 / (p.column * p.W * p.H),
               "n_penetrated": int(self._penetrated(x, run.summary["t_end"]).sum()),
               # where the lost particles last left the tank's footprint: above its walls (spray over the
               # open rim) or below their top (through a wall)
               "n_lost_over_rim": over, "n_lost_through_walls": through,
               "t_star_end": float(ts[-1]) if len(ts) else 0.0,
               "gate_speed": self.gate_speed}
        if len(ts) < 2:
            return out
        win = ts <= 7.0 + 1e-9
        for k in ("sensor1", "sensor2"):
            i = int(np.argmax(np.where(win, pst[k], -np.inf)))
            out[f"{k}_peak"] = float(pst[k][i])
            out[f"{k}_peak_t"] = float(ts[i])
            out[f"{k}_peak_windowed"] = peak_running_mean(ts, pst[k], PEAK_WINDOW, 0.0, min(7.0, float(ts[-1])))
        hit = np.nonzero(pst["sensor1"] > IMPACT_P)[0]
        out["impact_t"] = float(ts[hit[0]]) if len(hit) else None
        try:
            t_exp = exp_impact_t(p.data_dir or None)
        except data.DataError as exc:
            t_exp = None
            out["reference_data"] = f"not compared: {exc}"
        out["impact_t_error"] = float(ts[hit[0]] - t_exp) if len(hit) and t_exp is not None else None
        if abs(p.H - 0.3) > 1e-9:
            return out                               # the data are for H = 0.3 m only
        try:
            sens, band, gauges = self._exp()
        except data.DataError as exc:                # run without the comparison, say why
            out["reference_data"] = f"not compared: {exc}"
            return out
        e2 = sens["sensor2"]
        out["sensor2_peak_windowed_exp"] = peak_running_mean(e2[:, 0], e2[:, 1], PEAK_WINDOW, 0.0, 7.0)
        out["sensor2_peak_windowed_rel_error"] = abs(out["sensor2_peak_windowed"] / out["sensor2_peak_windowed_exp"] - 1.0)
        sel = (ts >= 2.0) & (ts <= 7.0)
        if sel.any():
            lo = np.interp(ts[sel], band[:, 0], band[:, 1])
            hi = np.interp(ts[sel], band[:, 0], band[:, 3])
            ps2 = pst["sensor2"][sel]
            dist = np.where(ps2 < lo, lo - ps2, np.where(ps2 > hi, ps2 - hi, 0.0))
            out["sensor2_band_rmse"] = float(np.sqrt(np.mean(dist ** 2)))
            out["sensor2_inside_band_fraction"] = float(np.mean(dist == 0.0))
        # pressure noise after the impact: total variation per second of sensor 2 at 1 kHz, against the
        # experiment's single run over the same window (t* in [3, 7])
        t0, t1 = NOISE_WINDOW[0] * self.t_scale, min(NOISE_WINDOW[1], float(ts[-1])) * self.t_scale
        if t1 > t0:
            exp2 = sens["sensor2"]
            tv = total_variation_rate(run.probe_t, pst["sensor2"], NOISE_RATE, t0, t1)
            tv_exp = total_variation_rate(exp2[:, 0] * self.t_scale, exp2[:, 1], NOISE_RATE, t0, t1)
            out["sensor2_tv_rate"] = tv
            out["sensor2_tv_rate_exp"] = tv_exp
            out["sensor2_noise_ratio"] = tv / tv_exp
        rm = []
        tmax = min(7.0, float(ts[-1]))
        for k, series in gauges.items():
            errs = []
            for s in series:
                m = (s[:, 0] >= 0) & (s[:, 0] <= tmax)
                sim = np.interp(s[m, 0], ts, hst[k])
                errs.append(np.sqrt(np.mean((sim - s[m, 1]) ** 2)))
            out[f"{k}_rmse"] = float(np.mean(errs))
            rm.append(np.mean(errs))
        out["gauge_rmse"] = float(np.mean(rm))
        return out

    def lost_split(self, exits):
        """(over the rim, through a wall): the lost particles counted by where they last left the tank's
        footprint, above the top of its walls (spray over the open rim) or below it."""
        lost = [r for r in exits if r["lost"]]
        if self.params.lid:
            return 0, len(lost)                      # no rim: whatever left the tank went through a wall
        over = sum(1 for r in lost if r["x"][2] >= self.params.tank() - 0.25 * self.params.d0)
        return int(over), int(len(lost) - over)

    def _penetrated(self, x, t):
        """Fluid particles inside the solid of the tank walls (between their inner and outer faces, below the
        rim) or inside the gate at its final position. Spray that went over the open rim and lies outside the
        tank is not in a wall: it is counted in ``n_lost_over_rim`` when it leaves the box."""
        p = self.params
        y0, y1 = self.y0, self.y0 + p.W
        t_w = band_thickness(p.d0, p.h_factor)
        inner = (x[:, 0] >= 0) & (x[:, 0] <= p.L) & (x[:, 1] >= y0) & (x[:, 1] <= y1) & (x[:, 2] >= 0)
        z_top = p.tank() + (t_w if p.lid else 0.0)
        inner &= x[:, 2] <= p.tank()
        outer = ((x[:, 0] >= -t_w) & (x[:, 0] <= p.L + t_w) & (x[:, 1] >= y0 - t_w) & (x[:, 1] <= y1 + t_w)
                 & (x[:, 2] >= -t_w) & (x[:, 2] < z_top))
        out = outer & ~inner
        xg0, xg1, top = self.gate_box
        dz = self.params.tank() if t * self.gate_speed > p.tank() else t * self.gate_speed
        in_gate = (x[:, 0] > xg0) & (x[:, 0] < xg1) & (x[:, 2] > dz) & (x[:, 2] < top + dz)
        return out | in_gate

    def plots(self, run, plot_dir):
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        p = self.params
        ts, pst, hst = self._series(run)
        have_data = abs(p.H - 0.3) < 1e-9
        sens, band, gauges = {}, None, {}
        if have_data:
            try:
                sens, band, gauges = self._exp()
            except data.DataError:
                have_data = False
        paths = []
        fig, axs = plt.subplots(5, 1, figsize=(8, 12), sharex=True)
        for ax, k in zip(axs, SENSOR_FILES):
            if have_data:
                e = sens[k]
                ax.plot(e[:, 0], e[:, 1], color="0.55", lw=0.6, label="experiment (single run)")
                if k == "sensor2":
                    ax.fill_between(band[:, 0], band[:, 1], band[:, 3], color="tab:orange", alpha=0.3,
                                    label="2.5-97.5 % of repeats")
            ax.plot(ts, pst[k], color="tab:blue", lw=1.0, label=f"tisph d0 = {p.d0:g}")
            ax.set_ylabel(f"{k}  p*")
            ax.set_xlim(0, 7.2)
            ax.legend(fontsize=7, loc="upper right")
        axs[-1].set_xlabel(r"$t^* = t\sqrt{g/H}$")
        axs[0].set_title(f"dam break H = {p.H:g} m: pressure on the downstream wall")
        fig.tight_layout()
        path = f"{plot_dir}/pressure_sensors.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        paths.append(path)
        fig, axs = plt.subplots(4, 1, figsize=(8, 9), sharex=True)
        for ax, k in zip(axs, GAUGE_FILES):
            for i, s in enumerate(gauges.get(k, [])):
                ax.plot(s[:, 0], s[:, 1], color=("0.3", "0.6")[i % 2], lw=0.8, label=f"experiment {i + 1}")
            ax.plot(ts, hst[k], color="tab:blue", lw=1.0, label="tisph")
            ax.set_ylabel(f"{k}  h/H")
            ax.set_xlim(0, 7.2)
            ax.legend(fontsize=7, loc="upper right")
        axs[-1].set_xlabel(r"$t^*$")
        axs[0].set_title("water levels")
        fig.tight_layout()
        path = f"{plot_dir}/water_levels.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        paths.append(path)
        return paths


CASE = DamBreakLobovsky
