"""What produced a run: versions, git hash, PETSc options, command line, host."""
from __future__ import annotations

import importlib.metadata as md
import os
import platform
import subprocess
import sys


def _ver(name):
    try:
        return md.version(name)
    except md.PackageNotFoundError:
        return None


def git_hash(root=None) -> str | None:
    root = root or os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    try:
        h = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True,
                           timeout=5).stdout.strip()
        if not h:
            return None
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=root,
                               capture_output=True, text=True, timeout=5).stdout.strip()
        return h + ("-dirty" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        return None


def versions() -> dict:
    from .. import __version__
    out = {"tisph": __version__, "taichi": _ver("taichi"), "petsc": _ver("petsc"),
           "petsc4py": _ver("petsc4py"), "numpy": _ver("numpy"), "python": platform.python_version(),
           "git": git_hash()}
    try:
        from petsc4py import PETSc
        out["petsc"] = ".".join(str(v) for v in PETSc.Sys.getVersion())
    except Exception:  # noqa: BLE001 - PETSc absent is reported as None
        pass
    return out


def petsc_options() -> dict:
    try:
        from petsc4py import PETSc
        return {k: v for k, v in PETSc.Options().getAll().items()}
    except Exception:  # noqa: BLE001
        return {}


def run_context() -> dict:
    return {"argv": list(sys.argv), "host": platform.node(), "platform": platform.platform(),
            "cpu_count": os.cpu_count()}
