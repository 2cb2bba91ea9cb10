#!/usr/bin/env python
"""Throughput of a case: particle-steps per second, the share of each phase of the step, the PPE's SpMV
bandwidth, the memory per particle and, over several resolutions, how the cost per step grows with N.

    python scripts/bench.py CASE [--d0 0.02 0.01 ...] [--steps 30] [--t-start 0.2] [--threads N]
                                 [--set NAME=VALUE] [--json FILE] [PETSc options]
    python scripts/bench.py swe [--n 1000] [--steps 30] [--threads 1 2]     (Level-0 kernels, tisph.swe.bench)
    python scripts/bench.py stream [--threads 1 2]                          (memory bandwidth, tisph.stream)

Each resolution is built, run untimed to ``--t-start`` (0: two steps, which compile the Taichi kernels),
then timed over ``--steps`` steps (the case's adaptive time step where it has one). The SpMV figure times
PETSc's MatMult on the last PPE matrix and counts the bytes a CSR product must move: 12 per non-zero (value
and column), 4 per row pointer, 16 per row for x and y. Not a test: it reports rates, it never passes or
fails.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)


def _per_thread(module, argv_of, threads):
    """Run ``python -m module`` once per thread count; the last stdout line of each is its JSON result."""
    out = []
    for th in threads:
        r = subprocess.run([sys.executable, "-m", module, *argv_of(th)], capture_output=True, text=True, cwd=ROOT)
        if r.returncode != 0:
            print(f"error: {module} on {th} threads failed: {r.stderr.strip().splitlines()[-1:]}", file=sys.stderr)
            return None
        out.append(json.loads(r.stdout.strip().splitlines()[-1]))
    return out


def swe_main(argv):
    """Level-0: cell updates/s on an n x n wet grid, one process per thread count, and bytes per update."""
    ap = argparse.ArgumentParser(prog="bench.py swe")
    ap.add_argument("--n", type=int, default=1000)
    ap.add_argument("--steps", type=int, default=30)
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--arch", default="cpu")
    args = ap.parse_args(argv)
    print(f"Level-0 SWE, {args.n} x {args.n} wet cells, {args.steps} timed steps")
    print(f"{'threads':>7} {'ms/step':>9} {'cell updates/s':>15} {'per thread':>11} {'B/update':>9} {'GB/s':>7}")
    res = _per_thread("tisph.swe.bench", lambda th: ["--n", str(args.n), "--steps", str(args.steps),
                                                     "--threads", str(th), "--arch", args.arch], args.threads)
    if res is None:
        return 1
    for d in res:
        print(f"{d['threads']:7d} {d['ms_per_step']:9.1f} {d['cell_updates_per_s']:15.3e} "
              f"{d['cell_updates_per_s'] / d['threads']:11.3e} {d['bytes_per_update']:9d} {d['bandwidth_GB_s']:7.2f}",
              flush=True)
    return 0


def stream_main(argv):
    ap = argparse.ArgumentParser(prog="bench.py stream")
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--mb", type=float, default=400.0)
    args = ap.parse_args(argv)
    res = _per_thread("tisph.stream", lambda th: ["--threads", str(th), "--mb", str(args.mb)], args.threads)
    if res is None:
        return 1
    print(f"memory bandwidth (GB/s, best of 10 passes over {res[0]['array_mb']:.0f} MB arrays)")
    print(f"{'threads':>7} {'copy':>7} {'scale':>7} {'add':>7} {'triad':>7}   numpy (1 thread): copy / add")
    for d in res:
        t = d["taichi_GB_s"]
        print(f"{d['threads']:7d} {t['copy']:7.2f} {t['scale']:7.2f} {t['add']:7.2f} {t['triad']:7.2f}   "
              f"{d['numpy_GB_s']['copy']:.2f} / {d['numpy_GB_s']['add']:.2f}", flush=True)
    return 0


def spmv_rate(A, reps=30):
    """(seconds per MatMult, bytes a CSR product moves) for the PETSc matrix A."""
    x, y = A.createVecs()
    x.set(1.0)
    A.mult(x, y)
    t0 = time.perf_counter()
    for _ in range(reps):
        A.mult(x, y)
    sec = (time.perf_counter() - t0) / reps
    n = A.getSize()[0]
    nnz = int(A.getInfo()["nz_used"])
    return sec, 12 * nnz + 4 * (n + 1) + 16 * n


def growth_exponent(ns, ys):
    """Least-squares slope of log y against log N."""
    import numpy as np
    if len(ns) < 2:
        return float("nan")
    return float(np.polyfit(np.log(ns), np.log(ys), 1)[0])


def main():
    if len(sys.argv) > 1 and sys.argv[1] == "swe":
        return swe_main(sys.argv[2:])
    if len(sys.argv) > 1 and sys.argv[1] == "stream":
        return stream_main(sys.argv[2:])
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("case")
    ap.add_argument("--d0", type=float, nargs="+", default=None)
    ap.add_argument("--steps", type=int, default=30)
    ap.add_argument("--t-start", type=float, default=0.0, help="simulated time run untimed before the timing")
    ap.add_argument("--threads", type=int, default=None)
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--json", default=None, help="also write the rows to this file")
    args, petsc_args = ap.parse_known_args()
    from tisph.cli import UsageError, build_params, split_petsc
    from tisph.case import CaseError
    from tisph.registry import load_case
    try:
        if args.steps < 1 or args.t_start < 0:
            raise UsageError("--steps must be at least 1 and --t-start not negative")
        petsc_args = split_petsc(petsc_args)
        cls = load_case(args.case)
        base = build_params(cls, args.set)
        params = [build_params(cls, args.set, d0=d0) for d0 in (args.d0 or [base.d0])]
    except (UsageError, CaseError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    from tisph.ppe import init_petsc
    init_petsc(petsc_args)
    from tisph import backend
    backend.init(threads=args.threads)
    import numpy as np
    from tisph.simulation import Simulation
    threads = args.threads or backend.default_threads()
    print(f"case {cls.name}, {threads} threads, {args.steps} timed steps from t = {args.t_start:g} s")
    print(f"{'d0':>8} {'particles':>10} {'fluid':>8} {'p-steps/s':>11} {'ms/step':>8} {'KSP its':>8} "
          f"{'neighbors':>9} {'predictor':>9} {'assemble':>9} {'solve':>7} {'corrector':>9} {'SpMV GB/s':>9}  B/particle")
    rows = []
    for p in params:
        with tempfile.TemporaryDirectory() as tmp:
            sim = Simulation(cls(p), tmp, quiet=True, threads=threads)
            sch = sim.scheme
            adaptive = sim.cfg.courant_target > 0

            def step():
                if adaptive:
                    sch.set_dt(sch.adaptive_dt())
                sch.step()
            sch.prepare()
            for _ in range(2):
                step()
            while sch.t < args.t_start:
                step()
            for k in sch.timers:
                sch.timers[k] = 0.0
            its0 = len(sch.ksp_iterations)
            t0 = time.perf_counter()
            for _ in range(args.steps):
                step()
            wall = time.perf_counter() - t0
            n = sim.ps.n
            nf = sim.ps.n_fluid()
            tot = sum(sch.timers.values())
            share = {k: 100.0 * v / tot for k, v in sch.timers.items()}
            its = float(np.mean(sch.ksp_iterations[its0:]))
            mem = sim.memory_bytes()
            spmv_s, spmv_b = spmv_rate(sim.solver.matrix())
            row = {"d0": p.d0, "particles": n, "fluid": nf, "particle_steps_per_s": n * args.steps / wall,
                   "ms_per_step": 1e3 * wall / args.steps, "ksp_iterations": its, "share_percent": share,
                   "spmv_GB_s": spmv_b / spmv_s / 1e9, "spmv_ms": 1e3 * spmv_s,
                   "bytes_per_particle": sum(mem.values()) / n,
                   "bytes_per_particle_by_owner": {k: v / n for k, v in mem.items()}, "dt": sch.dt, "t": sch.t}
            rows.append(row)
            print(f"{p.d0:8.4g} {n:10d} {nf:8d} {row['particle_steps_per_s']:11.3e} {row['ms_per_step']:8.1f} "
                  f"{its:8.1f} {share['neighbors']:8.1f}% {share['predictor']:8.1f}% {share['assemble']:8.1f}% "
                  f"{share['solve']:6.1f}% {share['corrector']:8.1f}% {row['spmv_GB_s']:9.2f}  "
                  f"{row['bytes_per_particle']:.0f} (" + ", ".join(f"{k} {v / n:.0f}" for k, v in mem.items()) + ")",
                  flush=True)
    if len(rows) > 1:
        ns = [r["particles"] for r in rows]
        per_step = [r["ms_per_step"] for r in rows]
        per_sim_s = [r["ms_per_step"] / r["dt"] for r in rows]
        print(f"cost per step ~ N^{growth_exponent(ns, per_step):.2f}; per simulated second ~ "
              f"N^{growth_exponent(ns, per_sim_s):.2f} (N = all particles; fluid only: per step ~ "
              f"N_f^{growth_exponent([r['fluid'] for r in rows], per_step):.2f})")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"case": cls.name, "threads": threads, "steps": args.steps, "t_start": args.t_start,
                       "petsc_args": petsc_args, "rows": rows}, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
