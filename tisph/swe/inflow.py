"""The inflow-line record: what Level-0 hands to the Level-1 virtual wave maker (thesis 5.2, chapter 4).

File layout (HDF5, one file per line, ``inflow_<name>.h5`` in the run folder)::

    /            attrs: format = "tisph-inflow-line", version = 1, name, d0 (the Level-1 spacing asked for),
                        spacing (actual point spacing <= d0), g, grid_dx, grid_dy, eps_dry, t_unit = "s",
                        length_unit = "m", time_alignment = "M, N averaged over the two leap-frog levels"
    /polyline    (V, 2)  vertices of the line, m
    /points      (P, 2)  sample points along the line, m (vertices included, spacing <= d0)
    /s           (P,)    arc length of each point from the first vertex, m
    /normal      (P, 2)  unit normal of the line at each point (left of the direction of travel)
    /depth       (P,)    still-water depth h (positive down), m
    /t           (T,)    output times, s (grows as the run writes; chunked)
    /eta         (T, P)  surface elevation, m
    /u, /v       (T, P)  depth-averaged velocity (M/D, N/D; 0 where dry), m/s
    /D           (T, P)  total depth eta + h (>= 0), m

Time alignment: eta is known at whole steps t^n and M, N at half steps; at each output time the writer uses
M(t^n) = (M^{n-1/2} + M^{n+1/2}) / 2 (same for N), so eta, u and v refer to the same instant. Values at the
points are bilinear interpolations on the staggered grid: eta and D from cell centres, M from x-faces, N from
y-faces; u = M/D, v = N/D with D > eps_dry (otherwise 0).

Reader API (what the wave maker uses)::

    from tisph.swe.inflow import InflowRecord
    with InflowRecord.open("runs/.../inflow_line.h5") as rec:
        rec.times, rec.points, rec.s, rec.depth, rec.normal    # arrays
        rec.at(t)                 # dict eta, u, v, D at every point, linear in time (clamped to the record)
        rec.sample(t, s)          # the same at arc lengths s (linear along the line)
        rec.normal_velocity(t)    # u . normal at every point
"""
from __future__ import annotations

import numpy as np

FORMAT = "tisph-inflow-line"
VERSION = 1


def parse_polyline(text: str):
    """The vertices of a polyline written "x,y x,y ..." (m), as a list of (x, y)."""
    try:
        v = [tuple(float(c) for c in pt.split(",")) for pt in text.split()]
    except ValueError:
        v = []
    if len(v) < 2 or any(len(pt) != 2 for pt in v):
        raise ValueError(f"an inflow line is written \"x,y x,y ...\" with at least two vertices (got {text!r})")
    return v


def resample_polyline(vertices, d0: float):
    """Points along a polyline spaced at most ``d0`` (each segment split evenly, vertices kept).

    Returns (points (P, 2), s (P,), normal (P, 2))."""
    v = np.asarray(vertices, dtype=np.float64)
    if v.ndim != 2 or v.shape[1] != 2 or len(v) < 2:
        raise ValueError("an inflow line needs at least two (x, y) vertices")
    if not d0 > 0:
        raise ValueError(f"inflow line spacing d0 must be positive (got {d0})")
    pts, s, nrm = [v[0]], [0.0], []
    acc = 0.0
    for a, b in zip(v[:-1], v[1:]):
        seg = b - a
        L = float(np.hypot(*seg))
        if L == 0:
            raise ValueError("an inflow line has two equal consecutive vertices")
        n = max(1, int(np.ceil(L / d0 - 1e-9)))
        t = seg / L
        for k in range(1, n + 1):
            pts.append(a + seg * k / n)
            s.append(acc + L * k / n)
        nrm.append(np.array([-t[1], t[0]]))
        acc += L
    pts = np.array(pts)
    s = np.array(s)
    # normal per point: of the segment the point belongs to (the average at inner vertices)
    seg_of = np.searchsorted(np.cumsum([np.hypot(*(b - a)) for a, b in zip(v[:-1], v[1:])]), s - 1e-12)
    seg_of = np.clip(seg_of, 0, len(nrm) - 1)
    normal = np.array([nrm[k] for k in seg_of])
    return pts, s, normal


def _bilinear_weights(px, py, x0, y0, dx, dy, nx, ny):
    """Indices (P, 4) into a flattened (nx, ny) array and weights (P, 4), clamped to the array."""
    fi = np.clip((px - x0) / dx, 0.0, nx - 1.0)
    fj = np.clip((py - y0) / dy, 0.0, ny - 1.0)
    i0 = np.minimum(np.floor(fi).astype(int), max(nx - 2, 0))
    j0 = np.minimum(np.floor(fj).astype(int), max(ny - 2, 0))
    wx = fi - i0
    wy = fj - j0
    i1 = np.minimum(i0 + 1, nx - 1)
    j1 = np.minimum(j0 + 1, ny - 1)
    idx = np.stack([i0 * ny + j0, i1 * ny + j0, i0 * ny + j1, i1 * ny + j1], axis=1)
    w = np.stack([(1 - wx) * (1 - wy), wx * (1 - wy), (1 - wx) * wy, wx * wy], axis=1)
    return idx, w


