"""Prescribed rigid translations of wall bodies (gates, pistons, wave-maker plates, shaken tanks).

A motion gives, at time t, the displacement of the body from its built position, its velocity and its
acceleration (all (3,) arrays, SI units). The ISPH step uses the velocity in the SGFGP velocity mapping
(3.10)-(3.11) and the acceleration in the Neumann term f = g - a_wall (3.6)/(3.12), both at the middle of
the step, and moves the body's wall particles by the exact displacement difference over the step.
Bodies translate only (their wall normals and distances stay valid); a rotating body would need its
normals turned each step, which no case needs yet.

Impulsive starts: a velocity that jumps (``Linear`` with ``ramp=0``) has an infinite acceleration at the
jump, which no time step can represent; the jump is taken in one step. That is harmless when the motion is
tangential to the wetted faces (a gate lifted out of the water, plates sliding apart); for a motion
normal to a wetted face use ``ramp > 0`` so that the Neumann term sees the acceleration.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def _unit(direction, kind: str) -> tuple:
    """``direction`` scaled to unit length (a motion's axis)."""
    d = np.asarray(direction, float)
    nrm = np.linalg.norm(d)
    if nrm == 0:
        raise ValueError(f"{kind} motion: direction must be non-zero")
    return tuple(d / nrm)


class Motion:
    """Base class: ``state(t) -> (displacement, velocity, acceleration)``."""

    def state(self, t: float):
        raise NotImplementedError

    def displacement(self, t: float) -> np.ndarray:
        return self.state(t)[0]

    def extent(self, t0: float, t1: float, samples: int = 200):
        """Component-wise min and max of the displacement over [t0, t1] (sampled, end points included)."""
        ts = np.linspace(t0, t1, samples)
        d = np.array([self.displacement(float(t)) for t in ts])
        return d.min(axis=0), d.max(axis=0)

    def describe(self) -> dict:
        return {"type": type(self).__name__, **{k: (list(v) if isinstance(v, (tuple, np.ndarray)) else v)
                                                for k, v in vars(self).items()}}


@dataclass
class Fixed(Motion):
    def state(self, t):
        z = np.zeros(3)
        return z, z.copy(), z.copy()


@dataclass
class Linear(Motion):
    """Constant velocity between ``t_start`` and ``t_stop`` (None: forever), at rest before and after.

    With ``ramp > 0`` the speed rises (and falls) linearly over ``ramp`` seconds, so the acceleration is
    finite (|v| / ramp); the travelled distance is the same as without the ramp.
    """
    velocity: tuple = (0.0, 0.0, 0.0)
    t_start: float = 0.0
    t_stop: float | None = None
    ramp: float = 0.0

    def __post_init__(self):
        self.velocity = tuple(float(v) for v in self.velocity)
        if self.t_stop is not None and self.t_stop <= self.t_start:
            raise ValueError("Linear motion: t_stop must be after t_start")
        if self.ramp < 0:
            raise ValueError("Linear motion: ramp must be >= 0")
        if self.t_stop is not None and 2 * self.ramp > self.t_stop - self.t_start:
            raise ValueError("Linear motion: two ramps do not fit between t_start and t_stop")

    def _s(self, t):
        """(distance factor s, ds/dt, d2s/dt2) for a unit velocity."""
        r, t0 = self.ramp, self.t_start
        t1 = math.inf if self.t_stop is None else self.t_stop

        def up(tau):                        # integral of the trapezoid speed profile from t0
            if tau <= 0:
                return 0.0, 0.0, 0.0
            if r > 0 and tau < r:
                return 0.5 * tau * tau / r, tau / r, 1.0 / r
            return tau - 0.5 * r, 1.0, 0.0
        if t <= t1 - r or r == 0 and t <= t1:
            return up(t - t0)
        # ramp down (mirror of the ramp up) and rest after t1
        total = up(t1 - t0)[0] - 0.5 * r
        if t >= t1:
            return total, 0.0, 0.0
        tau = t1 - t
        return total - 0.5 * tau * tau / r, tau / r, -1.0 / r

    def state(self, t):
        s, ds, dds = self._s(float(t))
        v = np.array(self.velocity)
        return s * v, ds * v, dds * v


@dataclass
class Sinusoidal(Motion):
    """Velocity v(t) = amplitude * sin(omega t + phase) along ``direction`` (unit vector); displacement
    zero at t = 0, i.e. x(t) = amplitude/omega (cos(phase) - cos(omega t + phase))."""
    amplitude: float = 0.0
    omega: float = 1.0
    phase: float = 0.0
    direction: tuple = (1.0, 0.0, 0.0)

    def __post_init__(self):
        if self.omega <= 0:
            raise ValueError("Sinusoidal motion: omega must be positive")
        self.direction = _unit(self.direction, "Sinusoidal")

    def state(self, t):
        e = np.array(self.direction)
        A, w, ph = self.amplitude, self.omega, self.phase
        x = A / w * (math.cos(ph) - math.cos(w * t + ph))
        v = A * math.sin(w * t + ph)
        a = A * w * math.cos(w * t + ph)
        return x * e, v * e, a * e


@dataclass
class Harmonic(Motion):
    """Displacement x(t) = amplitude r(t) sin(omega t) along ``direction`` (unit vector), a harmonic oscillation
    about the built position (a shaken tank, a sloshing test). r rises from 0 to 1 as sin^2(pi t / (2 ramp))
    over ``ramp`` seconds (0: none), so that velocity and acceleration start from zero instead of jumping."""
    amplitude: float = 0.0       # m
    omega: float = 1.0           # rad/s
    ramp: float = 0.0            # s
    direction: tuple = (1.0, 0.0, 0.0)

    def __post_init__(self):
        if self.omega <= 0 or self.ramp < 0:
            raise ValueError("Harmonic motion: omega must be positive and ramp >= 0")
        self.direction = _unit(self.direction, "Harmonic")

    def _r(self, t):
        """(r, r', r'') of the ramp."""
        T = self.ramp
        if T <= 0 or t >= T:
            return 1.0, 0.0, 0.0
        if t <= 0:
            return 0.0, 0.0, 0.0
        c = math.pi / (2.0 * T)
        return (math.sin(c * t) ** 2, c * math.sin(2 * c * t), 2 * c * c * math.cos(2 * c * t))

    def state(self, t):
        e = np.array(self.direction)
        A, w = self.amplitude, self.omega
        if t <= 0:
            z = np.zeros(3)
            return z, z.copy(), z.copy()
        r, dr, ddr = self._r(float(t))
        s, c = math.sin(w * t), math.cos(w * t)
        x = A * r * s
        v = A * (dr * s + r * w * c)
        a = A * (ddr * s + 2 * dr * w * c - r * w * w * s)
        return x * e, v * e, a * e


class Tabulated(Motion):
    """Displacement given at times ``t`` (N,) as ``x`` (N, 3); velocity and acceleration by finite
    differences of the piecewise-cubic (monotone where the data are) interpolant, constant outside."""

    def __init__(self, t, x):
        from scipy.interpolate import CubicSpline
        t = np.asarray(t, float)
        x = np.asarray(x, float).reshape(len(t), 3)
        if len(t) < 2 or np.any(np.diff(t) <= 0):
            raise ValueError("Tabulated motion needs at least two strictly increasing times")
        self.t, self.x = t, x
        self._sp = CubicSpline(t, x, axis=0, bc_type="clamped")

    def state(self, t):
        tt = min(max(float(t), self.t[0]), self.t[-1])
        if t <= self.t[0] or t >= self.t[-1]:
            return self._sp(tt), np.zeros(3), np.zeros(3)
        return self._sp(tt), self._sp(tt, 1), self._sp(tt, 2)

    def describe(self):
        return {"type": "Tabulated", "n": int(len(self.t)), "t": [float(self.t[0]), float(self.t[-1])]}


@dataclass
class Body:
    """A wall body: a name and its motion. Its wall particles carry ``body = index`` in the ParticleSet."""
    name: str
    motion: Motion
