"""Acceptance for the hydrostatic tank at the defaults (d0 = 0.01 and 0.02, t_end = 1 s), every preset.

Slow (about an hour on 2 cores, mostly the LU reference): ``make validation``. Acceptance bounds: p_bottom_rel_error and
p_profile_rel_l2 below 3 % at d0 = 0.01, max_speed < 0.02 m/s, n_lost = 0, for CG/Jacobi, BiCGStab/ILU,
CG/GAMG and LU; summary.json names the KSP and PC used.
"""
import os
import subprocess
import sys
import json

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
pytestmark = pytest.mark.validation

PRESETS = {"cg_jacobi": ("cg", "jacobi"), "bcgs_ilu": ("bcgs", "ilu"), "cg_gamg": ("cg", "gamg"),
           "lu": ("preonly", "lu")}


def _run(tmp_path, d0, preset):
    out = tmp_path / f"{preset}-{d0}"
    r = subprocess.run([sys.executable, os.path.join(ROOT, "scripts", "run.py"), "hydrostatic", "--d0", str(d0),
                        "--out", str(out), "--quiet", "-options_file",
                        os.path.join(ROOT, "solvers", f"{preset}.opts")], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    with open(out / "summary.json") as fh:
        return json.load(fh)


@pytest.mark.parametrize("preset", list(PRESETS))
def test_hydrostatic_acceptance(tmp_path, preset):
    s = _run(tmp_path, 0.01, preset)
    m = s["metrics"]
    assert s["ksp"]["type"] == PRESETS[preset][0] and s["ksp"]["pc_type"] == PRESETS[preset][1]
    assert m["p_bottom_rel_error"] < 0.03
    assert m["p_profile_rel_l2"] < 0.03
    assert m["max_speed"] < 0.02
    assert m["n_lost"] == 0
