"""Level-0 records the virtual wave maker reads, and the recorder that writes the 3D one.

Two sources, one interface (:class:`Level0Source`): ``velocity(t, s, zl, xi)`` (m/s, (P, 3)), ``level(t, s, xi)``
(the local water level zl of the surface above the plane origin, m), and for version 1 ``pressure(t, xi, s,
zl)`` (Pa). Both are linear in time between records (clamped to the recorded span) and bilinear/trilinear
in space on the record's own grid, so a record made at one resolution drives a wave maker at another
(zooming).

* :class:`ISPHRecord` reads ``vwm_record_<name>.h5``, written during a 3D ISPH reference run by a
  ``vwm_recorder`` probe (:class:`VWMRecorder`)::

      /      attrs: format = "tisph-vwm-record", version = 2, origin, normal, width, height, d0 (the
                    reference run's spacing = the record's cell size), n_layers, rho0, g, u_xi (the
                    columns of u and level, m ahead of the plane: -d0/2 and +d0/2)
      /t      (T,)                    record times, s
      /u      (T, n_c, n_s, n_z, 3)   Shepard fluid velocity (3.2) at xi = u_xi[c], the cell centres (s, zl)
      /level  (T, n_c, n_s)           water level zl at xi = u_xi[c] (fluid fraction 1/2 crossing, as a gauge)
      /p      (T, n_s, n_z, n_x) pressure at the cell centres xi = (k + 1/2) d0, k = -3 .. n_layers - 1
                                 (the three wave-maker columns and the transition layers; version 1 only;
                                 0 where the fluid fraction is below 1/2)

  Version 1 records (u and level at xi = -d0/2 only, without the column axis) are read as one column.
  ``velocity`` and ``level`` take the distance ``xi`` ahead of the plane at which the wave maker wants them
  (linear between the columns, clamped): a wave maker asks at its first fluid layer, xi = +d0/2 of its own
  spacing, because that is where its cells' velocity reaches the fluid. Sampling at the cell centres
  instead (xi = -d0/2, the only column of a version-1 record) put the coupled wave about one d0 ahead of
  the reference: measured, `vwm_coupling` at d0 = 0.2 led its reference by 0.065-0.095 s at t < 2.2 s
  (0.025-0.045 s at d0 = 0.1). A version-1 wave maker still reads at -d0/2 (WaveMakerSpec.level0_xi).

* :class:`SWELineSource` adapts the shallow-water inflow-line record (:mod:`tisph.swe.inflow`):
  depth-uniform velocity (u, v, 0), level = still-water level + eta, and the hydrostatic pressure
  rho0 g (level - zl) (the shallow-water assumption) for version 1.
"""
from __future__ import annotations

import numpy as np

from .plane import InflowPlane

FORMAT = "tisph-vwm-record"
VERSION = 2


def _lin(x, n, dx, offset=0.5):
    """Indices and weights of linear interpolation on centres (k + offset) dx, k = 0..n-1, clamped."""
    q = np.clip(np.asarray(x, float) / dx - offset, 0.0, max(n - 1, 0))
    i0 = np.minimum(np.floor(q).astype(int), max(n - 2, 0))
    w = q - i0 if n > 1 else np.zeros_like(q)
    i1 = np.minimum(i0 + 1, n - 1)
    return i0, i1, w


def _time_weights(times, t):
    T = times
    if len(T) == 1 or t <= T[0]:
        return 0, 0, 0.0
    if t >= T[-1]:
        return len(T) - 1, len(T) - 1, 0.0
    k = int(np.searchsorted(T, t) - 1)
    return k, k + 1, float((t - T[k]) / (T[k + 1] - T[k]))


class Level0Source:
    """Interface of a Level-0 record (see the module docstring)."""
    has_pressure = False
    times = np.zeros(1)
    d0 = 0.0

    def velocity(self, t, s, zl, xi=None):
        raise NotImplementedError

    def level(self, t, s, xi=None):
        raise NotImplementedError

    def pressure(self, t, xi, s, zl):
        raise NotImplementedError("this Level-0 record has no pressure (version 1 needs one)")

    def describe(self) -> dict:
        return {}


class UniformSource(Level0Source):
    """A steady Level-0 state: velocity ``u`` (3-vector, or a function of t) everywhere on the plane, water
    level ``level`` (local zl above the plane origin, or a function of t), hydrostatic pressure."""

    def __init__(self, u=(0.0, 0.0, 0.0), level=1.0, rho0=1000.0, g=9.81):
        self.u, self.lev, self.rho0, self.g = u, level, float(rho0), float(g)
        self.has_pressure = True
        self.times = np.zeros(1)

    def _u(self, t):
        return np.asarray(self.u(t) if callable(self.u) else self.u, float)

    def _l(self, t):
        return float(self.lev(t) if callable(self.lev) else self.lev)

    def velocity(self, t, s, zl, xi=None):
        return np.tile(self._u(t), (len(np.atleast_1d(s)), 1))

    def level(self, t, s, xi=None):
        return np.full(len(np.atleast_1d(s)), self._l(t))

    def pressure(self, t, xi, s, zl):
        return self.rho0 * self.g * np.maximum(self._l(t) - np.asarray(zl, float), 0.0)

    def describe(self):
        return {"kind": "uniform", "u": None if callable(self.u) else [float(v) for v in self.u],
                "level": None if callable(self.lev) else float(self.lev)}


