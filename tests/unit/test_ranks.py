"""The PPE solve over MPI ranks (tisph.ppe.ranks): the row blocks, the solve against a direct solve under
mpirun, and a run under mpirun that gives the one-process figures and stops cleanly on a user error."""
import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

from tisph.ppe.ranks import row_blocks

pytestmark = pytest.mark.unit
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def _mpirun(n, args, timeout=300):
    exe = shutil.which("mpirun")
    assert exe, "mpirun not found: scripts/setup_env.sh installs openmpi-bin"
    # a process that has initialised MPI as a singleton (any test that imported petsc4py) carries OMPI_* and
    # PMIX_* variables; an mpirun started with them takes itself for a child of that job and exits 1
    env = {k: v for k, v in os.environ.items() if not k.startswith(("OMPI_", "PMIX_"))}
    env.update(OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
               PYTHONPATH=ROOT + os.pathsep + os.environ.get("PYTHONPATH", ""))
    return subprocess.run([exe, "--oversubscribe", "-n", str(n), sys.executable, *args], capture_output=True,
                          text=True, cwd=ROOT, env=env, timeout=timeout)


def test_row_blocks_are_contiguous_and_balance_the_nonzeros():
    rng = np.random.default_rng(0)
    counts = rng.integers(20, 80, size=1000)
    indptr = np.concatenate([[0], np.cumsum(counts)])
    for size in (1, 2, 3, 7):
        split = row_blocks(indptr, size)
        assert split[0] == 0 and split[-1] == 1000 and np.all(np.diff(split) > 0)
        per_block = np.diff(indptr[split])
        assert per_block.max() - per_block.min() <= 2 * counts.max()
    assert list(row_blocks(np.array([0, 5]), 2)) == [0, 1, 1]    # more ranks than rows: empty blocks


@pytest.mark.parametrize("ranks", [2, 3])
def test_distributed_solve_matches_a_direct_solve(ranks):
    r = _mpirun(ranks, [os.path.join("tests", "unit", "mpi_solve_check.py")])
    assert r.returncode == 0, r.stderr[-2000:]
    out = json.loads(r.stdout.strip().splitlines()[-1])
    assert out["describe"]["mpi_ranks"] == ranks
    assert out["describe"]["pc_type"] == "bjacobi" and out["describe"]["sub_pc_type"] == "icc"
    for k in ("csr", "resized", "coo"):
        assert out[k]["ok"], (k, out[k])
        assert out[k]["err"] < 1e-7, (k, out[k])


def test_a_run_under_mpirun_gives_the_one_process_figures(tmp_path):
    common = ["scripts/run.py", "hydrostatic", "--d0", "0.04", "--t-end", "0.02", "--threads", "1", "--quiet"]
    one = subprocess.run([sys.executable, *common, "--out", str(tmp_path / "one")], capture_output=True,
                         text=True, cwd=ROOT, timeout=300)
    assert one.returncode == 0, one.stderr[-2000:]
    two = _mpirun(2, [*common, "--out", str(tmp_path / "two")])
    assert two.returncode == 0, two.stderr[-2000:]
    s1 = json.load(open(tmp_path / "one" / "summary.json"))
    s2 = json.load(open(tmp_path / "two" / "summary.json"))
    assert s1["ksp"]["mpi_ranks"] == 1 and s2["ksp"]["mpi_ranks"] == 2
    assert s2["steps"] == s1["steps"]
    # the solves agree to the solver's tolerance (rtol 1e-6): the bottom pressure to a few parts in 1e6
    p1, p2 = s1["metrics"]["p_bottom_probe_pa"], s2["metrics"]["p_bottom_probe_pa"]
    assert abs(p2 - p1) <= 1e-4 * abs(p1)
    assert s2["metrics"]["n_lost"] == 0


def test_a_user_error_under_mpirun_exits_2_without_hanging():
    r = _mpirun(2, ["scripts/run.py", "hydrostatic", "--set", "no_such_parameter=1"], timeout=120)
    assert r.returncode == 2
    assert r.stderr.count("error: --set no_such_parameter") == 1
