"""Level-0 cases at coarse resolution (fast tier), run through the same runner as scripts/run.py.

Bounds come from the physics and the resolution, not from a printout:
* lake at rest: the discrete steady state is exact, so round-off only (1e-10 m/s, the acceptance bound);
* plane beach at dx = 0.05 d: the run-up tongue (R cot(beta) = 1.8 d) spans 35 cells; a first-order
  shoreline that lags 4 cells costs 4 dx tan(beta) = 0.01 d, 11 % of R, so R/d within 12 % of the run-up law;
  the offshore profiles are smooth (width ~ 20 d / 400 cells), 5 % L2 against the analytic profiles;
* Thacker at dx = 0.04: the shoreline moves 2 sigma = 1 m per half period over 25 cells; a first-order
  moving shoreline damps the oscillation by O(dx): slope within 20 %, shoreline within 4 cells; the
  uniform current itself must not be damped by the convection (the face-flux form's drag u^2 dx |h''| / 2
  cost 11 % of the slope at this dx, the downstream-depth form 6.5 %): slope within 10 %;
* Monai with every second node (dx = 0.028 m, 1.9 cells per cm of gauge wave front): gauge peaks within the
  acceptance's 20 % and their timing within its 0.5 s.
"""
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from tisph import data
from tisph.cli import build_params
from tisph.swe.simulation import SWESimulation

pytestmark = pytest.mark.regression
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def run_case(module, out, **sets):
    import importlib
    cls = importlib.import_module(f"cases.{module}").CASE
    p = build_params(cls, [f"{k}={v}" for k, v in sets.items()])
    sim = SWESimulation(cls(p), out, quiet=True)
    return sim.run()


def test_lake_at_rest_1000_steps(tmp_out):
    res = run_case("swe_lake_at_rest", tmp_out)
    s = res.summary
    assert s["status"] == "ok" and s["steps"] == 1000
    m = s["metrics"]
    assert m["max_speed"] < 1e-10
    assert m["max_abs_eta_wet"] < 1e-12
    assert m["dry_fraction"] > 0.01                 # the islands are really dry
    with open(os.path.join(tmp_out, "summary.json")) as fh:
        on_disk = json.load(fh)
    for key in ("case", "status", "params", "steps", "t_end", "dt", "wall_time_s", "setup_s", "time_per_phase_s",
                "versions", "threads", "run", "metrics", "plots", "cell_updates_per_s", "grid"):
        assert key in on_disk, key
    assert set(on_disk["time_per_phase_s"]) == {"continuity", "momentum", "commit", "output", "other"}
    assert on_disk["cell_updates_per_s"] > 0
    for f in ("probes.csv", "maps.npz", "plots/max_eta.png", "plots/max_inundation_depth.png",
              "plots/arrival_time.png"):
        assert os.path.exists(os.path.join(tmp_out, f)), f
    maps = np.load(os.path.join(tmp_out, "maps.npz"))
    assert {"eta_max", "max_inundation_depth", "arrival_time", "depth", "x", "y"} <= set(maps.files)
    assert np.all(np.isnan(maps["arrival_time"]))   # nothing ever arrives on a lake at rest


def _need(dataset, name):
    try:
        data.path(dataset, name)
    except data.DataError as exc:
        pytest.skip(str(exc))


def test_plane_beach_coarse(tmp_out):
    _need("nthmp_bp01", "canonical_profiles.txt")
    res = run_case("swe_plane_beach", tmp_out, dx_over_d=0.05)
    s = res.summary
    assert s["status"] == "ok", s.get("reason")
    m = s["metrics"]
    assert m["runup_rel_error"] < 0.12
    assert m["profile_rel_l2"] < 0.05
    assert m["gauge_0.25_peak_rel_error"] < 0.05
    assert os.path.exists(os.path.join(tmp_out, "plots", "profiles_vs_bp1.png"))


def test_thacker_coarse(tmp_out):
    res = run_case("swe_thacker", tmp_out, dx=0.04)
    s = res.summary
    assert s["status"] == "ok", s.get("reason")
    m = s["metrics"]
    assert m["slope_rel_error"] < 0.1
    assert m["shoreline_error_cells"] <= 4
    # half a period earlier the plane is tilted the other way: a frozen state would read 2.0 there
    assert m["half_period"]["slope_rel_error"] < 0.2
    assert m["half_period"]["shoreline_error_cells"] <= 4
    assert m["volume_rel_change"] < 1e-3            # clipping of negative depths only


