"""The package's layers depend downward only: no import cycle between tisph's subpackages, and the low
modules (errors, scene, params, kernels, kinds, backend) import nothing above them."""
import ast
import os

import pytest

pytestmark = pytest.mark.unit

ROOT = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))), "tisph")
LOW = {"errors": set(), "kinds": set(), "backend": set(), "kernels": set(), "scene": set(),
       "params": {"kernels"}}


def _graph():
    """{top-level part of tisph: set of the parts it imports}, from every module's import statements."""
    out = {}
    for dp, _, files in os.walk(ROOT):
        for f in files:
            if not f.endswith(".py"):
                continue
            rel = os.path.relpath(os.path.join(dp, f), ROOT)[:-3].split(os.sep)
            part = rel[0]
            pkg = rel[:-1]                       # the package the module's relative imports start from
            for node in ast.walk(ast.parse(open(os.path.join(dp, f)).read())):
                if isinstance(node, ast.ImportFrom) and node.level:
                    base = (["tisph"] + pkg)[: len(pkg) + 2 - node.level]
                    name = base + (node.module.split(".") if node.module else [])
                    targets = [name[1]] if len(name) > 1 else [a.name for a in node.names]
                elif isinstance(node, ast.ImportFrom) and (node.module or "").startswith("tisph."):
                    targets = [node.module.split(".")[1]]
                else:
                    continue
                for t in targets:
                    is_part = os.path.isdir(os.path.join(ROOT, t)) or os.path.isfile(os.path.join(ROOT, f"{t}.py"))
                    if is_part and t != part:
                        out.setdefault(part, set()).add(t)
    return out


def test_no_import_cycle_between_subpackages():
    g = _graph()

    def reach(a, seen):
        for b in g.get(a, ()):
            if b not in seen:
                seen.add(b)
                reach(b, seen)
        return seen

    cycles = sorted((a, b) for a in g for b in g[a] if a in reach(b, set()))
    assert not cycles, cycles


def test_low_modules_import_nothing_above_them():
    g = _graph()
    bad = {m: sorted(g.get(m, set()) - allowed) for m, allowed in LOW.items() if g.get(m, set()) - allowed}
    assert not bad, bad


def test_the_graph_sees_known_edges():
    g = _graph()
    assert "sph" in g["schemes"] and "boundary" in g["schemes"] and "errors" in g["case"]
