"""Probes on the ground, sampled on the host at probe times from the fluid positions.

* ``runup`` (a probe.csv column, m): the highest ground under fluid that touches it (less than 1.5 d0
  above the ground: one particle layer, whose centre sits d0/2 above it, with half a spacing of slack) within
  the horizontal ``radius`` of the point; NaN while no such fluid is there. The run-up is the column's
  maximum over the run.
* ``inundation`` (a map, ``inundation_NAME.npz``): on cells of d0 over the box from ``point`` to ``box_hi``
  (x, y), the largest water depth seen at a probe time (the top of the highest fluid particle in the cell
  plus d0/2, minus the ground at the cell centre; only while fluid touches the ground in the cell) and the
  first time the cell was wet. NaN: never wet.
"""
from __future__ import annotations

import os

import numpy as np

TOUCH = 1.5          # in d0: fluid this close above the ground wets it


class InundationMap:
    def __init__(self, probe, d0):
        self.name = probe.name
        self.d0 = float(d0)
        lo = np.asarray(probe.point, float)[:2]
        hi = np.asarray(probe.box_hi, float)[:2]
        if not np.all(hi > lo):
            raise ValueError(f"probe {probe.name}: an inundation map needs box_hi above point in x and y")
        self.lo = lo
        self.shape = tuple(int(k) for k in np.maximum(np.ceil((hi - lo) / self.d0 - 1e-9), 1))
        self.xc = lo[0] + (np.arange(self.shape[0]) + 0.5) * self.d0
        self.yc = lo[1] + (np.arange(self.shape[1]) + 0.5) * self.d0
        X, Y = np.meshgrid(self.xc, self.yc, indexing="ij")
        self.ground = np.asarray(probe.ground(X.ravel(), Y.ravel()), float).reshape(self.shape)
        self.max_depth = np.full(self.shape, np.nan)
        self.first_wet = np.full(self.shape, np.nan)
        self.ground_fn = probe.ground

    def add(self, t, x):
        if len(x) == 0:
            return
        k = np.floor((x[:, :2] - self.lo) / self.d0).astype(int)
        inb = np.all((k >= 0) & (k < np.array(self.shape)), axis=1)
        x, k = x[inb], k[inb]
        if len(x) == 0:
            return
        flat = k[:, 0] * self.shape[1] + k[:, 1]
        zg = np.asarray(self.ground_fn(x[:, 0], x[:, 1]), float)
        touching = np.zeros(self.shape[0] * self.shape[1], bool)
        touching[flat[x[:, 2] - zg < TOUCH * self.d0]] = True
        top = np.full(self.shape[0] * self.shape[1], -np.inf)
        np.maximum.at(top, flat, x[:, 2])
        depth = (top + 0.5 * self.d0 - self.ground.ravel())
        depth = np.where(touching, np.maximum(depth, 0.0), np.nan).reshape(self.shape)
        self.max_depth = np.fmax(self.max_depth, depth)
        new = np.isnan(self.first_wet) & touching.reshape(self.shape)
        self.first_wet[new] = t

    def arrays(self):
        return {"x": self.xc, "y": self.yc, "ground": self.ground, "max_depth": self.max_depth,
                "first_wet_time": self.first_wet, "cell": self.d0}


class GroundProbes:
    """The run-up columns and inundation maps of a run."""

    def __init__(self, probes, d0):
        self.d0 = float(d0)
        self.runup = [pr for pr in probes if pr.kind == "runup"]
        self.maps = []
        for pr in probes:
            if pr.kind in ("runup", "inundation") and pr.ground is None:
                raise ValueError(f"probe {pr.name}: a {pr.kind} probe needs its ground elevation function")
            if pr.kind == "runup" and not pr.radius > 0:
                raise ValueError(f"probe {pr.name}: a runup probe needs a radius > 0")
            if pr.kind == "inundation":
                if pr.box_hi is None:
                    raise ValueError(f"probe {pr.name}: an inundation map needs box_hi")
                self.maps.append(InundationMap(pr, d0))

    def __bool__(self):
        return bool(self.runup or self.maps)

    def names(self):
        return [pr.name for pr in self.runup]

    def sample(self, t, x):
        """Run-up values (one per runup probe) for fluid positions x; the maps take their share."""
        row = []
        for pr in self.runup:
            near = np.hypot(x[:, 0] - pr.point[0], x[:, 1] - pr.point[1]) <= pr.radius
            zg = np.asarray(pr.ground(x[near, 0], x[near, 1]), float)
            wet = zg[x[near, 2] - zg < TOUCH * self.d0]
            row.append(float(wet.max()) if len(wet) else float("nan"))
        for m in self.maps:
            m.add(t, x)
        return row

    def write(self, out_dir):
        """``inundation_NAME.npz`` for every map; returns {name: arrays}."""
        out = {}
        for m in self.maps:
            a = m.arrays()
            np.savez_compressed(os.path.join(out_dir, f"inundation_{m.name}.npz"), **a)
            out[m.name] = a
        return out
