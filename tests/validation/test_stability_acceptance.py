"""Stability with the defaults (docs/stability.md): the perturbed resting tank loses energy, a long rest stays at
rest, and the hard cases run through with nothing lost or inside a wall."""
import csv
import json
import os
import subprocess
import sys

import numpy as np
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
pytestmark = pytest.mark.validation


def _run(tmp_path, case, *args):
    out = tmp_path / "run"
    r = subprocess.run([sys.executable, os.path.join(ROOT, "scripts", "run.py"), case, "--out", str(out), "--quiet",
                        *args], capture_output=True, text=True, cwd=ROOT)
    with open(out / "summary.json") as fh:
        s = json.load(fh)
    assert r.returncode == 0, (s.get("reason"), r.stderr[-2000:])
    with open(out / "probes.csv") as fh:
        rows = list(csv.DictReader(fh))
    cols = {k: np.array([float(row[k]) for row in rows]) for k in rows[0]}
    return s, cols


@pytest.mark.parametrize("d0", [0.02, 0.01])
@pytest.mark.parametrize("noise", [0.02, 0.1])
def test_perturbed_rest_loses_energy_over_5_s(tmp_path, d0, noise):
    s, c = _run(tmp_path, "hydrostatic", "--d0", str(d0), "--t-end", "5", "--set", f"velocity_noise={noise}")
    ke, e = c["fluid_ke"], c["fluid_ke"] + c["fluid_pe"]
    print(f"d0 = {d0}, V = {noise}: largest E - E0 = {(e.max() - e[0]) / ke[0]:.3f} KE0, KE(5 s) = {ke[-1] / ke[0]:.2e} KE0")
    assert e.max() <= e[0] + 0.1 * ke[0]
    assert ke[-1] < ke[0]
    assert s["metrics"]["n_lost"] == 0


def test_resting_tank_stays_at_rest_for_20_s(tmp_path):
    s, _ = _run(tmp_path, "hydrostatic", "--d0", "0.01", "--t-end", "20")
    m = s["metrics"]
    print({k: m[k] for k in ("max_speed", "p_bottom_rel_error", "p_profile_rel_l2")})
    assert m["max_speed"] < 0.01
    assert m["p_bottom_rel_error"] < 0.005
    assert m["n_lost"] == 0


def test_deep_dam_break_runs_through(tmp_path):
    # H = 0.6 m, gate at 4.53 m/s, to t* = 7 at d0 = 0.02 (the column is four times the H = 0.3 m one)
    s, c = _run(tmp_path, "dambreak_lobovsky", "--d0", "0.02", "--set", "H=0.6")
    m = s["metrics"]
    e = c["fluid_ke"] + c["fluid_pe"]
    print({k: m.get(k) for k in ("t_star_end", "n_lost", "n_penetrated", "n_lost_through_walls")},
          f"largest E - E0 = {e.max() - e[0]:.3g} J of {e[0]:.4g}")
    assert m["t_star_end"] >= 7.0 - 1e-6
    assert m["n_lost"] == 0 and m["n_penetrated"] == 0
    assert np.all(np.isfinite(e)) and e.max() <= e[0]


def test_bunny_gates_at_d0_0_01(tmp_path):
    s, _ = _run(tmp_path, "bunny_gates", "--d0", "0.01")
    m = s["metrics"]
    print({k: m[k] for k in ("p_points_max_rel_error", "n_penetrated", "n_lost")})
    assert m["p_points_max_rel_error"] < 0.05
    assert m["n_penetrated"] == 0 and m["n_lost"] == 0
