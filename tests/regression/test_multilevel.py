"""The multi-level chain as a user runs it on their own site (tests/regression/sites/shelf_bay.py: a synthetic
bay, not a benchmark): one command runs Level-0, then the 3D zone from its record, and writes both under one
run folder; a second run beside it reuses the Level-0 run; bad zones and sides exit 2 with one sentence."""
import json
import os
import subprocess
import sys

import meshio
import numpy as np
import pytest

pytestmark = pytest.mark.regression
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
RUN = os.path.join(ROOT, "scripts", "run.py")
SITE = os.path.join(ROOT, "tests", "regression", "sites", "shelf_bay.py")


def _run(out, *extra):
    return subprocess.run([sys.executable, RUN, SITE, "--out", str(out), "--threads", "1", *extra],
                          capture_output=True, text=True, timeout=900, cwd=ROOT)


def _summary(folder):
    with open(os.path.join(folder, "summary.json")) as fh:
        return json.load(fh)


def test_a_twenty_step_chain_on_a_synthetic_bay_writes_both_levels(tmp_path):
    r = _run(tmp_path / "a", "--t-end", "0.05")
    assert r.returncode == 0, r.stderr[-2000:]
    s = _summary(tmp_path / "a")
    assert s["status"] == "ok" and s["steps"] == 20
    l0 = _summary(tmp_path / "a" / "level0")
    assert l0["status"] == "ok" and l0["case"] == "shelf_bay_level0"
    assert l0["params"]["t_end"] == pytest.approx(0.25)                  # t_start + t_end
    assert os.path.isfile(tmp_path / "a" / "level0" / "inflow_line.h5")
    m = s["metrics"]
    assert m["n_lost"] == 0 and m["n_penetrated"] == 0
    assert m["volume_balance_rel_error"] < 0.01                         # the Level-0 volume, to round-off of the lattice
    wm = s["wavemakers"][0]
    assert wm["plane"]["bed_above_origin"][0] < wm["plane"]["bed_above_origin"][1]      # it follows the terrain
    flux = np.genfromtxt(tmp_path / "a" / "probes.csv", delimiter=",", names=True)["vwm_volume_flux"]
    assert np.all(flux[1:] > 0)                                          # the hump flows in across the line
    g = np.genfromtxt(tmp_path / "a" / "probes.csv", delimiter=",", names=True)["g1"]
    assert np.all(np.abs(g) < 0.02)                                      # still water at the gauge, 20 steps in
    inund = np.load(tmp_path / "a" / "inundation_zone.npz")
    assert inund["max_depth"].shape == (16, 10)                          # 0.8 m x 0.5 m at d0 = 0.05
    wet = np.isfinite(inund["max_depth"])
    assert wet.any() and np.all(inund["ground"][wet] < 0.05)              # wet cells lie below the still shore
    terrain = meshio.read(tmp_path / "a" / "surface_terrain.vtu")
    assert len(terrain.cells_dict["triangle"]) > 0
    assert all(os.path.isfile(tmp_path / "a" / p) for p in s["plots"])
    # a second run beside it with the same Level-0 parameters copies that run instead of making it again
    r2 = _run(tmp_path / "b", "--t-end", "0.05", "--set", "runup_radius=0.15")
    assert r2.returncode == 0, r2.stderr[-2000:]
    assert "reusing" in r2.stderr and "needed first" not in r2.stderr
    assert _summary(tmp_path / "b" / "level0")["fingerprint"] == l0["fingerprint"]


@pytest.mark.parametrize("setting, words", [
    ("open_sides=x0,x1", "follow each other"),
    ("open_sides=x9", "name one or more"),
    ("zone_x1=1.81", "whole number of d0"),
])
def test_bad_zones_exit_2_with_one_sentence(tmp_path, setting, words):
    r = _run(tmp_path / "bad", "--set", setting)
    assert r.returncode == 2 and words in r.stderr and "Traceback" not in r.stderr
    assert not os.path.exists(tmp_path / "bad" / "level0")                # nothing is run for a bad zone


def test_a_site_file_missing_its_hooks_is_one_sentence(tmp_path):
    f = tmp_path / "bare.py"
    f.write_text("from tisph.multilevel import MultiLevelCase\n\n\nclass Bare(MultiLevelCase):\n"
                 "    name = 'bare'\n    level0_case = 'swe_lake_at_rest'\n\n\nCASE = Bare\n")
    r = subprocess.run([sys.executable, RUN, str(f), "--out", str(tmp_path / "o")], capture_output=True, text=True,
                       timeout=300, cwd=ROOT)
    assert r.returncode == 2 and "defines no level0_params" in r.stderr and "Traceback" not in r.stderr
