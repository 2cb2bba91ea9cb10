"""Case registry: the modules in ``cases/`` and users' own case files."""
from __future__ import annotations

import importlib
import importlib.util
import inspect
import os
import pkgutil
import sys

from .case import Case, CaseError


def _case_from_module(mod):
    obj = getattr(mod, "CASE", None)
    if obj is None:
        found = [v for v in vars(mod).values()
                 if inspect.isclass(v) and issubclass(v, Case) and v is not Case and v.__module__ == mod.__name__]
        if len(found) == 1:
            obj = found[0]
    return obj


def builtin_cases() -> dict:
    import cases
    out = {}
    for info in pkgutil.iter_modules(cases.__path__):
        if info.name.startswith("_"):
            continue
        mod = importlib.import_module(f"cases.{info.name}")
        cls = _case_from_module(mod)
        if cls is not None:
            out[cls.name] = cls
    return out


def load_case(name_or_path: str):
    """Return the case class for a registered name or a path to a user's case file."""
    if name_or_path.endswith(".py") or os.sep in name_or_path:
        path = os.path.abspath(name_or_path)
        if not os.path.isfile(path):
            raise CaseError(f"case file {name_or_path!r} does not exist")
        spec = importlib.util.spec_from_file_location(f"user_case_{abs(hash(path))}", path)
        mod = importlib.util.module_from_spec(spec)
        # the module must be in sys.modules while it runs: a dataclass (a case's Params) looks its own
        # module up there to resolve the annotations
        sys.modules[spec.name] = mod
        try:
            spec.loader.exec_module(mod)
        except Exception as exc:  # a user's file with an error: say which and why
            sys.modules.pop(spec.name, None)
            raise CaseError(f"case file {name_or_path!r} failed to import: {type(exc).__name__}: {exc}") from exc
        cls = _case_from_module(mod)
        if cls is None or not (inspect.isclass(cls) and issubclass(cls, Case)):
            raise CaseError(f"case file {name_or_path!r} defines no tisph.case.Case subclass (set CASE = YourCase)")
        if cls.Params is None:
            raise CaseError(f"case {cls.__name__} in {name_or_path!r} has no Params dataclass")
        return cls
    reg = builtin_cases()
    if name_or_path not in reg:
        raise CaseError(f"unknown case {name_or_path!r}; valid: {', '.join(sorted(reg))} "
                        f"(or the path of your own case file)")
    return reg[name_or_path]


def case_title(cls) -> str:
    doc = inspect.getdoc(cls) or inspect.getdoc(inspect.getmodule(cls)) or ""
    return doc.strip().splitlines()[0] if doc.strip() else ""
