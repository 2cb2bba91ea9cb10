"""Shared geometry of the wave-maker validation (thesis 4.3.1, Fig. 4.7-4.8, 4.12): not a case itself.

A straight tank of width W = 2.0 m with still water h = 1.0 m deep; a 1:2 run-up slope starts at x = 8.0 m;
the wall and plate tops are at 2.4 m. In the reference (``wavemaker_reference``) five piston plates across the width,
each W/5 wide with its face at x = 2.0 m, move with v = 1.57 sin(pi (t + theta)) m/s, theta = 0, 2/5, 4/5,
6/5, 8/5 (a pushing wave with a three-dimensional front). Each plate is the face of a 1.2 m long block, so
that the water never reaches behind a plate while neighbouring plates are at different positions (the
stroke is 2 x 1.57/pi = 1.0 m). The Level-1 region of the coupled runs starts at the wave-maker plane
x_w = 4.0 m. All lengths are multiples of 0.2 m, so that d0 = 0.1 and 0.2 (the zoom pair) share them.
"""
from __future__ import annotations

import math

import numpy as np

from tisph.geometry import Box, Container, HalfSpace
from tisph.geometry.band import fluid_lattice, wall_band
from tisph.geometry.scene import append_body, band_thickness
from tisph.geometry.solids import Union
from tisph.case import Probe, Scene
from tisph.motion import Body, Motion, Sinusoidal

W = 2.0           # tank width, m
DEPTH = 1.0       # still water depth, m
TOP = 2.4         # wall and plate top, m (the pushed wave runs up to 1.8 m at the plates)
H_WM = 1.8        # height of the wave-maker cell matrix above the floor, m
X_PLATE = 2.0     # plate faces at t = 0, m
BLOCK = 1.2       # plate block length behind the face, m
X_SLOPE = 8.0     # toe of the 1:2 run-up slope, m
SLOPE = 0.5       # dz/dx of the slope
X_END = X_SLOPE + TOP / SLOPE      # the slope reaches the wall top here
X_WM = 4.0        # wave-maker plane of the Level-1 runs, m
BOX = ((6.0, 0.0, 0.0), (8.0, W, TOP))   # measurement box (the thesis' red box, Fig. 4.7/4.12)
N_PLATES = 5
THETA = [0.0, 0.4, 0.8, 1.2, 1.6]
V_AMP = 1.57      # m/s
OMEGA = math.pi   # 1/s


class RampedSinusoid(Motion):
    """v(t) = r(t) A sin(omega t + phase) along x, r the smoothstep 3 s^2 - 2 s^3 (s = t / ramp) over
    ``ramp`` seconds (r = 1 afterwards; ramp = 0 is the thesis' impulsive start). The displacement is the
    exact integral (closed form on [0, ramp] by Simpson's rule on 64 panels, then analytic)."""

    def __init__(self, amplitude, omega, phase, ramp):
        self.A, self.w, self.ph, self.ramp = float(amplitude), float(omega), float(phase), float(ramp)
        self._base = Sinusoidal(amplitude=self.A, omega=self.w, phase=self.ph)
        if self.ramp > 0:
            tt = np.linspace(0.0, self.ramp, 129)
            vv = np.array([self._v(t) for t in tt])
            h = tt[1] - tt[0]
            self._x_ramp = h / 3 * (vv[0] + vv[-1] + 4 * vv[1:-1:2].sum() + 2 * vv[2:-1:2].sum())
            self._tt, self._cum = tt, np.concatenate([[0.0], np.cumsum(0.5 * h * (vv[1:] + vv[:-1]))])

    def _r(self, t):
        if self.ramp <= 0 or t >= self.ramp:
            return 1.0, 0.0
        s = max(t, 0.0) / self.ramp
        return 3 * s * s - 2 * s ** 3, (6 * s - 6 * s * s) / self.ramp

    def _v(self, t):
        r, _ = self._r(t)
        return r * self.A * math.sin(self.w * t + self.ph)

    def state(self, t):
        t = float(t)
        e = np.array([1.0, 0.0, 0.0])
        r, dr = self._r(t)
        v = r * self.A * math.sin(self.w * t + self.ph)
        a = dr * self.A * math.sin(self.w * t + self.ph) + r * self.A * self.w * math.cos(self.w * t + self.ph)
        if self.ramp <= 0:
            return self._base.state(t)
        if t <= self.ramp:
            # Simpson on the sub-interval [0, t] (64 panels)
            tt = np.linspace(0.0, max(t, 0.0), 65)
            vv = np.array([self._v(q) for q in tt])
            h = tt[1] - tt[0]
            x = h / 3 * (vv[0] + vv[-1] + 4 * vv[1:-1:2].sum() + 2 * vv[2:-1:2].sum())
        else:
            x = self._x_ramp + self.A / self.w * (math.cos(self.w * self.ramp + self.ph) - math.cos(self.w * t + self.ph))
        return x * e, v * e, a * e

    def describe(self):
        return {"type": "RampedSinusoid", "amplitude": self.A, "omega": self.w, "phase": self.ph, "ramp": self.ramp}