class ISPHRecord(Level0Source):
    def __init__(self, path, plane: InflowPlane | None = None):
        import h5py
        self.path = str(path)
        with h5py.File(self.path, "r") as f:
            if f.attrs.get("format") != FORMAT:
                raise ValueError(f"{path}: not a tisph wave-maker record (format {f.attrs.get('format')!r})")
            a = dict(f.attrs)
            self.times = f["t"][:]
            self.u = f["u"][:]
            self.lev = f["level"][:]
            self.p = f["p"][:] if "p" in f else None
            d0 = float(a["d0"])
            if int(a.get("version", 1)) < 2:            # one column at the front-cell centres
                self.u, self.lev = self.u[:, None], self.lev[:, None]
                self.u_xi = np.array([-0.5 * d0])
            else:
                self.u_xi = np.asarray(a["u_xi"], float)
        if self.p is not None and len(self.times) > 1 and not np.any(self.p[0]):
            # a sample taken before the reference's first pressure solve (older records): drop it
            self.times, self.u, self.lev, self.p = self.times[1:], self.u[1:], self.lev[1:], self.p[1:]
        if len(self.times) == 0:
            raise ValueError(f"{path}: the record holds no times (did the reference run take a step?)")
        self.plane = InflowPlane(tuple(a["origin"]), tuple(a["normal"]), float(a["width"]), float(a["height"]),
                                 float(a["d0"]))
        self.d0 = float(a["d0"])
        self.n_layers = int(a["n_layers"])
        self.has_pressure = self.p is not None
        if plane is not None and not plane.same_frame(self.plane):
            raise ValueError(f"{path}: the record's plane {self.plane.describe()} is not the wave maker's plane "
                             f"{plane.describe()} (origin, normal and width must agree)")
        self.height = float(a["height"])

    def _sz(self, s, zl):
        ns, nz = self.u.shape[2], self.u.shape[3]
        return _lin(s, ns, self.d0), _lin(zl, nz, self.d0)

    def _columns(self, xi):
        """Column weights for the distance xi ahead of the plane (None: the first column)."""
        c = self.u_xi
        if xi is None or len(c) == 1:
            return ((0, 1.0),)
        x = float(np.clip(xi, c[0], c[-1]))
        j = int(min(np.searchsorted(c, x, side="right") - 1, len(c) - 2))
        w = (x - c[j]) / (c[j + 1] - c[j])
        return ((j, 1.0 - w), (j + 1, w))

    def velocity(self, t, s, zl, xi=None):
        (a0, a1, wa), (b0, b1, wb) = self._sz(s, zl)
        k0, k1, wt = _time_weights(self.times, t)
        out = 0.0
        for k, wk in ((k0, 1 - wt), (k1, wt)):
            for c, wc in self._columns(xi):
                u = self.u[k, c]
                val = ((1 - wa)[:, None] * ((1 - wb)[:, None] * u[a0, b0] + wb[:, None] * u[a0, b1])
                       + wa[:, None] * ((1 - wb)[:, None] * u[a1, b0] + wb[:, None] * u[a1, b1]))
                out = out + wk * wc * val
        return out

    def level(self, t, s, xi=None):
        a0, a1, wa = _lin(s, self.lev.shape[2], self.d0)
        k0, k1, wt = _time_weights(self.times, t)
        out = 0.0
        for c, wc in self._columns(xi):
            lv = (1 - wt) * self.lev[k0, c] + wt * self.lev[k1, c]
            out = out + wc * ((1 - wa) * lv[a0] + wa * lv[a1])
        return out

    def pressure(self, t, xi, s, zl):
        if self.p is None:
            raise ValueError(f"{self.path}: the record has no pressure; record with the recorder's "
                             f"pressure on (version 1 needs it)")
        nx = self.p.shape[3]
        (a0, a1, wa), (b0, b1, wb) = self._sz(s, zl)
        # centres xi = (k - 3 + 1/2) d0, k = 0 .. nx - 1
        c0, c1, wc = _lin(np.asarray(xi, float) + 3 * self.d0, nx, self.d0)
        k0, k1, wt = _time_weights(self.times, t)
        out = 0.0
        for k, wk in ((k0, 1 - wt), (k1, wt)):
            p = self.p[k]
            val = 0.0
            for ia, wia in ((a0, 1 - wa), (a1, wa)):
                for ib, wib in ((b0, 1 - wb), (b1, wb)):
                    val = val + wia * wib * ((1 - wc) * p[ia, ib, c0] + wc * p[ia, ib, c1])
            out = out + wk * val
        return out

    def pressure_extent(self) -> float:
        """How far ahead of the plane (m) the record has pressure."""
        return self.n_layers * self.d0

    def describe(self):
        return {"kind": "isph_record", "path": self.path, "d0": self.d0, "n_times": int(len(self.times)),
                "t_range": [float(self.times[0]), float(self.times[-1])], "pressure": bool(self.has_pressure),
                "u_xi": [float(v) for v in self.u_xi]}