class StaggeredSampler:
    """Bilinear sampling of cell-centred and face fields of the SWE grid at fixed points."""

    def __init__(self, points, x0, y0, dx, dy, nx, ny, eps_dry=1e-5):
        p = np.asarray(points, dtype=np.float64)
        self.eps = eps_dry
        self.c = _bilinear_weights(p[:, 0], p[:, 1], x0, y0, dx, dy, nx, ny)
        self.mx = _bilinear_weights(p[:, 0], p[:, 1], x0 - 0.5 * dx, y0, dx, dy, nx + 1, ny)
        self.ny_ = _bilinear_weights(p[:, 0], p[:, 1], x0, y0 - 0.5 * dy, dx, dy, nx, ny + 1)

    @staticmethod
    def _apply(iw, a):
        idx, w = iw
        return np.sum(a.ravel()[idx] * w, axis=1)

    def cells(self, a):
        return self._apply(self.c, a)

    def sample(self, eta, D, M, N):
        """eta, D, u, v at the points (M, N already time-aligned with eta)."""
        e = self.cells(eta)
        d = self.cells(D)
        m = self._apply(self.mx, M)
        n = self._apply(self.ny_, N)
        wet = d > self.eps
        u = np.where(wet, m / np.where(wet, d, 1.0), 0.0)
        v = np.where(wet, n / np.where(wet, d, 1.0), 0.0)
        return e, d, u, v


class InflowLineWriter:
    """Writes one inflow-line record (layout in the module docstring)."""

    def __init__(self, path, name, vertices, d0, grid, depth, g=9.81, eps_dry=1e-5):
        import h5py
        x0, y0, dx, dy, nx, ny = grid
        self.points, self.s, self.normal = resample_polyline(vertices, d0)
        lo_x, hi_x = x0 - 0.5 * dx, x0 + (nx - 0.5) * dx
        lo_y, hi_y = y0 - 0.5 * dy, y0 + (ny - 0.5) * dy
        p = self.points
        if p[:, 0].min() < lo_x or p[:, 0].max() > hi_x or p[:, 1].min() < lo_y or p[:, 1].max() > hi_y:
            raise ValueError(f"inflow line {name!r} leaves the grid (x {lo_x:g}..{hi_x:g}, y {lo_y:g}..{hi_y:g})")
        self.sampler = StaggeredSampler(p, x0, y0, dx, dy, nx, ny, eps_dry)
        self.path = path
        P = len(p)
        self.f = h5py.File(path, "w")
        f = self.f
        spacing = float(np.max(np.diff(self.s))) if P > 1 else 0.0
        f.attrs.update(dict(format=FORMAT, version=VERSION, name=name, d0=float(d0), spacing=spacing, g=float(g),
                            grid_dx=float(dx), grid_dy=float(dy), eps_dry=float(eps_dry), t_unit="s",
                            length_unit="m",
                            time_alignment="M, N averaged over the two leap-frog levels"))
        f["polyline"] = np.asarray(vertices, dtype=np.float64)
        f["points"] = p
        f["s"] = self.s
        f["normal"] = self.normal
        f["depth"] = self.sampler.cells(np.asarray(depth, dtype=np.float64))
        f.create_dataset("t", shape=(0,), maxshape=(None,), dtype="f8", chunks=(256,))
        for k in ("eta", "u", "v", "D"):
            f.create_dataset(k, shape=(0, P), maxshape=(None, P), dtype="f8", chunks=(16, P))
        self.n = 0

    def write(self, t, eta, D, M_avg, N_avg):
        e, d, u, v = self.sampler.sample(eta, D, M_avg, N_avg)
        f = self.f
        k = self.n
        f["t"].resize((k + 1,))
        f["t"][k] = t
        for name, a in (("eta", e), ("u", u), ("v", v), ("D", d)):
            f[name].resize((k + 1, len(a)))
            f[name][k] = a
        self.n += 1

    def close(self):
        if self.f is not None:
            self.f.close()
            self.f = None


class InflowRecord:
    """Reader of an inflow-line record (see the module docstring)."""

    def __init__(self, path):
        import h5py
        self.path = path
        self.f = h5py.File(path, "r")
        if self.f.attrs.get("format") != FORMAT:
            self.f.close()
            raise ValueError(f"{path}: not a tisph inflow-line record")
        f = self.f
        self.attrs = dict(f.attrs)
        self.times = f["t"][:]
        self.points = f["points"][:]
        self.s = f["s"][:]
        self.normal = f["normal"][:]
        self.depth = f["depth"][:]
        self.polyline = f["polyline"][:]
        self._data = {k: f[k][:] for k in ("eta", "u", "v", "D")}

    @classmethod
    def open(cls, path):
        return cls(path)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def close(self):
        if self.f is not None:
            self.f.close()
            self.f = None

    def series(self, name):
        """The whole (T, P) array of eta, u, v or D."""
        return self._data[name]

    def at(self, t: float) -> dict:
        """eta, u, v, D at every point at time t (linear between outputs, clamped to the recorded span)."""
        T = self.times
        if len(T) == 0:
            raise ValueError(f"{self.path}: the record has no times")
        if len(T) == 1 or t <= T[0]:
            return {k: v[0].copy() for k, v in self._data.items()}
        if t >= T[-1]:
            return {k: v[-1].copy() for k, v in self._data.items()}
        k = int(np.searchsorted(T, t) - 1)
        w = (t - T[k]) / (T[k + 1] - T[k])
        return {n: (1 - w) * v[k] + w * v[k + 1] for n, v in self._data.items()}

    def sample(self, t: float, s) -> dict:
        """The same values at arc lengths ``s`` (linear along the line, clamped to its ends)."""
        a = self.at(t)
        s = np.asarray(s, dtype=np.float64)
        return {n: np.interp(s, self.s, v) for n, v in a.items()}

    def normal_velocity(self, t: float) -> np.ndarray:
        a = self.at(t)
        return a["u"] * self.normal[:, 0] + a["v"] * self.normal[:, 1]
