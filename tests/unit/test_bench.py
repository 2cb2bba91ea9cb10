"""scripts/bench.py: the throughput table for any case (phase shares, SpMV bandwidth, memory per particle,
the growth of the cost with N) and the memory-bandwidth measurement; user mistakes exit 2."""
import json
import os
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BENCH = os.path.join(ROOT, "scripts", "bench.py")

pytestmark = pytest.mark.unit


def _bench(*args, timeout=600):
    return subprocess.run([sys.executable, BENCH, *args], capture_output=True, text=True, timeout=timeout, cwd=ROOT)


@pytest.mark.parametrize("args, words", [
    (["no_such_case"], "unknown case"),
    (["hydrostatic", "--steps", "0"], "--steps"),
    (["hydrostatic", "--set", "bogus=1"], "unknown parameter"),
])
def test_bad_input_exits_2(args, words):
    r = _bench(*args, timeout=120)
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert words in r.stderr and "Traceback" not in r.stderr


def test_two_resolutions_report_phases_spmv_memory_and_growth(tmp_path):
    out = tmp_path / "b.json"
    r = _bench("hydrostatic", "--d0", "0.05", "0.04", "--steps", "2", "--threads", "1", "--json", str(out))
    assert r.returncode == 0, r.stderr[-2000:]
    assert "cost per step ~ N^" in r.stdout
    rows = json.loads(out.read_text())["rows"]
    assert [r_["d0"] for r_ in rows] == [0.05, 0.04]
    for row in rows:
        assert row["fluid"] < row["particles"]
        assert abs(sum(row["share_percent"].values()) - 100.0) < 1e-6
        assert row["spmv_GB_s"] > 0 and row["ksp_iterations"] >= 1
        # the particle properties alone are 192 B (4 vectors, 4 scalars, 7 integers, 3 scratch fields)
        owners = row["bytes_per_particle_by_owner"]
        assert owners["ps"] == pytest.approx(192.0, rel=1e-3)
        assert row["bytes_per_particle"] > owners["ps"] + owners["grid"]


def test_stream_reports_bandwidth():
    r = _bench("stream", "--threads", "1", "--mb", "30", timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    line = [ln for ln in r.stdout.splitlines() if ln.split() and ln.split()[0] == "1"][0].split()
    assert all(float(v) > 0.1 for v in line[1:5])