class SWELineSource(Level0Source):
    """A shallow-water inflow-line record as a wave-maker source.

    ``z_still``: the Level-1 height of the Level-0 still-water level (eta = 0); ``xy_shift``: Level-1 x, y =
    Level-0 x, y + shift; ``t_start``: the Level-0 time at the Level-1 run's t = 0 (a Level-1 zone starts
    shortly before the wave reaches it). The record's line (a straight line or a polyline) must run along the
    plane's line, from its origin along e_s for its width (to d0/1000): a polyline drives one wave maker
    per segment (:meth:`tisph.vwm.InflowPlane.along_polyline`)."""

    def __init__(self, path, plane: InflowPlane, z_still: float, xy_shift=(0.0, 0.0), rho0=1000.0, g=9.81,
                 t_start: float = 0.0):
        from ..swe.inflow import InflowRecord
        self.path = str(path)
        self.rec = InflowRecord(self.path)
        self.plane = plane
        self.times = self.rec.times
        if len(self.times) == 0:
            raise ValueError(f"{path}: the inflow-line record holds no times")
        self.d0 = float(self.rec.attrs.get("spacing", plane.d0))
        self.z_still = float(z_still)
        self.rho0, self.g = float(rho0), float(g)
        self.t_start = float(t_start)
        if not self.times[0] - 1e-9 <= self.t_start <= self.times[-1]:
            raise ValueError(f"{path}: t_start = {self.t_start:g} s lies outside the record's "
                             f"{self.times[0]:g}..{self.times[-1]:g} s")
        self.has_pressure = True
        pts = self.rec.points + np.asarray(xy_shift, float)[None, :]
        tol = 1e-3 * plane.d0
        # the record's line may be a polyline: this wave maker reads the points on its own straight segment
        along = (pts - plane.o[:2]) @ plane.e_s[:2]
        off = np.abs((pts - plane.o[:2]) @ plane.n_f[:2])
        on = np.flatnonzero((off <= tol) & (along >= -tol) & (along <= plane.width + tol))
        if len(on) < 2 or along[on].min() > tol or along[on].max() < plane.width - tol:
            raise ValueError(f"{path}: the inflow line does not run along the wave maker's line (from "
                             f"{plane.o[:2].tolist()}, {plane.width:g} m along {plane.e_s[:2].tolist()})")
        on = np.arange(on.min(), on.max() + 1)
        if np.any(np.diff(along[on]) <= 0):
            raise ValueError(f"{path}: the inflow line runs against the wave maker's line direction "
                             f"{plane.e_s[:2].tolist()} (the Level-1 fluid lies to the right of the line)")
        self.cols = on
        self.s = along[on]
        self._eta = self.rec.series("eta")[:, on]
        self._u = self.rec.series("u")[:, on]
        self._v = self.rec.series("v")[:, on]

    def _at(self, arr, t, s):
        k0, k1, wt = _time_weights(self.times, t + self.t_start)
        row = (1 - wt) * arr[k0] + wt * arr[k1]
        return np.interp(np.asarray(s, float), self.s, row)

    def velocity(self, t, s, zl, xi=None):
        # depth-uniform, on the line itself: xi (a fraction of a Level-1 spacing) is far below the
        # shallow-water grid's resolution and is not used
        s = np.asarray(s, float)
        out = np.zeros((len(s), 3))
        out[:, 0] = self._at(self._u, t, s)
        out[:, 1] = self._at(self._v, t, s)
        return out

    def level(self, t, s, xi=None):
        return self.z_still + self._at(self._eta, t, s) - self.plane.o[2]

    def pressure(self, t, xi, s, zl):
        return self.rho0 * self.g * np.maximum(self.level(t, s) - np.asarray(zl, float), 0.0)

    def describe(self):
        return {"kind": "swe_line", "path": self.path, "n_times": int(len(self.times)),
                "t_range": [float(self.times[0]), float(self.times[-1])], "z_still": self.z_still,
                "t_start": self.t_start}


