"""Every test file sits in the folder of its tier: the module's ``pytestmark`` names the tier of its folder
(tests/unit: unit, tests/regression: regression, tests/validation: validation) and no test inside it names
another tier, so that ``-m 'not validation'`` and the folders select the same tests."""
import ast
import os

import pytest

pytestmark = pytest.mark.unit

TESTS = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TIERS = ("unit", "regression", "validation")


def _marks(node):
    """Tier names in a decorator list or a ``pytestmark`` value (``pytest.mark.X`` or a list of them)."""
    out = []
    for n in ast.walk(node):
        if isinstance(n, ast.Attribute) and n.attr in TIERS and isinstance(n.value, ast.Attribute) \
                and n.value.attr == "mark":
            out.append(n.attr)
    return out


def _files():
    for tier in TIERS:
        folder = os.path.join(TESTS, tier)
        for name in sorted(os.listdir(folder)):
            if name.startswith("test_") and name.endswith(".py"):
                yield tier, os.path.join(folder, name)


def test_every_test_file_is_marked_with_the_tier_of_its_folder():
    wrong = []
    for tier, path in _files():
        tree = ast.parse(open(path).read(), path)
        module = [m for s in tree.body if isinstance(s, ast.Assign)
                  and any(isinstance(t, ast.Name) and t.id == "pytestmark" for t in s.targets)
                  for m in _marks(s.value)]
        if module != [tier]:
            wrong.append(f"{os.path.relpath(path, TESTS)}: pytestmark {module or 'missing'}")
        for s in ast.walk(tree):
            if isinstance(s, (ast.FunctionDef, ast.ClassDef)):
                other = [m for d in s.decorator_list for m in _marks(d) if m != tier]
                if other:
                    wrong.append(f"{os.path.relpath(path, TESTS)}::{s.name}: marked {other}")
    assert not wrong, wrong
