"""A case that reads another run's output lists it in ``prerequisites()``: scripts/run.py makes that run
first, reuses it when a finished run with the same parameters (fingerprint) is in its folder, and makes it
again when they differ. The case here is a user's file outside the repository whose prerequisite is a short
Level-0 run (swe_lake_at_rest)."""
import json
import os
import subprocess
import sys

import pytest

pytestmark = pytest.mark.regression
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
RUN = os.path.join(ROOT, "scripts", "run.py")

CASE = '''
from dataclasses import dataclass
from cases.hydrostatic import Hydrostatic, Params as HP
from tisph.chain import Prerequisite


@dataclass
class Params(HP):
    ref: str = ""
    lake_t_end: float = 1.0


class Chained(Hydrostatic):
    name = "chained"
    Params = Params

    def prerequisites(self):
        return [Prerequisite("swe_lake_at_rest", self.params.ref, {"t_end": self.params.lake_t_end})]


CASE = Chained
'''


def _run(f, out, *extra):
    r = subprocess.run([sys.executable, RUN, str(f), "--d0", "0.04", "--t-end", "0.003", "--out", str(out),
                        "--threads", "1", *extra], capture_output=True, text=True, timeout=900, cwd=ROOT)
    assert r.returncode == 0, r.stderr[-2000:]
    return r.stderr


def _summary(folder):
    with open(os.path.join(folder, "summary.json")) as fh:
        return json.load(fh)


def test_prerequisite_is_made_then_reused_then_remade_when_its_parameters_change(tmp_path):
    f = tmp_path / "chained.py"
    f.write_text(CASE)
    ref = tmp_path / "lake"
    err = _run(f, tmp_path / "a", "--set", f"ref={ref}")
    s = _summary(ref)
    assert "needed first" in err and s["status"] == "ok" and s["case"] == "swe_lake_at_rest"
    assert s["params"]["t_end"] == 1.0 and len(s["fingerprint"]) == 16
    mtime = os.path.getmtime(ref / "summary.json")
    err = _run(f, tmp_path / "b", "--set", f"ref={ref}")
    assert "reusing" in err and os.path.getmtime(ref / "summary.json") == mtime
    assert _summary(tmp_path / "b")["status"] == "ok"
    err = _run(f, tmp_path / "c", "--set", f"ref={ref}", "--set", "lake_t_end=2.0")
    s2 = _summary(ref)
    assert "needed first" in err and s2["params"]["t_end"] == 2.0 and s2["fingerprint"] != s["fingerprint"]


def test_a_failed_prerequisite_stops_the_chain_with_exit_status_1(tmp_path):
    """A Level-0 run that stops (here its Courant guard set absurdly low) is a failed run, not a user mistake:
    one sentence naming it and its summary, exit status 1, and the case itself is not run."""
    f = tmp_path / "chained.py"
    f.write_text(CASE.replace('{"t_end": self.params.lake_t_end}', '{"t_end": 1.0, "courant_max": 1e-9}'))
    r = subprocess.run([sys.executable, RUN, str(f), "--d0", "0.04", "--t-end", "0.003", "--out", str(tmp_path / "a"),
                        "--threads", "1", "--set", f"ref={tmp_path / 'lake'}"], capture_output=True, text=True,
                       timeout=900, cwd=ROOT)
    assert r.returncode == 1 and "the swe_lake_at_rest run this case needs failed" in r.stderr
    assert "Traceback" not in r.stderr and not os.path.exists(tmp_path / "a" / "summary.json")


def test_the_coupled_wave_maker_cases_ask_for_their_reference():
    """vwm_coupling and vwm_zoom without --set reference ask for the wavemaker_reference run at zoom x d0 in
    runs/wavemaker_reference_<D>; with it they ask for nothing and a missing record is one sentence."""
    from cases.vwm_coupling import VWMCoupling
    from cases.vwm_zoom import VWMZoom
    (pre,) = VWMZoom(VWMZoom.Params()).prerequisites()
    assert (pre.case, pre.out, pre.params) == ("wavemaker_reference", os.path.join("runs", "wavemaker_reference_0.2"),
                                               {"d0": 0.2})
    (pre,) = VWMCoupling(VWMCoupling.Params(t_end=8.0)).prerequisites()
    assert pre.params == {"d0": 0.1, "t_end": 8.0} and pre.out == os.path.join("runs", "wavemaker_reference_0.1")
    p = VWMCoupling.Params(reference="/nonexistent")
    assert VWMCoupling(p).prerequisites() == []
    assert any("reference record" in e for e in p.validate())