class VWMRecorder:
    """Writes an :class:`ISPHRecord` during a reference run (a ``vwm_recorder`` probe).

    At every probe time: the Shepard fluid velocity at the cell centres (s, zl) and the water level per line
    position (fluid fraction 1/2 crossing, sampled every d0/4 in z), both at xi = -d0/2 (the front cells)
    and +d0/2 (the first fluid layer), and, with ``n_layers`` > 0,
    the SPH pressure at the centres of the three wave-maker columns and ``n_layers`` transition layers."""

    def __init__(self, path, plane: InflowPlane, sampler_factory, n_layers: int, rho0: float, g: float):
        import h5py
        if not plane.flat:
            raise ValueError("a vwm_recorder records on a plane with a flat bed (its level and pressure columns "
                             "start at the origin's height); give its plane no bed")
        self.plane = plane
        d0 = plane.d0
        s, zl = plane.row_s_z()
        self.n_layers = int(n_layers)
        self.u_xi = np.array([-0.5 * d0, 0.5 * d0])
        nc = len(self.u_xi)
        pts_u = np.concatenate([plane.point(np.full_like(s, x), s, zl) for x in self.u_xi])
        nzq = int(np.ceil(plane.height / (0.25 * d0))) + 1
        self.zq = np.linspace(0.0, plane.height, nzq)
        ss = (np.arange(plane.n_s) + 0.5) * d0
        S, Z = np.meshgrid(ss, self.zq, indexing="ij")
        pts_l = np.concatenate([plane.point(np.full(S.size, x), S.ravel(), Z.ravel()) for x in self.u_xi])
        parts = [pts_u, pts_l]
        if self.n_layers > 0:
            nx = self.n_layers + 3
            xi = (np.arange(nx) - 3 + 0.5) * d0
            I_s, I_z, I_x = np.meshgrid(np.arange(plane.n_s), np.arange(plane.n_z), np.arange(nx), indexing="ij")
            pts_p = plane.point(xi[I_x.ravel()], (I_s.ravel() + 0.5) * d0, (I_z.ravel() + 0.5) * d0)
            parts.append(pts_p)
        self.nu, self.nl = len(pts_u), len(pts_l)
        self.sampler = sampler_factory(np.concatenate(parts))
        self.f = h5py.File(path, "w")
        f = self.f
        f.attrs.update({"format": FORMAT, "version": VERSION, "origin": plane.o, "normal": plane.n_f,
                        "width": plane.width, "height": plane.height, "d0": d0, "n_layers": self.n_layers,
                        "rho0": rho0, "g": g, "length_unit": "m", "t_unit": "s", "u_xi": self.u_xi})
        ns, nz = plane.n_s, plane.n_z
        f.create_dataset("t", shape=(0,), maxshape=(None,), dtype="f8", chunks=(256,))
        f.create_dataset("u", shape=(0, nc, ns, nz, 3), maxshape=(None, nc, ns, nz, 3), dtype="f4",
                         chunks=(8, nc, ns, nz, 3))
        f.create_dataset("level", shape=(0, nc, ns), maxshape=(None, nc, ns), dtype="f8", chunks=(64, nc, ns))
        if self.n_layers > 0:
            nx = self.n_layers + 3
            f.create_dataset("p", shape=(0, ns, nz, nx), maxshape=(None, ns, nz, nx), dtype="f4",
                             chunks=(4, ns, nz, nx))

    def record(self, t, solved=True):
        """Append the state at time t; a state before the first pressure solve (t = 0) is skipped (the
        reader holds the first record before it)."""
        from ..sph.density import surface_height
        if not solved:
            return
        p, vel, phi = self.sampler()
        pl = self.plane
        ns, nz = pl.n_s, pl.n_z
        nc = len(self.u_xi)
        u = vel[: self.nu].reshape(nc, ns, nz, 3)
        ph = phi[self.nu: self.nu + self.nl].reshape(nc, ns, len(self.zq))
        lev = np.array([[surface_height(self.zq, ph[c, i]) for i in range(ns)] for c in range(nc)])
        f = self.f
        k = f["t"].shape[0]
        for name in ("t", "u", "level") + (("p",) if self.n_layers > 0 else ()):
            f[name].resize(k + 1, axis=0)
        f["t"][k] = t
        f["u"][k] = u
        f["level"][k] = lev
        if self.n_layers > 0:
            # a point in air (fluid fraction < 1/2) gets p = 0: the Shepard value there is the mean of the
            # water below it, too high for a point above the free surface
            pp = np.where(phi[self.nu + self.nl:] >= 0.5, p[self.nu + self.nl:], 0.0)
            f["p"][k] = pp.reshape(ns, nz, self.n_layers + 3)

    def close(self):
        if self.f is not None:
            self.f.close()
            self.f = None
