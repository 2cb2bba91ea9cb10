"""Acceptance for the multi-level Monai run-up at d0 = 0.015 (slow: about 25 min on one core).

The chain's bounds (docs/validation/monai_multilevel.md) at the finest spacing whose run fits the validation
tier: ch7 and ch9 peaks within 15 % of the lab, the run-up at p2 and p3 within 15 %, no fluid inside the ground
or lost, and the zone's volume within 3 % of its initial volume plus the Level-0 flux integral, measured
against the event's largest volume. Printed, not bounded here: the peak times (0.47-0.52 s against 0.5 s at
this spacing), the run-up at p1 (not reached: the gully is 2-3 d0 wide) and the worst relative volume error
(before the wave, where the zone holds least water; the page says why).
"""
import json
import os
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
pytestmark = pytest.mark.validation


def check(m):
    """The bounded figures of a run's metrics; a list of the ones that fail."""
    bad = []
    for k, bound in (("ch7_peak_rel_error", 0.15), ("ch9_peak_rel_error", 0.15), ("runup_rel_error_p2", 0.15),
                     ("runup_rel_error_p3", 0.15), ("volume_balance_event_rel_error", 0.03)):
        if m.get(k) is None or not m[k] <= bound:
            bad.append(f"{k} = {m.get(k)} (bound {bound})")
    for k in ("n_penetrated", "n_lost"):
        if m.get(k) != 0:
            bad.append(f"{k} = {m.get(k)} (bound 0)")
    return bad


def test_monai_multilevel_at_d0_0015(tmp_path):
    out = tmp_path / "monai"
    r = subprocess.run([sys.executable, os.path.join(ROOT, "scripts", "run.py"), "monai_multilevel", "--d0", "0.015",
                        "--threads", "1", "--quiet", "--out", str(out)], capture_output=True, text=True, cwd=ROOT)
    with open(out / "summary.json") as fh:
        s = json.load(fh)
    assert r.returncode == 0, (s.get("reason"), r.stderr[-2000:])
    m = s["metrics"]
    print(f"peak times ch7 {m['ch7_peak_t_error']:.3f} s, ch9 {m['ch9_peak_t_error']:.3f} s; run-up p1 "
          f"{m['runup_p1_m']}; worst relative volume error {m['volume_balance_rel_error']:.3f}")
    assert not check(m), check(m)
