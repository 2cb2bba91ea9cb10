"""Every relative link in README.md and in the .md files under docs/ (every subfolder) names a file that is in
the repository: a link to a file that a .gitignore rule keeps out of git is dead in a fresh clone."""
import os
import re
import subprocess

import pytest

pytestmark = pytest.mark.unit

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
LINK = re.compile(r"\]\(([^)#\s]+)(?:#[^)]*)?\)")


def _tracked():
    try:
        out = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return None
    return set(out.split())


def test_relative_links_point_to_tracked_files():
    tracked = _tracked()
    docs = ["README.md"] + sorted(os.path.relpath(os.path.join(d, f), ROOT)
                                  for d, _, files in os.walk(os.path.join(ROOT, "docs"))
                                  for f in files if f.endswith(".md"))
    dead = []
    for doc in docs:
        text = open(os.path.join(ROOT, doc), encoding="utf-8").read()
        for target in LINK.findall(text):
            if "://" in target or target.startswith("mailto:"):
                continue
            path = os.path.normpath(os.path.join(os.path.dirname(doc), target))
            ok = os.path.exists(os.path.join(ROOT, path))
            if tracked is not None:
                ok = ok and (path in tracked or any(t.startswith(path + "/") for t in tracked))
            if not ok:
                dead.append(f"{doc}: {target}")
    assert not dead, dead
