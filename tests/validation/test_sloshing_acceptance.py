"""Sloshing in a harmonically shaken closed tank with the defaults: below resonance against linear potential
theory at d0 = 0.005 (cases/sloshing.py), at the first natural frequency for 20 periods (d0 = 0.01) as a
stability test."""
import json
import os
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
pytestmark = pytest.mark.validation


def _run(tmp_path, *args):
    out = tmp_path / "sloshing"
    r = subprocess.run([sys.executable, os.path.join(ROOT, "scripts", "run.py"), "sloshing", "--out", str(out),
                        "--quiet", *args], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    with open(out / "summary.json") as fh:
        return json.load(fh)


def test_sloshing_below_resonance_follows_linear_theory(tmp_path):
    # omega = 0.6 omega_1, A = 0.005 m (linear: k eta ~ 0.02), 5 periods after a three-period ramp (3.94 s), at
    # d0 = 0.005 (19,200 fluid particles; about 15 min on 2 threads): the response at the forcing frequency
    # converges to the theory's, +11.8 % at d0 = 0.01 and +3.4 % at 0.005 (docs/validation/sloshing.md)
    s = _run(tmp_path, "--d0", "0.005", "--set", "amplitude=0.005", "--set", "ramp=3.94")
    m = s["metrics"]
    print({k: m[k] for k in ("eta_amplitude_sim", "eta_amplitude_theory", "eta_amplitude_rel_error",
                             "eta_phase_error", "eta_half_range_sim", "eta_half_range_theory", "energy_gain_rel")})
    assert s["status"] == "ok", s.get("reason")
    assert abs(m["eta_amplitude_rel_error"]) <= 0.10
    assert abs(m["eta_phase_error"]) <= 0.05
    assert m["n_lost"] == 0 and m["n_penetrated"] == 0


def test_sloshing_at_resonance_stays_bounded(tmp_path):
    # the linear response grows without bound at omega_1; the water reaches the lid. Bounded: the run ends,
    # nothing is lost or inside a wall, and the water never holds more energy than its mass lifted by H
    s = _run(tmp_path, "--set", "omega_ratio=1", "--set", "amplitude=0.005", "--set", "periods=20")
    m = s["metrics"]
    print({k: m[k] for k in ("eta_amplitude_sim", "energy_gain_rel")})
    assert s["status"] == "ok", s.get("reason")
    assert m["n_lost"] == 0 and m["n_penetrated"] == 0
    assert m["energy_gain_rel"] < 1.0
