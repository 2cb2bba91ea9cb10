"""What a simulation holds in memory, summed from its allocations.

:func:`allocated_bytes` walks an object graph (a :class:`tisph.simulation.Simulation` and everything it owns)
and adds up every Taichi field and NumPy array it reaches, each once, by the group that owns it, so that the
figure is what was allocated, not an estimate from a formula. PETSc's matrices of the last solve (the
operator and any factor of the preconditioner) are added from ``Mat.getInfo()``.
"""
from __future__ import annotations

import numpy as np


def _field_bytes(f) -> int:
    from taichi.lang.util import to_numpy_type
    n = int(np.prod(f.shape)) if f.shape else 1
    comp = int(getattr(f, "n", 1) or 1) * int(getattr(f, "m", 1) or 1)
    return n * comp * np.dtype(to_numpy_type(f.dtype)).itemsize


def allocated_bytes(root, skip=()) -> dict:
    """Bytes of the Taichi fields and NumPy arrays reachable from ``root`` through attributes, lists, tuples and
    dicts, keyed by the first attribute name under ``root`` that reaches them (``ps``, ``grid``, ``scheme`` ...).
    Objects in ``skip`` (ids) are not entered."""
    from taichi.lang.field import Field
    seen = set(skip)
    out = {}

    def visit(obj, group, depth):
        if id(obj) in seen or depth > 8:
            return
        seen.add(id(obj))
        if isinstance(obj, Field):
            out[group] = out.get(group, 0) + _field_bytes(obj)
            return
        if isinstance(obj, np.ndarray):
            base = obj if obj.base is None else obj.base
            if isinstance(base, np.ndarray) and id(base) not in seen and base is not obj:
                seen.add(id(base))
                out[group] = out.get(group, 0) + base.nbytes
            elif base is obj:
                out[group] = out.get(group, 0) + obj.nbytes
            return
        if isinstance(obj, dict):
            for v in list(obj.values()):
                visit(v, group, depth + 1)
            return
        if isinstance(obj, (list, tuple, set)):
            for v in obj:
                visit(v, group, depth + 1)
            return
        if isinstance(obj, (str, bytes, int, float, bool, type(None))) or callable(obj) and not hasattr(obj, "__dict__"):
            return
        d = getattr(obj, "__dict__", None)
        if d is None or type(obj).__module__.split(".")[0] not in ("tisph", "cases", "__main__"):
            return
        for k, v in list(d.items()):
            visit(v, group or k, depth + 1)

    if isinstance(root, dict):
        for k, v in root.items():
            visit(v, k, 1)
    else:
        visit(root, None, 0)
    return {k or "other": v for k, v in out.items()}


def petsc_matrix_bytes(ksp) -> int:
    """Bytes of the matrices PETSc allocated itself for the last solve: the factor of an ICC / ILU / LU
    preconditioner and any operator copy (8-byte values and 4-byte column indices per stored non-zero, a row
    pointer and a diagonal per row; the operator built on tisph's own CSR arrays counts zero here, those arrays
    are counted with the assembly). Preconditioners without a factor matrix (Jacobi, GAMG) count zero. Under
    mpirun: this rank's share (a local query: the other ranks are not asked)."""
    mats = []
    try:
        mats.append(ksp.getOperators()[0])
    except Exception:  # noqa: BLE001 - no operator yet
        return 0
    try:
        mats.append(ksp.getPC().getFactorMatrix())
    except Exception:  # noqa: BLE001 - the preconditioner has no factor
        pass
    total = 0
    for M in mats:
        if M.getType() is None:         # a run that stopped before its first solve: nothing allocated
            continue
        info = M.getInfo(M.InfoType.LOCAL)
        nz = int(info.get("nz_allocated", 0))
        if nz > 0:
            total += 12 * nz + 12 * int(M.getSize()[0])
    return total
