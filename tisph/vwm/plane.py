"""The inflow plane of a virtual wave maker: where its cells sit, in local coordinates.

A plane is given by ``origin`` (a point at the bed end of the line: the first end of the inflow line at the
bottom of the lowest cell row), the horizontal main-flow direction ``normal`` N_f (pointing *into* the
Level-1 domain), the line length ``width`` and the height ``height`` covered by cell rows, and the cell
size ``d0``. Local coordinates of a point x:

    xi = (x - origin) . N_f      distance ahead of the plane (cells sit at xi < 0, the fluid at xi > 0)
    s  = (x - origin) . e_s      along the line, e_s = e_z x N_f (to the left of N_f)
    zl = (x - origin) . e_z      above the bottom of the lowest row

Rows are (is, iz), is = 0 .. n_s - 1 along the line, iz = 0 .. n_z - 1 upward, index r = is * n_z + iz;
a row's centre on the plane is origin + (is + 1/2) d0 e_s + (b_is + (iz + 1/2) d0) e_z, and its three cells
(columns c = 0, 1, 2, c = 0 on the water side) are at xi = L_r - (c + 1/2) d0, L_r the row's travel (4.1).

**Over a varying bed** (``bed``): each line position's column of rows starts at its own bed, b_is above the
origin (b = 0 everywhere for a flat bed), and ``height`` is the column's height above it. ``bed`` is the
ground's z at the line positions' centres: n_s values, or a function (x, y) -> z such as
:meth:`tisph.geometry.Terrain.elevation`. The rows then leave no gap above the ground and none of them lies
in it, and the wet share of each column is (level - bed) (``WaveMakerSpec.wet_fraction``), so the released
volume is the Level-0 flux u (eta + depth) through the line.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass
class InflowPlane:
    origin: tuple
    normal: tuple
    width: float
    height: float
    d0: float
    bed: object = None

    def __post_init__(self):
        n = np.asarray(self.normal, float)
        if n.shape != (3,) or abs(n[2]) > 1e-9 or np.linalg.norm(n) == 0:
            raise ValueError("InflowPlane: normal must be a non-zero horizontal 3-vector (nx, ny, 0)")
        self.n_f = n / np.linalg.norm(n)
        self.e_z = np.array([0.0, 0.0, 1.0])
        self.e_s = np.cross(self.e_z, self.n_f)
        self.o = np.asarray(self.origin, float)
        if not (self.d0 > 0 and self.width > 0 and self.height > 0):
            raise ValueError("InflowPlane: d0, width and height must be positive")
        self.n_s = int(round(self.width / self.d0))
        self.n_z = int(round(self.height / self.d0))
        for nm, v, k in (("width", self.width, self.n_s), ("height", self.height, self.n_z)):
            if k < 1 or abs(v - k * self.d0) > 1e-6 * self.d0:
                raise ValueError(f"InflowPlane: {nm} = {v} must be a whole number of cells of d0 = {self.d0}")
        self.bed_zl = self._bed_heights(self.bed)

    def _bed_heights(self, bed):
        """The bed's height above the origin at each line position's centre (n_s,)."""
        if bed is None:
            return np.zeros(self.n_s)
        if callable(bed):
            c = self.o + ((np.arange(self.n_s) + 0.5) * self.d0)[:, None] * self.e_s
            z = np.asarray(bed(c[:, 0], c[:, 1]), float).reshape(-1)
        else:
            z = np.asarray(bed, float).reshape(-1)
        if z.shape != (self.n_s,) or not np.all(np.isfinite(z)):
            raise ValueError(f"InflowPlane: bed must give one finite height per line position ({self.n_s}); got "
                             f"{z.shape[0]} values" + ("" if np.all(np.isfinite(z)) else " with NaN"))
        return z - self.o[2]

    @classmethod
    def along_polyline(cls, vertices, height, d0, z=0.0, bed=None):
        """One plane per segment of the polyline ``vertices`` ((x, y), m) at height ``z``: the Level-1 fluid
        lies to the right of the direction of travel (each plane's normal), each segment a whole number of d0
        long. Several wave makers on these planes make one inflow line that turns corners; where two planes
        meet at a convex corner of the fluid region the scene closes the gap behind them with a wall."""
        v = np.asarray(vertices, float)
        if v.ndim != 2 or v.shape[1] != 2 or len(v) < 2:
            raise ValueError("InflowPlane.along_polyline: the line needs at least two (x, y) vertices")
        planes = []
        for a, b in zip(v[:-1], v[1:]):
            seg = b - a
            length = float(np.hypot(*seg))
            if length == 0:
                raise ValueError("InflowPlane.along_polyline: two equal consecutive vertices")
            t = seg / length
            planes.append(cls((float(a[0]), float(a[1]), float(z)), (float(t[1]), float(-t[0]), 0.0), length,
                              height, d0, bed=bed))
        return planes

    @property
    def flat(self) -> bool:
        return not np.any(self.bed_zl)

    def zl_range(self):
        """(lowest, highest) zl of the cell rows over the line: min bed, max bed + height."""
        return float(self.bed_zl.min()), float(self.bed_zl.max()) + self.height

    @property
    def n_rows(self) -> int:
        return self.n_s * self.n_z

    def row_s_z(self):
        """(s, zl) of every row centre, row order r = is * n_z + iz."""
        i_s, i_z = np.meshgrid(np.arange(self.n_s), np.arange(self.n_z), indexing="ij")
        return (i_s.ravel() + 0.5) * self.d0, (i_z.ravel() + 0.5) * self.d0 + self.bed_zl[i_s.ravel()]

    def point(self, xi, s, zl):
        """Global coordinates of local (xi, s, zl) (arrays broadcast)."""
        xi, s, zl = (np.asarray(a, float) for a in (xi, s, zl))
        return self.o + xi[..., None] * self.n_f + s[..., None] * self.e_s + zl[..., None] * self.e_z

    def local(self, x):
        d = np.asarray(x, float) - self.o
        return d @ self.n_f, d @ self.e_s, d @ self.e_z

    def describe(self) -> dict:
        out = {"origin": [float(v) for v in self.o], "normal": [float(v) for v in self.n_f],
               "width": float(self.width), "height": float(self.height), "d0": float(self.d0),
               "n_s": self.n_s, "n_z": self.n_z}
        if not self.flat:
            out["bed_above_origin"] = [float(self.bed_zl.min()), float(self.bed_zl.max())]
        return out

    def same_frame(self, other, tol=None) -> bool:
        """True when ``other`` (a plane or a record's plane attributes) lies on the same plane and line."""
        tol = tol or 1e-6 * max(self.d0, other.d0)
        return (np.allclose(self.o, other.o, atol=tol) and np.allclose(self.n_f, other.n_f, atol=1e-9)
                and math.isclose(self.width, other.width, abs_tol=tol))
