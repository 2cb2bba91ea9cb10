"""Command line of scripts/run.py (DESIGN "Command-line contract").

    python scripts/run.py --list
    python scripts/run.py CASE [--d0 M] [--dt S] [--t-end S] [--out DIR] [--set NAME=VALUE ...]
                               [--threads N] [--arch cpu|cuda] [--output-every S] [--quiet] [PETSc options ...]

Our flags are parsed with parse_known_args; every remaining ``-option [value]`` goes to
``petsc4py.init()`` before PETSc is imported, so the command line wins over code defaults. A user
mistake exits with status 2 and one sentence; a run that fails numerically writes summary.json with
``status: failed`` and exits 1.
"""
from __future__ import annotations

import argparse
import dataclasses
import datetime
import os
import sys

from .errors import CaseError, PrerequisiteFailed

EXIT_USAGE = 2


class UsageError(Exception):
    pass


def _parser():
    ap = argparse.ArgumentParser(prog="run.py", add_help=True,
                                 description="Run a tisph case. Unknown -options go to PETSc.")
    ap.add_argument("case", nargs="?", help="registered case name or path of a case file")
    ap.add_argument("--list", action="store_true", help="list the registered cases")
    ap.add_argument("--d0", type=float)
    ap.add_argument("--dt", type=float)
    ap.add_argument("--t-end", type=float, dest="t_end")
    ap.add_argument("--out")
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE")
    ap.add_argument("--threads", type=int)
    ap.add_argument("--arch", default="cpu", choices=["cpu", "cuda"])
    ap.add_argument("--output-every", type=float, dest="output_every")
    ap.add_argument("--quiet", action="store_true")
    return ap


def _convert(value: str, default, name: str):
    if isinstance(default, bool):
        v = value.strip().lower()
        if v in ("1", "true", "yes", "on"):
            return True
        if v in ("0", "false", "no", "off"):
            return False
        raise UsageError(f"--set {name}={value}: expected true or false")
    if isinstance(default, int):
        try:
            return int(value)
        except ValueError:
            raise UsageError(f"--set {name}={value}: expected an integer") from None
    if isinstance(default, float):
        try:
            return float(value)
        except ValueError:
            raise UsageError(f"--set {name}={value}: expected a number") from None
    return value


def build_params(case_cls, sets=(), d0=None, dt=None, t_end=None, output_every=None):
    P = case_cls.Params
    p = P()
    fields = {f.name: f for f in dataclasses.fields(P)}
    updates = {}
    for item in sets:
        if "=" not in item:
            raise UsageError(f"--set expects NAME=VALUE (got {item!r})")
        name, value = item.split("=", 1)
        name = name.strip()
        if name not in fields:
            raise UsageError(f"--set {name}: unknown parameter of case {case_cls.name}; valid: "
                             f"{', '.join(sorted(fields))}")
        updates[name] = _convert(value, getattr(p, name), name)
    for name, v in (("d0", d0), ("dt", dt), ("t_end", t_end), ("output_every", output_every)):
        if v is not None:
            if name not in fields:
                raise UsageError(f"case {case_cls.name} has no parameter {name}")
            updates[name] = float(v)
    p = dataclasses.replace(p, **updates)
    errs = p.validate() if hasattr(p, "validate") else []
    if errs:
        raise UsageError(f"invalid parameters for case {case_cls.name}: " + "; ".join(errs))
    return p


def split_petsc(unknown):
    """Unknown arguments: '-opt [value]' pairs for PETSc; anything else is a user mistake."""
    for a in unknown:
        if a.startswith("--"):
            raise UsageError(f"unknown option {a} (our options use --, PETSc options a single -; see --help)")
    if unknown and not unknown[0].startswith("-"):
        raise UsageError(f"unexpected argument {unknown[0]!r}")
    return list(unknown)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    from .ppe.ranks import launched_rank, root_link
    rank = launched_rank()
    if rank:                         # under mpirun: the ranks other than 0 take part in the PPE solves
        return _serve_solves(argv)
    if rank == 0:
        link = root_link()
        try:
            return _main(argv)
        finally:                     # whatever way rank 0 ends, before PETSc finalizes: the others stop
            if link is not None:
                link.stop()
    return _main(argv)


