"""Level-0 sources: boundary time series from a file, solitary wave, seafloor deformation (Okada 1985).

Okada: the vertical seafloor displacement of a rectangular fault in an elastic half-space comes from Okada's
own DC3D routine (Okada 1992, which contains the 1985 surface solution) through the maintained package
``okada-wrapper`` (optional extra ``tisph[okada]``; ``pip install okada-wrapper``). The test suite checks it
against Okada (1985) Table 2 and against the point-source limit (DC3D0) far from a small fault.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np

from ..errors import CaseError


class BoundarySeries:
    """A boundary level eta_in(t) from samples: linear in time, ``after`` (default 0) past the last sample.

    ``from_file(path, time_col=0, value_col=1, scale=1.0)`` reads whitespace/comma columns and skips header
    lines; ``scale`` converts units (0.01 for cm)."""

    def __init__(self, t, value, after: float = 0.0, name: str = ""):
        t = np.asarray(t, dtype=np.float64)
        v = np.asarray(value, dtype=np.float64)
        if t.ndim != 1 or t.shape != v.shape or len(t) < 2:
            raise CaseError(f"boundary series {name}: need at least 2 (t, value) samples of equal length")
        if np.any(np.diff(t) <= 0):
            raise CaseError(f"boundary series {name}: times must increase")
        if not np.all(np.isfinite(v)):
            raise CaseError(f"boundary series {name}: values must be finite numbers")
        self.t, self.v, self.after, self.name = t, v, float(after), name

    @classmethod
    def from_file(cls, path, time_col=0, value_col=1, scale=1.0, after=0.0):
        name = os.path.basename(path)
        if not os.path.isfile(path):
            raise CaseError(f"boundary series file {path!r} does not exist")
        rows = []
        with open(path) as fh:
            for line in fh:
                s = line.replace(",", " ").split()
                if not s:
                    continue
                try:
                    rows.append((float(s[time_col]), float(s[value_col])))
                except (ValueError, IndexError):
                    if rows:
                        raise CaseError(f"boundary series {name}: a line after the data starts is not numbers: "
                                        f"{line.strip()[:60]!r}") from None
        if not rows:
            raise CaseError(f"boundary series {name}: no numeric rows")
        a = np.array(rows)
        return cls(a[:, 0], a[:, 1] * scale, after=after, name=name)

    @property
    def t_last(self) -> float:
        return float(self.t[-1])

    def __call__(self, t: float) -> float:
        if t > self.t[-1]:
            return self.after
        return float(np.interp(t, self.t, self.v))


def solitary_wave(x, H, d, x1, g=9.81):
    """KdV solitary wave eta = H sech^2(gamma (x - x1)), gamma = sqrt(3H/(4d^3)), moving to -x, with the
    long-wave depth-averaged velocity u = -sqrt(g/d) eta (Synolakis 1987; NTHMP BP1 initial condition)."""
    gam = math.sqrt(3.0 * H / (4.0 * d ** 3))
    eta = H / np.cosh(gam * (np.asarray(x) - x1)) ** 2
    return eta, -math.sqrt(g / d) * eta


# --------------------------------------------------------------------------------- Okada
def _dc3d():
    try:
        from okada_wrapper import dc3dwrapper
    except ImportError:
        raise CaseError("the Okada source needs the optional package okada-wrapper "
                        "(pip install okada-wrapper, or pip install tisph[okada])") from None
    return dc3dwrapper


@dataclass
class Fault:
    """Rectangular fault (Okada 1985). ``x, y``: the upper-edge centre in grid metres; ``depth``: depth of the
    upper edge (m, > 0); ``strike`` clockwise from +y (north, deg), ``dip`` (deg, down to the right of strike),
    ``rake`` (deg), ``slip`` (m), ``length`` along strike and ``width`` down dip (m)."""
    x: float
    y: float
    depth: float
    strike: float
    dip: float
    rake: float
    slip: float
    length: float
    width: float

    def errors(self) -> list:
        errs = []
        if self.depth < 0:
            errs.append("fault depth (upper edge) must be >= 0")
        if self.length <= 0 or self.width <= 0:
            errs.append("fault length and width must be positive")
        if not 0 < self.dip <= 90:
            errs.append("fault dip must be in (0, 90] degrees")
        return errs


def okada_displacement(x, y, x_ref, y_ref, depth, dip, al, aw, disl, poisson=0.25):
    """Surface displacement (ux, uy, uz) of Okada's DC3D in the fault's own frame.

    (x, y): observation points relative to the reference point (x_ref, y_ref) in fault coordinates (x along
    strike); ``depth`` of the reference point; ``al = (al1, al2)``, ``aw = (aw1, aw2)`` the fault extent along
    strike and up dip from it; ``disl`` = (strike-slip, dip-slip, tensile)."""
    dc3d = _dc3d()
    alpha = 1.0 / (2.0 * (1.0 - poisson))        # (lambda + mu) / (lambda + 2 mu)
    x = np.atleast_1d(np.asarray(x, dtype=np.float64))
    y = np.atleast_1d(np.asarray(y, dtype=np.float64))
    out = np.zeros((3,) + x.shape)
    for k in np.ndindex(x.shape):
        ok, u, _ = dc3d(alpha, [x[k] - x_ref, y[k] - y_ref, 0.0], depth, dip, list(al), list(aw), list(disl))
        if ok != 0:
            raise CaseError(f"Okada DC3D failed (code {ok}) at x = {x[k]:g}, y = {y[k]:g}")
        out[(slice(None),) + k] = u
    return out


def fault_uplift(fault: Fault, X, Y, poisson=0.25) -> np.ndarray:
    """Vertical seafloor displacement (m, up) of ``fault`` at grid points X, Y (m; x east, y north)."""
    errs = fault.errors()
    if errs:
        raise CaseError("; ".join(errs))
    th = math.radians(fault.strike)
    dp = math.radians(fault.dip)
    # along-strike unit vector (east, north) = (sin th, cos th); the dip direction is strike + 90 deg
    X = np.asarray(X, dtype=np.float64)
    Y = np.asarray(Y, dtype=np.float64)
    dxe, dyn = X - fault.x, Y - fault.y
    xs = dxe * math.sin(th) + dyn * math.cos(th)        # along strike from the upper-edge centre
    ys = dxe * math.cos(th) - dyn * math.sin(th)        # to the right of strike (down-dip side) positive
    # DC3D frame: y to the left of strike; reference point at the lower edge, depth of the lower edge
    w = fault.width
    d_bottom = fault.depth + w * math.sin(dp)
    xo = xs
    yo = -ys + w * math.cos(dp)                         # the lower edge lies w cos(dip) to the right
    disl = (fault.slip * math.cos(math.radians(fault.rake)), fault.slip * math.sin(math.radians(fault.rake)), 0.0)
    u = okada_displacement(xo, yo, 0.0, 0.0, d_bottom, fault.dip, (-fault.length / 2, fault.length / 2),
                           (0.0, w), disl, poisson)
    return u[2]


def apply_seafloor_uplift(depth, eta, uz, eps=0.0):
    """Instantaneous rupture: the seafloor moves by uz (up) everywhere (depth -= uz); the sea surface copies
    the seafloor motion where there is water (eta += uz on wet cells). Returns new (depth, eta)."""
    depth = np.asarray(depth, dtype=np.float64)
    eta = np.asarray(eta, dtype=np.float64)
    wet = eta + depth > eps
    new_depth = depth - uz
    new_eta = np.where(wet, eta + uz, -new_depth)
    return new_depth, new_eta
