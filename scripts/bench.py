#!/usr/bin/env python
"""Throughput of a case: particle-steps per second and the share of each phase of the step.

    python scripts/bench.py hydrostatic [--d0 0.02 0.01 ...] [--steps 50] [--threads N] [--set NAME=VALUE]
                                        [PETSc options]
    python scripts/bench.py swe [--n 1000] [--steps 30] [--threads 1 2]     (Level-0 kernels, tisph.swe.bench)

Each resolution is built, stepped twice to compile the Taichi kernels, then timed over ``--steps``
steps. Not a test: it reports rates, it never passes or fails.
"""
import argparse
import os
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def swe_main(argv):
    """Level-0: cell updates/s on an n x n wet grid, one process per thread count, and bytes per update."""
    import json
    import subprocess
    ap = argparse.ArgumentParser(prog="bench.py swe")
    ap.add_argument("--n", type=int, default=1000)
    ap.add_argument("--steps", type=int, default=30)
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--arch", default="cpu")
    args = ap.parse_args(argv)
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    print(f"Level-0 SWE, {args.n} x {args.n} wet cells, {args.steps} timed steps")
    print(f"{'threads':>7} {'ms/step':>9} {'cell updates/s':>15} {'B/update':>9} {'GB/s':>7}")
    for th in args.threads:
        r = subprocess.run([sys.executable, "-m", "tisph.swe.bench", "--n", str(args.n), "--steps", str(args.steps),
                            "--threads", str(th), "--arch", args.arch], capture_output=True, text=True, cwd=root)
        if r.returncode != 0:
            print(f"error: the benchmark on {th} threads failed: {r.stderr.strip().splitlines()[-1:]}",
                  file=sys.stderr)
            return 1
        d = json.loads(r.stdout.strip().splitlines()[-1])
        print(f"{d['threads']:7d} {d['ms_per_step']:9.1f} {d['cell_updates_per_s']:15.3e} {d['bytes_per_update']:9d} "
              f"{d['bandwidth_GB_s']:7.2f}", flush=True)
    return 0


def main():
    if len(sys.argv) > 1 and sys.argv[1] == "swe":
        return swe_main(sys.argv[2:])
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("case")
    ap.add_argument("--d0", type=float, nargs="+", default=None)
    ap.add_argument("--steps", type=int, default=50)
    ap.add_argument("--threads", type=int, default=None)
    ap.add_argument("--set", action="append", default=[])
    args, petsc_args = ap.parse_known_args()
    from tisph.cli import UsageError, build_params, split_petsc
    from tisph.case import CaseError
    from tisph.registry import load_case
    try:
        petsc_args = split_petsc(petsc_args)
        cls = load_case(args.case)
        base = build_params(cls, args.set)
    except (UsageError, CaseError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    from tisph.ppe import init_petsc
    init_petsc(petsc_args)
    from tisph import backend
    backend.init(threads=args.threads)
    import numpy as np
    from tisph.simulation import Simulation
    d0s = args.d0 or [base.d0]
    threads = args.threads or backend.default_threads()
    print(f"case {cls.name}, {threads} threads, {args.steps} timed steps")
    print(f"{'d0':>8} {'particles':>10} {'fluid':>8} {'p-steps/s':>11} {'ms/step':>8} {'KSP its':>8} "
          f"{'neighbors':>9} {'predictor':>9} {'assemble':>9} {'solve':>7} {'corrector':>9}  B/particle")
    for d0 in d0s:
        try:
            p = build_params(cls, args.set, d0=d0)
        except UsageError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
        with tempfile.TemporaryDirectory() as tmp:
            sim = Simulation(cls(p), tmp, quiet=True, threads=threads)
            sch = sim.scheme
            sch.prepare()
            for _ in range(2):
                sch.step()
            for k in sch.timers:
                sch.timers[k] = 0.0
            its0 = len(sch.ksp_iterations)
            t0 = time.perf_counter()
            for _ in range(args.steps):
                sch.step()
            wall = time.perf_counter() - t0
            n = sim.ps.n
            nf = sim.ps.n_fluid()
            tot = sum(sch.timers.values())
            share = {k: 100.0 * v / tot for k, v in sch.timers.items()}
            its = np.mean(sch.ksp_iterations[its0:])
            mem = sim._memory_per_particle(n)
            print(f"{d0:8.4g} {n:10d} {nf:8d} {n * args.steps / wall:11.3e} {1e3 * wall / args.steps:8.1f} "
                  f"{its:8.1f} {share['neighbors']:8.1f}% {share['predictor']:8.1f}% {share['assemble']:8.1f}% "
                  f"{share['solve']:6.1f}% {share['corrector']:8.1f}%  {mem:.0f}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
