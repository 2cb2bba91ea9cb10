"""Issue acceptance for hydrostatic_objects (levels 0, 1, 2) and bunny_static at their defaults (slow)."""
import json
import os
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
pytestmark = pytest.mark.validation


def _run(tmp_path, case, *args):
    out = tmp_path / case
    r = subprocess.run([sys.executable, os.path.join(ROOT, "scripts", "run.py"), case, "--out", str(out), "--quiet",
                        *args], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    with open(out / "summary.json") as fh:
        return json.load(fh)


def test_objects_levels_agree(tmp_path):
    l2 = {}
    for level in (0, 1, 2):
        s = _run(tmp_path / f"l{level}", "hydrostatic_objects", "--set", f"sgfgp_level={level}")
        m = s["metrics"]
        assert s["ppe"]["sgfgp_level"] == level
        assert m["p_profile_rel_l2"] < 0.04 and m["p_surface_rel_l2"] < 0.06
        assert m["n_lost"] == 0 and m["n_penetrated"] == 0
        l2[level] = m["p_profile_rel_l2"]
    assert max(l2.values()) - min(l2.values()) < 0.02


def test_bunny_static(tmp_path):
    s = _run(tmp_path, "bunny_static")
    m = s["metrics"]
    assert m["p_points_max_rel_error"] < 0.05
    assert m["n_penetrated"] == 0 and m["n_lost"] == 0