def test_okushiri_coarse_with_snapshots_and_record(tmp_out):
    _need("okushiri_monai", "Benchmark_2_Bathymetry.asc")
    res = run_case("swe_okushiri", tmp_out, coarsen=2, t_end=20.0, output_every=5.0, record_every=0.5)
    s = res.summary
    assert s["status"] == "ok", s.get("reason")
    m = s["metrics"]
    assert m["gauge_peak_rel_error"] <= 0.2
    assert m["gauge_peak_time_error"] <= 0.5
    import h5py
    with h5py.File(os.path.join(tmp_out, "snapshots", "swe_snapshots.h5")) as f:
        np.testing.assert_allclose(f["t"][:], [0, 5, 10, 15, 20], atol=1e-9)
        assert f["eta"].shape == (5, 122, 197)          # (t, y, x): x fastest
        eta_last = f["eta"][-1]
    np.testing.assert_allclose(eta_last, res.state["eta"].T, atol=1e-6)   # float32 copy of the final state
    import xml.etree.ElementTree as ET
    root = ET.parse(os.path.join(tmp_out, "snapshots", "swe_snapshots.xdmf")).getroot()
    grids = root.findall(".//Grid[@GridType='Uniform']")
    assert [float(g.find("Time").get("Value")) for g in grids] == pytest.approx([0, 5, 10, 15, 20])
    assert grids[0].find("Topology").get("Dimensions") == "122 197"
    from tisph.swe.inflow import InflowRecord
    with InflowRecord.open(os.path.join(tmp_out, "inflow_line.h5")) as r:
        assert len(r.times) == 41 and np.max(np.diff(r.s)) <= 0.01 + 1e-12
        assert np.all(r.depth > 0)
        assert r.at(17.0)["eta"].max() > 0.01       # the main wave crosses x = 4 m near t = 16-17 s
    with open(os.path.join(tmp_out, "probes.csv")) as fh:
        assert fh.readline().strip() == "t,ch5,ch7,ch9"


def _run(*args):
    return subprocess.run([sys.executable, os.path.join(ROOT, "scripts", "run.py"), *args], capture_output=True,
                          text=True, timeout=300, cwd=ROOT)


def test_run_py_runs_an_swe_case(tmp_path):
    out = str(tmp_path / "lake")
    r = _run("swe_lake_at_rest", "--t-end", "5", "--out", out, "--threads", "1")
    assert r.returncode == 0, r.stderr
    with open(os.path.join(out, "summary.json")) as fh:
        s = json.load(fh)
    assert s["case"] == "swe_lake_at_rest" and s["steps"] == 20 and s["threads"] == 1


@pytest.mark.parametrize("content, sets, words", [
    ("ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\nNODATA_value -9999\n1 -9999 1\n1 1 1\n", [],
     "no value"),
    ("0 0 1\n1 0 1\n3 0 1\n0 1 1\n1 1 1\n3 1 1\n", [], "inconsistent x spacing"),
    ("0 0 1\n1 0 1\n0 1 1\n1 1 1\n", ["--set", "x1=5"], "does not cover"),
    ("0 0 1\n1 0 1\n0 1 1\n1 1 1\n", ["--set", "z_positive=sideways"], "z_positive"),
])
def test_bad_bathymetry_exits_2(tmp_path, content, sets, words):
    ext = "asc" if content.startswith("ncols") else "xyz"
    f = tmp_path / f"b.{ext}"
    f.write_text(content)
    case = tmp_path / "mycase.py"
    case.write_text(f'''
from dataclasses import dataclass
import numpy as np
from tisph.swe.bathymetry import read
from tisph.swe.case import SWECase, SWEParams, SWEScene

@dataclass
class Params(SWEParams):
    x1: float = 0.0
    z_positive: str = "down"

class BadGrid(SWECase):
    name = "bad_grid"
    Params = Params
    def build(self):
        p = self.params
        crop = (0.0, p.x1, 0.0, 1.0) if p.x1 > 0 else None
        b = read({str(f)!r}, z_positive=p.z_positive, crop=crop)
        return SWEScene(0.0, 0.0, b.dx, b.dy, b.depth)

CASE = BadGrid
''')
    r = _run(str(case), "--out", str(tmp_path / "o"), *sets)
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert "Traceback" not in r.stderr and words in r.stderr


def test_list_shows_the_swe_cases_with_their_titles():
    r = _run("--list")
    assert r.returncode == 0
    lines = {ln.split()[0]: ln for ln in r.stdout.splitlines() if ln.strip()}
    for name, word in (("swe_lake_at_rest", "Lake at rest"), ("swe_plane_beach", "plane beach"),
                       ("swe_thacker", "paraboloid"), ("swe_okushiri", "Monai")):
        assert word in lines[name]