def tank_solid(with_slope=True):
    """Floor, side walls, the slope and the end wall (the back of the tank is left open: the plate blocks
    close it in the reference, the wave maker in the Level-1 runs)."""
    big = 20.0
    parts = [Container((-big, 0.0, 0.0), (X_END, W, TOP))]
    if with_slope:
        n = np.array([-SLOPE, 0.0, 1.0])
        parts.append(HalfSpace((X_SLOPE, 0.0, 0.0), n / np.linalg.norm(n)))
    return Union(*parts)


def still_water(solid, d0, x0):
    """The lattice of still water from x0 to the shoreline on the slope."""
    x_shore = X_SLOPE + DEPTH / SLOPE
    return fluid_lattice(solid, d0, (x0, 0.0, 0.0), (x_shore, W, DEPTH))


def build(d0, h_factor, x_start, plates=False, ramp=0.5, x_wet_lo=None, theta_scale=1.0, theta_shift=0.0):
    """Scene of the tank from x_start (the plate faces or the wave-maker plane) to the end."""
    t = band_thickness(d0, h_factor)
    solid = tank_solid()
    fluid = still_water(solid, d0, x_start)
    lo = np.array([x_start - 4 * d0 - t if not plates else 0.0, -t, -t])
    hi = np.array([X_END + t, W + t, TOP + t])
    wet_lo = x_wet_lo if x_wet_lo is not None else x_start - 4 * d0
    band = wall_band(solid, d0, lo, hi, t, ((wet_lo, 0.0, 0.0), (X_END, W, TOP)))
    sc = Scene(fluid, band.x, band.d, band.n, box_lo=lo, box_hi=hi + np.array([0.0, 0.0, 1.0]))
    sc.fluid_region = lambda x: ((x[:, 1] >= 0) & (x[:, 1] <= W) & (x[:, 2] >= -1e-9) & (x[:, 0] <= X_END)
                                 & (x[:, 2] >= SLOPE * (x[:, 0] - X_SLOPE) - 1e-9))
    if plates:
        wp = W / N_PLATES
        for k, th in enumerate(THETA):
            motion = RampedSinusoid(V_AMP, OMEGA, OMEGA * (th * theta_scale + theta_shift), ramp)
            y0, y1 = k * wp, (k + 1) * wp
            block = Box((X_PLATE - BLOCK, y0, -1.0), (X_PLATE, y1, TOP + 1.0))
            # band on the block's faces the water can touch: the face, and the sides as far as the
            # stroke (1.0 m) exposes them
            append_body(sc, block, Body(f"plate{k + 1}", motion), d0, h_factor,
                        (X_PLATE - BLOCK, y0, 0.0), (X_PLATE, y1, TOP),
                        wet_box=((X_PLATE - 1.05, y0 - 1e-9, 0.0), (X_PLATE + 1e-9, y1 + 1e-9, TOP)))
    return sc, band


def interface_probes(d0):
    """Pressure at mid-depth half a spacing behind and ahead of the wave-maker plane, on each plate's centre
    line (the pressure jump across the interface), and the measurement box."""
    out = []
    wp = W / N_PLATES
    for k in range(N_PLATES):
        y = (k + 0.5) * wp
        out.append(Probe(f"p_in{k + 1}", (X_WM - 0.5 * d0, y, 0.5)))
        out.append(Probe(f"p_out{k + 1}", (X_WM + 0.5 * d0, y, 0.5)))
        out.append(Probe(f"eta{k + 1}", (X_WM + 1.0, y, 0.0), kind="elevation", z_range=(0.0, TOP)))
    out.append(Probe("box", BOX[0], kind="box", box_hi=BOX[1]))
    return out
