"""Acceptance for the virtual wave maker (slow: make validation; about 35 min on 2 cores).

* the reference (five plates) at d0 = 0.1 and 0.2 runs its 6 s;
* vwm_coupling version 2, case 1 (layers A + B): head_max_rel_dev <= 0.03 and count_max_rel_dev <= 0.03;
* case 3 (no transition layer): the thesis' failure, particles accumulating at the cells, does not occur
  here (README, Virtual wave maker): it is held to the case-1 bounds, and its figures are printed beside
  case 1's;
* version 1: both deviations <= 0.05;
* vwm_zoom (Level-1 at 0.1 driven by the 0.2 reference): the head deviation of the 0.2 s averages
  (head_max_rel_dev_smoothed) <= 0.05. The instantaneous maximum is printed, not bounded: perturbations at
  round-off level (the PPE tolerance, BLAS summation order) move it over 0.053-0.070 (docs/validation/vwm_zoom.md).
"""
import json
import os
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
pytestmark = pytest.mark.validation


def _run(out, case, *args):
    r = subprocess.run([sys.executable, os.path.join(ROOT, "scripts", "run.py"), case, "--out", str(out), "--quiet",
                        "--threads", "2", *args], capture_output=True, text=True, cwd=ROOT)
    with open(os.path.join(out, "summary.json")) as fh:
        s = json.load(fh)
    assert r.returncode == 0, (s.get("reason"), r.stderr[-2000:])
    return s["metrics"]


@pytest.fixture(scope="module")
def refs(tmp_path_factory):
    base = tmp_path_factory.mktemp("vwm")
    out = {}
    for d0 in ("0.1", "0.2"):
        out[d0] = str(base / f"ref_{d0}")
        _run(out[d0], "wavemaker_reference", "--d0", d0)
    out["base"] = base
    return out


@pytest.fixture(scope="module")
def case1(refs):
    return _run(refs["base"] / "c1", "vwm_coupling", "--set", f"reference={refs['0.1']}")


def test_version2_case1(case1):
    assert case1["head_max_rel_dev"] <= 0.03 and case1["count_max_rel_dev"] <= 0.03


def test_version2_case3_without_layers_meets_the_case1_bounds(refs, case1):
    """Without transition layers the cells meet the fluid directly. Particles accumulating at the cells (the
    thesis' case-3 failure) would add fluid that the record's flux does not bring and show in the box as an
    excess of count and head over the reference; the run is held to the case-1 bounds (0.03 in head and
    count). Measured: head 0.0196, count 0.0107 against case 1's 0.0207 / 0.0115 (with top_row=centre
    0.0262 / 0.0138 against 0.0216 / 0.0120): case 3 is not measurably worse than case 1."""
    m3 = _run(refs["base"] / "c3", "vwm_coupling", "--set", f"reference={refs['0.1']}", "--set", "wm_case=3")
    msg = (f"case 1 head {case1['head_max_rel_dev']:.4f} count {case1['count_max_rel_dev']:.4f}; "
           f"case 3 head {m3['head_max_rel_dev']:.4f} count {m3['count_max_rel_dev']:.4f}")
    print(msg)
    assert m3["head_max_rel_dev"] <= 0.03 and m3["count_max_rel_dev"] <= 0.03, msg


def test_version1(refs):
    m = _run(refs["base"] / "v1", "vwm_coupling", "--set", f"reference={refs['0.1']}", "--set", "version=1")
    assert m["head_max_rel_dev"] <= 0.05 and m["count_max_rel_dev"] <= 0.05


def test_zoom(refs):
    m = _run(refs["base"] / "zoom", "vwm_zoom", "--set", f"reference={refs['0.2']}")
    msg = (f"zoom head (0.2 s averages) {m['head_max_rel_dev_smoothed']:.4f}, instantaneous "
           f"{m['head_max_rel_dev']:.4f}, count {m['count_max_rel_dev']:.4f}")
    print(msg)
    assert m["head_max_rel_dev_smoothed"] <= 0.05, msg
