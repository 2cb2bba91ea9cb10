"""Runs that a case needs before its own: a multi-level chain from one command.

A case whose input is another run's output (a Level-0 inflow-line record, a reference run's wave-maker
record) lists those runs in ``prerequisites()`` as :class:`Prerequisite` (a registered case name, the
parameters that differ from its defaults, and the run folder). Before building the case, ``scripts/run.py``
calls :func:`ensure` for each: a folder whose ``summary.json`` ended ``ok`` with the same fingerprint (a hash
of the case name and every parameter) is reused; otherwise the run is made there, with the same threads and
backend, and a failure stops the chain with its reason.
"""
from __future__ import annotations

import dataclasses
import json
import os
import sys
from dataclasses import dataclass, field

from .errors import CaseError
from .params import fingerprint


@dataclass
class Prerequisite:
    case: str                                  # registered case name
    out: str                                   # its run folder
    params: dict = field(default_factory=dict)  # parameters that differ from the case's defaults


def _params_of(pre: Prerequisite):
    from .registry import builtin_cases
    cls = builtin_cases().get(pre.case)
    if cls is None:
        raise CaseError(f"a prerequisite names the case {pre.case!r}, which is not registered")
    fields = {f.name for f in dataclasses.fields(cls.Params)}
    unknown = sorted(set(pre.params) - fields)
    if unknown:
        raise CaseError(f"a prerequisite sets {', '.join(unknown)}, which case {pre.case} does not have")
    p = dataclasses.replace(cls.Params(), **pre.params)
    errs = p.validate() if hasattr(p, "validate") else []
    if errs:
        raise CaseError(f"the prerequisite run of {pre.case} has invalid parameters: " + "; ".join(errs))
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
    fp = fingerprint(pre.case, p)
    if reusable(pre.out, fp):
        if not quiet:
            print(f"[{pre.case}] reusing {pre.out} (same parameters)", file=sys.stderr, flush=True)
        return pre.out
    if not quiet:
        print(f"[{pre.case}] needed first: running it into {pre.out}", file=sys.stderr, flush=True)
    case = cls(p)
    if getattr(cls, "make_simulation", None) is not None:
        sim = cls.make_simulation(case, pre.out, quiet=quiet, threads=threads)
    else:
        from .simulation import Simulation
        sim = Simulation(case, pre.out, quiet=quiet, threads=threads)
    s = sim.run().summary
    if s.get("status") != "ok":
        raise CaseError(f"the {pre.case} run this case needs failed ({s.get('reason', 'no reason given')}); "
                        f"see {os.path.join(pre.out, 'summary.json')}")
    return pre.out
