"""Every registered case runs a few steps at a coarse resolution through scripts/run.py (parameters from the
command line, the case's build, the run, metrics, plots and summary.json) and ends with status ok, finite
metrics and finite probe series.

The runs are short, a few steps each: Taichi's kernel compilation dominates. Each run is its own process, as
from the command line: a fresh process loads the kernels from Taichi's offline cache (about 10 s a case once
the cache is warm), while a second simulation built in one process compiles its kernels anew (about 90 s a
case on one thread). vwm_coupling and vwm_zoom read
the record of a wavemaker_reference run; one coarse, short reference at d0 = 0.2 (a module fixture, also
the wavemaker_reference row) drives both: vwm_coupling at the same d0, vwm_zoom at d0 = 0.1 (zoom 2).
A case whose reference data are not installed is skipped with the data registry's sentence.
"""
import csv
import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest

from tisph.registry import builtin_cases

pytestmark = pytest.mark.regression
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
RUN = os.path.join(ROOT, "scripts", "run.py")

REF_D0 = "0.2"
# command-line arguments per case: coarse d0 (a lattice the case accepts) and an end time of a few steps
ARGS = {
    "hydrostatic": ["--d0", "0.04", "--t-end", "0.003"],                 # dt 1e-3
    "hydrostatic_objects": ["--d0", "0.025", "--t-end", "0.003"],        # 8 d0 across, dt 1e-3
    "bunny_static": ["--d0", "0.025", "--t-end", "0.003"],               # 12 x 12 x 10 d0
    "bunny_gates": ["--d0", "0.02", "--t-end", "0.003", "--set", "average_window=0.002"],   # dt 0.05 d0 = 1e-3
    "dambreak_lobovsky": ["--d0", "0.03", "--t-end", "0.007"],           # dt 0.075 d0 = 2.25e-3
    "sloshing": ["--d0", "0.02", "--t-end", "0.003", "--set", "W=0.06", "--set", "H=0.16",
                 "--set", "gauge_x=0.06"],                               # 8 d0 deep, dt 1e-3
    "vwm_channel": ["--d0", "0.05", "--t-end", "0.003"],                 # 4 d0 deep, dt 1e-3
    "wavemaker_reference": ["--d0", REF_D0, "--t-end", "0.06"],          # dt 0.01; record every 0.02 s
    "vwm_coupling": ["--d0", REF_D0, "--t-end", "0.03"],                 # reads the reference (below)
    "vwm_zoom": ["--d0", "0.1", "--t-end", "0.015"],                     # dt 5e-3; the 0.2 record, zoom 2
    "monai_multilevel": ["--d0", "0.02", "--t-end", "0.003", "--set", "t_start=0.2", "--set", "level0_coarsen=4",
                         "--set", "probe_every=0.001"],               # Level-0 to 0.203 s, then 3 steps
    "swe_lake_at_rest": ["--t-end", "1.0"],                              # dt 0.25 s
    "swe_plane_beach": ["--set", "dx_over_d=0.05", "--t-end", "0.1"],
    "swe_thacker": ["--set", "dx=0.04", "--t-end", "0.05"],
    "swe_okushiri": ["--set", "coarsen=4", "--t-end", "0.2"],
}
NEEDS_REFERENCE = ("vwm_coupling", "vwm_zoom")
# metrics that are NaN by definition after a few steps: the run-up point's coordinates while no land cell
# near the observed run-up point has been wetted
NAN_ALLOWED = {"swe_okushiri": {"runup_at"}}
# probe columns that are NaN by definition while no fluid is there: a run-up probe before the water reaches it
NAN_PROBE_PREFIX = {"monai_multilevel": "runup_"}
MISSING_DATA = ("is missing under", "reference data folder not found")


def _run(case, out, extra=()):
    """scripts/run.py on one thread; returns (exit status, stderr)."""
    r = subprocess.run([sys.executable, RUN, case, *ARGS[case], *extra, "--out", str(out), "--quiet",
                        "--threads", "1"], capture_output=True, text=True, timeout=900, cwd=ROOT)
    return r.returncode, r.stderr


def _bad_numbers(value, path=""):
    """Paths of the non-finite numbers in a metrics value (dicts and lists searched; None, strings and
    booleans are not numbers)."""
    if isinstance(value, dict):
        return [b for k, v in value.items() for b in _bad_numbers(v, f"{path}.{k}" if path else str(k))]
    if isinstance(value, (list, tuple)):
        return [b for i, v in enumerate(value) for b in _bad_numbers(v, f"{path}[{i}]")]
    if isinstance(value, (int, float)) and not isinstance(value, bool) and not math.isfinite(value):
        return [path]
    return []


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Run folders by case, filled on first use; the reference first for the cases that read its record."""
    base = tmp_path_factory.mktemp("smoke")
    done = {}

    def get(case):
        if case not in done:
            extra = []
            if case in NEEDS_REFERENCE:
                rc, err, ref = get("wavemaker_reference")
                if rc != 0:
                    pytest.fail(f"the wavemaker_reference run that {case} reads failed: {err[-1500:]}")
                extra = ["--set", f"reference={ref}"]
            out = base / case
            rc, err = _run(case, out, extra)
            done[case] = (rc, err, str(out))
        return done[case]
    return get


def test_every_registered_case_has_smoke_arguments():
    missing = sorted(set(builtin_cases()) - set(ARGS))
    assert not missing, f"add coarse, short arguments for {missing} to ARGS"


@pytest.mark.parametrize("case", sorted(builtin_cases()))
def test_case_runs_a_few_steps(runs, case):
    if case not in ARGS:
        pytest.skip("no smoke arguments (test_every_registered_case_has_smoke_arguments fails)")
    rc, err, out = runs(case)
    if rc == 2 and any(w in err for w in MISSING_DATA):
        pytest.skip(err.strip().splitlines()[-1])
    assert rc == 0, err[-2000:]
    with open(os.path.join(out, "summary.json")) as fh:
        s = json.load(fh)
    assert s["status"] == "ok", s.get("reason")
    assert s["case"] == case and s["steps"] > 0
    m = dict(s["metrics"])
    for k in NAN_ALLOWED.get(case, ()):
        m.pop(k, None)
    bad = _bad_numbers(m)
    assert not bad, {k: s["metrics"].get(k.split(".")[0].split("[")[0]) for k in bad}
    with open(os.path.join(out, "probes.csv")) as fh:
        rows = list(csv.reader(fh))
    assert len(rows) > 2, "probes.csv holds no samples"
    values = np.array([[float(v) for v in r] for r in rows[1:]])
    bad_cols = [rows[0][j] for j in range(values.shape[1]) if not np.isfinite(values[:, j]).all()
                and not rows[0][j].startswith(NAN_PROBE_PREFIX.get(case, "\0"))]
    assert not bad_cols, f"non-finite probe columns: {bad_cols}"
