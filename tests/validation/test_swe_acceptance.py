"""Level-0 acceptance at the default resolutions; slow: ``make validation``.

Each test asserts an acceptance bound. Where two references disagree (the plane beach's run-up law and its
lab value differ by 15 %), the run is held to the one that models the same physics (the law of the
frictionless shallow-water equations) and its place against the other is asserted from the physics.
"""
import math

import numpy as np
import pytest

from tisph import data
from tests.regression.test_swe_cases import run_case

pytestmark = pytest.mark.validation


def _need(dataset, name):
    try:
        data.path(dataset, name)
    except data.DataError as exc:
        pytest.skip(str(exc))


def test_lake_at_rest(tmp_out):
    m = run_case("swe_lake_at_rest", tmp_out).summary["metrics"]
    assert m["steps"] == 1000 and m["max_speed"] < 1e-10


def test_plane_beach_runup_law_and_profiles(tmp_out):
    _need("nthmp_bp01", "canonical_profiles.txt")
    res = run_case("swe_plane_beach", tmp_out)
    m = res.summary["metrics"]
    assert res.summary["status"] == "ok"
    assert m["runup_law_R_over_d"] == pytest.approx(0.0890, abs=5e-5)
    assert m["runup_rel_error"] <= 0.05
    assert m["profile_rel_l2"] <= 0.05


def test_plane_beach_runup_vs_lab(tmp_out):
    """The lab run-up at H/d = 0.019 (Lab_runup.txt, mean of the two runs: 0.077) lies 15 % below the run-up law
    (0.0890): the law solves the frictionless shallow-water equations, while in the tank friction (the bed and
    the thin run-up tongue) takes energy from the wave, which can only lower its run-up. The frictionless
    Level-0 run must therefore run up at least as high as the lab and stay within 5 % of the law (measured:
    R/d 0.0900, 1.1 % above the law and 16.9 % above the lab; the lab figure is printed and in the message)."""
    _need("nthmp_bp04", "Lab_runup.txt")
    m = run_case("swe_plane_beach", tmp_out).summary["metrics"]
    R, law, lab = m["runup_R_over_d"], m["runup_law_R_over_d"], m["runup_lab_R_over_d"]
    msg = f"R/d {R:.4f}, law {law:.4f}, lab {lab:.4f} ({100 * m['runup_lab_rel_error']:.1f} % from the lab)"
    print(msg)
    assert lab <= R <= 1.05 * law, msg


def test_thacker_one_period(tmp_out):
    m = run_case("swe_thacker", tmp_out).summary["metrics"]
    assert m["slope_rel_error"] <= 0.02
    assert m["shoreline_error_cells"] <= 2


def test_thacker_observed_order(tmp_path):
    """Observed order of eta_rel_l2 over dx = 0.04, 0.02, 0.01 (one period). A consistent first-order scheme
    with a moving shoreline gives an order between 0.5 and 1.5; the value goes to the closing note."""
    errs = {}
    for dx in (0.04, 0.02, 0.01):
        m = run_case("swe_thacker", str(tmp_path / f"dx{dx}"), dx=dx).summary["metrics"]
        errs[dx] = m["eta_rel_l2"]
    p1 = math.log(errs[0.04] / errs[0.02]) / math.log(2)
    p2 = math.log(errs[0.02] / errs[0.01]) / math.log(2)
    print(f"thacker eta_rel_l2 {errs}; observed order {p1:.2f}, {p2:.2f}")
    assert 0.5 < p1 < 1.5 and 0.5 < p2 < 1.5


def test_okushiri_monai(tmp_out):
    _need("okushiri_monai", "Benchmark_2_Bathymetry.asc")
    res = run_case("swe_okushiri", tmp_out)
    s = res.summary
    assert s["status"] == "ok", s.get("reason")
    m = s["metrics"]
    print({k: v for k, v in m.items() if k != "gauges"})
    assert m["gauge_peak_rel_error"] <= 0.2
    assert m["gauge_peak_time_error"] <= 0.5
    assert m["runup_rel_error"] <= 0.25
    assert np.hypot(m["runup_at"][0] - 5.1575, m["runup_at"][1] - 1.88) <= 0.1
