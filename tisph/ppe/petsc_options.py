"""petsc4py start-up: ``init_petsc(argv)`` must run before ``from petsc4py import PETSc``.

scripts/run.py passes every argument it does not know itself, so ``-ksp_type``, ``-pc_type``,
``-ksp_rtol``, ``-ksp_monitor``, ``-ksp_view``, ``-log_view``, ``-options_file`` work as in any PETSc
program. Library code calls :func:`petsc` to get the module (initialising with no options if needed).

**BLAS threads.** PETSc's vector operations (the dot products and axpys of every CG/BiCGStab iteration) go
to OpenBLAS, whose pthread build splits long vectors over as many threads as there are cores and lets the
idle threads spin (sched_yield) between calls. Next to Taichi's own threads, or a second run on the same
machine, that spinning takes the CPU (docs/performance.md). So the BLAS libraries loaded in the process are
limited to ``TISPH_BLAS_THREADS`` threads (default 1; 0 leaves them as they are), with threadpoolctl.
Parallel solves are meant to come from MPI ranks.
"""
from __future__ import annotations

_initialized = False


def init_petsc(argv=None):
    global _initialized
    import petsc4py
    if not _initialized:
        from . import ranks
        if ranks._root_link is not None:     # under mpirun: the other ranks initialise with this one
            ranks._root_link.start_petsc()
        args = ["tisph"] + [a for a in (argv or [])]
        petsc4py.init(args)
        _initialized = True
        from petsc4py import PETSc  # noqa: F401  (loads PETSc's BLAS before the limit below)
        limit_blas_threads()
    from petsc4py import PETSc
    return PETSc


def limit_blas_threads():
    """Limit the BLAS libraries loaded so far to ``TISPH_BLAS_THREADS`` threads (default 1; 0: leave them).
    Returns the limit applied, or None."""
    import os
    raw = os.environ.get("TISPH_BLAS_THREADS", "1")
    try:
        n = int(raw)
    except ValueError:
        import sys
        print(f"tisph: TISPH_BLAS_THREADS must be a whole number (got {raw!r}); using 1", file=sys.stderr)
        n = 1
    if n <= 0:
        return None
    # BLAS libraries loaded later (scipy's) read the environment when they load
    os.environ.setdefault("OPENBLAS_NUM_THREADS", str(n))
    from threadpoolctl import threadpool_limits
    threadpool_limits(limits=n, user_api="blas")
    return n


def petsc():
    return init_petsc(None)
