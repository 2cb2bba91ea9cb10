"""petsc4py start-up: ``init_petsc(argv)`` must run before ``from petsc4py import PETSc``.

scripts/run.py passes every argument it does not know itself, so ``-ksp_type``, ``-pc_type``,
``-ksp_rtol``, ``-ksp_monitor``, ``-ksp_view``, ``-log_view``, ``-options_file`` work as in any PETSc
program. Library code calls :func:`petsc` to get the module (initialising with no options if needed).
"""
from __future__ import annotations

_initialized = False


def init_petsc(argv=None):
    global _initialized
    import petsc4py
    if not _initialized:
        args = ["tisph"] + [a for a in (argv or [])]
        petsc4py.init(args)
        _initialized = True
    from petsc4py import PETSc
    return PETSc


def petsc():
    return init_petsc(None)
