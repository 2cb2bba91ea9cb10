"""Acceptance for hydrostatic_objects (levels 0, 1, 2) and bunny_static at their defaults, and bunny_gates at
d0 = 0.02 (slow)."""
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


def test_bunny_gates_settles_to_hydrostatic_at_d0_0_02(tmp_path):
    """The bunny_gates acceptance at d0 = 0.02 (about 9 min on one thread): after the gates open and the water falls
    onto the bunny, the six surface points read hydrostatics under the level the water's volume and the
    bunny fill within 5 % (averaged over the last 0.5 s), no fluid is inside the bunny or the walls and none
    left the tank. At this resolution the ears (6-12 mm thick) are thinner than d0: the thin-part wall
    particles hold the water off them (README "Geometry"). The default d0 = 0.01 takes 1.5 h (README)."""
    s = _run(tmp_path, "bunny_gates", "--d0", "0.02", "--threads", "1")
    m = s["metrics"]
    assert s["status"] == "ok", s.get("reason")
    assert m["p_points_max_rel_error"] < 0.05
    assert m["n_penetrated"] == 0 and m["n_lost"] == 0
    assert s["n_wall_thin"] > 0