def _main(argv) -> int:
    ap = _parser()
    try:
        args, unknown = ap.parse_known_args(argv)
    except SystemExit as e:  # argparse already printed its one-line message
        return EXIT_USAGE if e.code else 0
    try:
        from .registry import builtin_cases, case_title, load_case
        if args.list:
            for name, cls in sorted(builtin_cases().items()):
                print(f"{name:24s} {case_title(cls)}")
            return 0
        if not args.case:
            raise UsageError("no case given; run with --list to see the cases")
        petsc_args = split_petsc(unknown)
        for opt_i, a in enumerate(petsc_args):
            if a == "-options_file":
                if opt_i + 1 >= len(petsc_args) or not os.path.isfile(petsc_args[opt_i + 1]):
                    missing = petsc_args[opt_i + 1] if opt_i + 1 < len(petsc_args) else "(none)"
                    raise UsageError(f"-options_file {missing}: no such file (presets live in solvers/)")
        if args.threads is not None and args.threads < 1:
            raise UsageError("--threads must be at least 1")
        case_cls = load_case(args.case)
        params = build_params(case_cls, args.set, args.d0, args.dt, args.t_end, args.output_every)
    except (UsageError, CaseError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_USAGE

    if getattr(case_cls, "make_simulation", None) is not None:   # a case with its own runner (Level-0 SWE)
        return _run_own_runner(case_cls, params, args, petsc_args)
    from .ppe import init_petsc
    PETSc = init_petsc(petsc_args)
    from .ppe.ranks import widen_affinity, world
    if world()[1] > 1:
        widen_affinity(args.threads)     # mpirun's binding would squeeze Taichi's threads onto one core
    from . import backend
    backend.init(arch=args.arch, threads=args.threads)
    out = args.out or os.path.join("runs", f"{case_cls.name}-{datetime.datetime.now():%Y%m%d-%H%M%S}")
    from .simulation import Simulation
    try:
        case = case_cls(params)
        case.run_dir = out
        _prerequisites(case, args)
        sim = Simulation(case, out, quiet=args.quiet, threads=args.threads)
    except PrerequisiteFailed as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    except (CaseError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except PETSc.Error as exc:
        print(f"error: PETSc rejected the solver options ({exc}); check -ksp_type/-pc_type", file=sys.stderr)
        return EXIT_USAGE
    if not args.quiet:
        print(f"[{case_cls.name}] {sim.ps.n_fluid()} fluid + {sim.ps.n - sim.ps.n_fluid()} wall particles, "
              f"dt = {sim.cfg.dt:g} s, t_end = {sim.t_end:g} s, KSP {sim.solver.ksp_type}/{sim.solver.pc_type}"
              f" -> {out}", file=sys.stderr, flush=True)
        n_thin = int(sim.scene.notes.get("n_wall_thin", 0))
        if n_thin:
            print(f"[{case_cls.name}] {n_thin} wall particles stand for parts thinner than d0 = {sim.cfg.d0:g} m "
                  "(represented dilated to the lattice; docs/guide.md)", file=sys.stderr, flush=True)
    res = sim.run()
    s = res.summary
    if not args.quiet:
        m = ", ".join(f"{k} = {v:.4g}" if isinstance(v, float) else f"{k} = {v}" for k, v in s["metrics"].items())
        print(f"[{case_cls.name}] {s['status']}: {s['steps']} steps in {s['wall_time_s']:.1f} s; {m}",
              file=sys.stderr)
    print(os.path.join(out, "summary.json"))
    return 0 if s["status"] == "ok" else 1


def _serve_solves(argv) -> int:
    """A rank other than 0: the same PETSc options as rank 0, then the solve loop until rank 0 stops (rank 0
    reports every user error and tells this rank to stop, whatever way it ends)."""
    try:
        petsc_args = split_petsc(_parser().parse_known_args(argv)[1])
    except (SystemExit, UsageError):
        petsc_args = []
    from .ppe.ranks import serve
    return serve(petsc_args)


def _prerequisites(case, args):
    """Make (or reuse) the runs the case reads before building it (tisph.chain)."""
    pres = case.prerequisites()
    if pres:
        from .chain import ensure
        for pre in pres:
            ensure(pre, quiet=args.quiet, threads=args.threads)


def _run_own_runner(case_cls, params, args, petsc_args) -> int:
    """Cases that bring their runner: ``case_cls.make_simulation(case, out, quiet, threads)`` returns an object
    whose ``run()`` gives a result with ``.summary`` (same output folder contract; no PETSc)."""
    if petsc_args:
        print(f"error: case {case_cls.name} does not use PETSc; unexpected options {' '.join(petsc_args)}",
              file=sys.stderr)
        return EXIT_USAGE
    from . import backend
    backend.init(arch=args.arch, threads=args.threads)
    out = args.out or os.path.join("runs", f"{case_cls.name}-{datetime.datetime.now():%Y%m%d-%H%M%S}")
    try:
        case = case_cls(params)
        case.run_dir = out
        _prerequisites(case, args)
        sim = case_cls.make_simulation(case, out, quiet=args.quiet, threads=args.threads)
    except PrerequisiteFailed as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    except (CaseError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    if not args.quiet:
        desc = sim.describe() if hasattr(sim, "describe") else ""
        print(f"[{case_cls.name}] {desc} -> {out}", file=sys.stderr, flush=True)
    s = sim.run().summary
    if not args.quiet:
        m = ", ".join(f"{k} = {v:.4g}" if isinstance(v, float) else f"{k} = {v}" for k, v in s["metrics"].items())
        print(f"[{case_cls.name}] {s['status']}: {s['steps']} steps in {s['wall_time_s']:.1f} s; {m}",
              file=sys.stderr)
    print(os.path.join(out, "summary.json"))
    return 0 if s["status"] == "ok" else 1
