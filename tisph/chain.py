"""Runs that a case needs before its own: a multi-level chain from one command.

A case whose input is another run's output (a Level-0 inflow-line record, a reference run's wave-maker
record) lists those runs in ``prerequisites()`` as :class:`Prerequisite` (a registered case name, the
parameters that differ from its defaults, and the run folder). Before building the case, ``scripts/run.py``
calls :func:`ensure` for each: a folder whose ``summary.json`` ended ``ok`` with the same fingerprint (a hash
of the case name and every parameter) is reused; so is such a run in one of the prerequisite's ``reuse``
folders (another run's Level-0, say), copied into the run folder so that it holds every level's output;
otherwise the run is made there, with the same threads and backend, and a failure stops the chain with its
reason (:class:`tisph.errors.PrerequisiteFailed`, exit status 1).
"""
from __future__ import annotations

import dataclasses
import json
import os
import shutil
import sys
from dataclasses import dataclass, field

from .errors import CaseError, PrerequisiteFailed
from .params import fingerprint


@dataclass
class Prerequisite:
    case: object                               # registered case name, the path of a case file, or its class
    out: str                                   # its run folder
    params: dict = field(default_factory=dict)  # parameters that differ from the case's defaults
    reuse: tuple = ()                          # other folders that may hold the same run (copied when they do)


def _params_of(pre: Prerequisite):
    from .registry import load_case
    if isinstance(pre.case, type):
        cls = pre.case
    else:
        try:
            cls = load_case(pre.case)
        except CaseError as exc:
            raise CaseError(f"a run this case needs first cannot be made: {exc}") from exc
    fields = {f.name for f in dataclasses.fields(cls.Params)}
    unknown = sorted(set(pre.params) - fields)
    if unknown:
        raise CaseError(f"a prerequisite sets {', '.join(unknown)}, which case {cls.name} does not have")
    p = dataclasses.replace(cls.Params(), **pre.params)
    errs = p.validate() if hasattr(p, "validate") else []
    if errs:
        raise CaseError(f"the prerequisite run of {cls.name} has invalid parameters: " + "; ".join(errs))
    return cls, p


def reusable(out: str, fp: str) -> bool:
    """True when ``out`` holds a finished run (status ok) with fingerprint ``fp``."""
    try:
        with open(os.path.join(out, "summary.json")) as fh:
            s = json.load(fh)
    except (OSError, ValueError):
        return False
    return s.get("status") == "ok" and s.get("fingerprint") == fp


def ensure(pre: Prerequisite, quiet=False, threads=None) -> str:
    """Make the prerequisite run unless a finished one with the same fingerprint is in its folder; returns
    the folder. Backend and PETSc must be initialised (scripts/run.py does it)."""
    cls, p = _params_of(pre)
    fp = fingerprint(cls.name, p)
    if reusable(pre.out, fp):
        if not quiet:
            print(f"[{cls.name}] reusing {pre.out} (same parameters)", file=sys.stderr, flush=True)
        return pre.out
    for other in pre.reuse:
        if os.path.abspath(other) != os.path.abspath(pre.out) and reusable(other, fp):
            if os.path.isdir(pre.out):
                shutil.rmtree(pre.out)
            shutil.copytree(other, pre.out)
            if not quiet:
                print(f"[{cls.name}] reusing {other} (same parameters), copied to {pre.out}", file=sys.stderr,
                      flush=True)
            return pre.out
    if not quiet:
        print(f"[{cls.name}] needed first: running it into {pre.out}", file=sys.stderr, flush=True)
    case = cls(p)
    if getattr(cls, "make_simulation", None) is not None:
        sim = cls.make_simulation(case, pre.out, quiet=quiet, threads=threads)
    else:
        from .simulation import Simulation
        sim = Simulation(case, pre.out, quiet=quiet, threads=threads)
    s = sim.run().summary
    if s.get("status") != "ok":
        raise PrerequisiteFailed(f"the {cls.name} run this case needs failed ({s.get('reason', 'no reason given')}); "
                        f"see {os.path.join(pre.out, 'summary.json')}")
    return pre.out
