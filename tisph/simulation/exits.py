"""Where fluid leaves the scene: the exit record behind ``exits.csv`` and the lost-particle count.

A scene may name its fluid region (``Scene.fluid_region``: positions -> inside). At every probe sample the
tracker records where and when each fluid particle leaves it (a particle that comes back and leaves again is
recorded again), so that a case can tell spray over an open rim from fluid pushed through a wall by the
last exit of each lost particle.
"""
from __future__ import annotations

import os

import numpy as np

from ..kinds import FLUID, OUT


class ExitTracker:
    def __init__(self, ps, region):
        self.ps, self.region = ps, region
        self.exits = {}            # pid -> (t, x, v) where a fluid particle last left the region
        self._outside = set()      # pids outside the region at the last check

    def track(self, t, fl=None, x=None):
        """Check the fluid particles against the region at time t (fluid mask and positions of the live
        particles, unless the probe sample has them)."""
        if self.region is None:
            return
        n = self.ps.n
        if fl is None:
            fl = self.ps.kind.to_numpy()[:n] == FLUID
            x = self.ps.x.to_numpy()[:n][fl]
        out = ~self.region(np.nan_to_num(x, nan=1e30))
        if not out.any():
            self._outside = set()
            return
        pid = self.ps.pid.to_numpy()[:n][fl][out]
        new = np.array([int(q) not in self._outside for q in pid], dtype=bool)
        if new.any():
            v = self.ps.v.to_numpy()[:n][fl][out][new]
            for q, xq, vq in zip(pid[new], x[out][new], v):
                self.exits[int(q)] = (float(t), xq.copy(), vq.copy())
        self._outside = set(int(q) for q in pid)

    def rows(self, cols, n):
        """One row per fluid particle that ever left the region: where and when it last did, and whether it
        is lost at the end (outside the region, or removed from the domain box)."""
        if self.region is None:
            return []
        fl = cols["kind"][:n] == FLUID
        xin = np.nan_to_num(cols["x"][:n][fl], nan=1e30)
        back = set(int(q) for q in cols["pid"][:n][fl][self.region(xin)])
        return [{"pid": q, "t": t, "x": xq, "v": vq, "lost": q not in back}
                for q, (t, xq, vq) in sorted(self.exits.items(), key=lambda kv: kv[1][0])]

    def write(self, out_dir, rows):
        """exits.csv (only for a scene with a fluid region)."""
        if self.region is None:
            return
        with open(os.path.join(out_dir, "exits.csv"), "w") as fh:
            fh.write("pid,t,x,y,z,vx,vy,vz,lost\n")
            for r in rows:
                xq, vq = r["x"], r["v"]
                fh.write(f"{r['pid']},{r['t']:.6g},{xq[0]:.6g},{xq[1]:.6g},{xq[2]:.6g},"
                         f"{vq[0]:.6g},{vq[1]:.6g},{vq[2]:.6g},{int(r['lost'])}\n")

    def n_lost(self, cols, n):
        """Particles marked OUT (removed from the domain box) plus fluid that is non-finite or outside the
        region at the end."""
        kind = cols["kind"][:n]
        x = cols["x"][:n][kind == FLUID]
        bad = ~np.all(np.isfinite(x), axis=1)
        if self.region is not None:
            bad |= ~self.region(np.nan_to_num(x, nan=1e30))
        return int((kind == OUT).sum()) + int(bad.sum())
