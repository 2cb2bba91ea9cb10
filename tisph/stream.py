"""The machine's memory bandwidth, measured as STREAM does (McCalpin): copy, scale, add and triad over arrays
much larger than the caches, the best of several passes, bytes counted as STREAM counts them (two arrays
moved by copy and scale, three by add and triad). ``scripts/bench.py stream`` runs it, one process per thread
count: the Taichi loops on the CPU backend with that many threads, and NumPy on one thread. Not a test: it
reports rates.

    python -m tisph.stream --threads 1 [--mb 400] [--passes 10]
"""
import argparse
import json
import time


def measure(threads=1, mb=400, passes=10):
    import numpy as np
    import taichi as ti

    from . import backend
    backend.init(threads=threads)
    n = int(mb * 1e6 / 8 / 3)
    a = ti.field(ti.f64, shape=n)
    b = ti.field(ti.f64, shape=n)
    c = ti.field(ti.f64, shape=n)
    s = 3.0

    @ti.kernel
    def fill():
        for i in a:
            a[i] = 1.0
            b[i] = 2.0
            c[i] = 0.0

    @ti.kernel
    def copy():
        for i in a:
            c[i] = a[i]

    @ti.kernel
    def scale():
        for i in a:
            b[i] = s * c[i]

    @ti.kernel
    def add():
        for i in a:
            c[i] = a[i] + b[i]

    @ti.kernel
    def triad():
        for i in a:
            a[i] = b[i] + s * c[i]

    fill()
    out = {"threads": threads, "array_mb": 8 * n / 1e6, "taichi_GB_s": {}, "numpy_GB_s": {}}
    for name, k, nbytes in (("copy", copy, 16), ("scale", scale, 16), ("add", add, 24), ("triad", triad, 24)):
        k()
        ti.sync()
        best = float("inf")
        for _ in range(passes):
            t0 = time.perf_counter()
            k()
            ti.sync()
            best = min(best, time.perf_counter() - t0)
        out["taichi_GB_s"][name] = nbytes * n / best / 1e9
    x, y, z = np.ones(n), np.full(n, 2.0), np.zeros(n)
    for name, f, nbytes in (("copy", lambda: np.copyto(z, x), 16), ("scale", lambda: np.multiply(z, s, out=y), 16),
                            ("add", lambda: np.add(x, y, out=z), 24)):
        f()
        best = float("inf")
        for _ in range(passes):
            t0 = time.perf_counter()
            f()
            best = min(best, time.perf_counter() - t0)
        out["numpy_GB_s"][name] = nbytes * n / best / 1e9
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--mb", type=float, default=400.0, help="total size of the three arrays (MB)")
    ap.add_argument("--passes", type=int, default=10)
    a = ap.parse_args(argv)
    print(json.dumps(measure(a.threads, a.mb, a.passes)))


if __name__ == "__main__":
    main()
