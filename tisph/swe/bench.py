"""Throughput of the Level-0 kernels: cell updates per second on an n x n wet grid (``scripts/bench.py swe``).

Run one thread count per process (Taichi's thread count is fixed at init):
``python -m tisph.swe.bench --n 1000 --steps 30 --threads 1``. Prints one JSON line. Not a test: it reports
rates, it never passes or fails.

Bytes moved per cell update (``BYTES_PER_UPDATE``) count the compulsory float64 traffic of one step, each
field read or written once per kernel and cell (neighbour values assumed to come from cache): the activity
sweep reads D, M, N (3 x 8 B); continuity reads eta, h, M, N, eta_max, D_max, t_arr and writes eta, D, eta_max,
D_max (11 x 8 B); the face sweeps read M, N and write D_f, M / D_f, N / D_f, then read them and write the two
cross velocities (12 x 8 B); the flux loops read M, N, eta, h, D, n^2 and the three face fields of their
direction and write Mn, Nn (20 x 8 B); commit reads M, Mn and writes Mp, M for both directions (8 x 8 B):
54 x 8 = 432 B.
"""
import argparse
import json
import math
import time

BYTES_PER_UPDATE = 54 * 8


def bench(n=1000, steps=30, threads=None, arch="cpu"):
    import numpy as np
    import taichi as ti

    from .. import backend
    backend.init(arch=arch, threads=threads)
    from .model import SWEModel
    from .simulation import cfl_dt
    dx = 10.0
    x = dx * np.arange(n)
    X, Y = np.meshgrid(x, x, indexing="ij")
    depth = np.full((n, n), 50.0)
    eta = 0.5 * np.exp(-((X - x.mean()) ** 2 + (Y - x.mean()) ** 2) / (50 * dx) ** 2)
    m = SWEModel(n, n, dx, dx, bc={"left": "open", "right": "open", "bottom": "open", "top": "open"})
    m.set_state(depth, eta, manning=0.025)
    dt = cfl_dt(dx, dx, 51.0)
    for k in range(3):                       # compile
        m.step(dt, k * dt)
    ti.sync()
    t0 = time.perf_counter()
    for k in range(steps):
        m.step(dt, (k + 3) * dt)
    ti.sync()
    wall = time.perf_counter() - t0
    rate = n * n * steps / wall
    c, umax, nan = m.diagnostics()
    return {"n": n, "cells": n * n, "steps": steps, "threads": threads or backend.default_threads(), "arch": arch,
            "wall_s": wall, "ms_per_step": 1e3 * wall / steps, "cell_updates_per_s": rate,
            "bytes_per_update": BYTES_PER_UPDATE, "bandwidth_GB_s": rate * BYTES_PER_UPDATE / 1e9,
            "finite": not nan and math.isfinite(c)}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1000)
    ap.add_argument("--steps", type=int, default=30)
    ap.add_argument("--threads", type=int, default=None)
    ap.add_argument("--arch", default="cpu")
    a = ap.parse_args(argv)
    print(json.dumps(bench(a.n, a.steps, a.threads, a.arch)))


if __name__ == "__main__":
    main()
