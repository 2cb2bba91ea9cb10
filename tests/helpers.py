"""Shared test helpers: build a Simulation for a case with overrides, without running it."""
import dataclasses

from tisph.simulation import Simulation


def make_sim(case_cls, out, quiet=True, solver_defaults=None, **overrides):
    p = dataclasses.replace(case_cls.Params(), **overrides)
    errs = p.validate()
    assert not errs, errs
    return Simulation(case_cls(p), out, quiet=quiet, solver_defaults=solver_defaults)
