"""The one place that starts Taichi.

``init(arch="cpu", precision="f64", threads=None)`` is idempotent for equal settings and refuses to
re-initialise with different ones (a re-init would silently invalidate every field already built).
``float_type()`` gives the Taichi float of the chosen precision; kernels and fields use it.

Taichi's own IR optimisation passes (``advanced_optimization``) are off: on the CPU backend LLVM -O3 does
the work that matters, and the passes cost four fifths of the compile time. Measured on one thread, cold
cache: hydrostatic d0 = 0.04 builds and steps in 14 s instead of 75 s, the dam break d0 = 0.02 in 19 s
instead of 80 s; warm, the dam break's 0.15 s at d0 = 0.02 runs in 12.1 s against 12.7 s (docs/performance.md).

Outside ``debug``, Taichi's kernel front end records each syntax node's source position as its file and line
only. Taichi formats a caret excerpt of the source line for every node of every kernel it builds, whether
or not an error ever needs it: 4-5 s of a process's 10 s front end, a quarter of a short run's start-up
(hydrostatic d0 = 0.04, 3 steps, warm kernel cache: 15.5-18.1 s against 13.4 s). Error messages keep the
file, line and kernel name; ``debug=True`` keeps Taichi's excerpts.
"""
from __future__ import annotations

import os

import taichi as ti

_state: dict | None = None
_ARCHS = {"cpu": "cpu", "cuda": "cuda", "gpu": "gpu", "vulkan": "vulkan", "metal": "metal"}


class BackendError(RuntimeError):
    """Raised for an impossible backend request (unknown arch, conflicting re-init)."""


def init(arch: str = "cpu", precision: str = "f64", threads: int | None = None,
         debug: bool = False, random_seed: int = 0) -> dict:
    """Initialise Taichi once.

    Parameters
    ----------
    arch : "cpu" | "cuda" | "gpu" | "vulkan" | "metal"
    precision : "f64" | "f32" (PPE data handed to PETSc is always float64)
    threads : CPU threads (None: all cores; tests pin 1 because atomics reorder sums)
    """
    global _state
    if arch not in _ARCHS:
        raise BackendError(f"unknown arch {arch!r}; valid: {', '.join(_ARCHS)}")
    if precision not in ("f64", "f32"):
        raise BackendError(f"unknown precision {precision!r}; valid: f64, f32")
    want = {"arch": arch, "precision": precision, "threads": threads, "debug": debug}
    if _state is not None:
        if _state != want:
            raise BackendError(f"Taichi already initialised with {_state}; cannot switch to {want}")
        return _state
    kwargs = dict(arch=getattr(ti, _ARCHS[arch]), default_fp=ti.f64 if precision == "f64" else ti.f32,
                  default_ip=ti.i32, debug=debug, random_seed=random_seed, log_level=ti.WARN,
                  offline_cache=True, advanced_optimization=False)
    if threads is not None and arch == "cpu":
        kwargs["cpu_max_num_threads"] = int(threads)
    ti.init(**kwargs)
    if not debug:
        _short_source_positions()
    _state = want
    return _state


def _short_source_positions():
    """Source positions of kernel syntax nodes as file, line and kernel name (module notes)."""
    try:
        from taichi.lang.ast.ast_transformer_utils import ASTTransformerContext
    except ImportError:                          # another Taichi layout: keep its own messages
        return
    if not hasattr(ASTTransformerContext, "get_pos_info"):
        return

    def pos_info(ctx, node):
        return f'File "{ctx.file}", line {node.lineno + ctx.lineno_offset}, in {ctx.func.func.__name__}:\n'

    ASTTransformerContext.get_pos_info = pos_info


def is_initialized() -> bool:
    return _state is not None


def settings() -> dict:
    if _state is None:
        raise BackendError("tisph.backend.init() has not been called")
    return dict(_state)


def float_type():
    """Taichi float type of the current precision."""
    return ti.f64 if settings()["precision"] == "f64" else ti.f32


def default_threads() -> int:
    return os.cpu_count() or 1
