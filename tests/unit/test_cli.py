"""run.py: user mistakes exit with status 2 and one sentence, never a traceback."""
import json
import os
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
RUN = os.path.join(ROOT, "scripts", "run.py")

pytestmark = pytest.mark.unit


def _run(*args, timeout=120):
    return subprocess.run([sys.executable, RUN, *args], capture_output=True, text=True, timeout=timeout,
                          cwd=ROOT)


@pytest.mark.parametrize("args, words", [
    (["nonexistent_case"], "unknown case"),
    (["hydrostatic", "--set", "bogus=1"], "unknown parameter"),
    (["hydrostatic", "--set", "alpha=abc"], "expected a number"),
    (["hydrostatic", "--set", "alpha"], "NAME=VALUE"),
    (["hydrostatic", "--d0", "-1"], "d0 must be positive"),
    (["hydrostatic", "--d0", "0.03"], "multiple of d0"),
    (["hydrostatic", "--set", "wall_velocity=sticky"], "slip or no_slip"),
    (["hydrostatic", "--set", "wall_divergence=both"], "wall_divergence must be"),
    (["hydrostatic", "--set", "collision_distance=1.5"], "collision_distance must lie in [0, 1)"),
    (["hydrostatic", "--set", "collision_distance=-0.1"], "collision_distance must lie in [0, 1)"),
    (["hydrostatic", "--set", "shifting=-1"], "shifting (the shifting coefficient A) must lie in [0, 10]"),
    (["hydrostatic", "--set", "courant_max=0"], "courant_max must be positive"),
    (["hydrostatic", "--set", "shifting=20"], "shifting (the shifting coefficient A) must lie in [0, 10]"),
    (["hydrostatic", "--set", "shifting_max=0"], "shifting_max must lie in (0, 0.5]"),
    (["hydrostatic", "--set", "courant_target=0.6"], "courant_target must lie in [0, courant_max"),
    (["vwm_channel", "--set", "courant_target=0.2"], "not available with a wave maker"),
    (["vwm_channel", "--set", "version=1", "--set", "layer_i=both"], "layer_i must be dirichlet or overwrite"),
    (["vwm_channel", "--set", "version=1", "--set", "layer_shifting=-1"], "(case parameter layer_shifting) must lie"),
    (["swe_lake_at_rest", "--set", "convection_depth=both"], "convection_depth must be downstream or face"),
    (["vwm_coupling", "--set", "level0_xi=abc"], "level0_xi must be auto or a number"),
    (["hydrostatic", "--set", "wall_friction=loglaw"], "wall_friction must be none or werner_wengle"),
    (["hydrostatic", "--set", "wall_friction=werner_wengle", "--set", "wall_velocity=no_slip"],
     "wall_friction needs wall_velocity = slip"),
    (["hydrostatic", "--d00", "0.1"], "unknown option --d00"),
    (["hydrostatic", "-options_file", "solvers/nope.opts"], "no such file"),
    (["no/such/file.py"], "does not exist"),
    ([], "no case given"),
    (["hydrostatic", "--threads", "0"], "--threads"),
    (["hydrostatic", "--d0", "x"], "invalid float"),
    (["hydrostatic", "--set", "max_neighbors=20"], "max_neighbors must be 0 (automatic) or at least"),
])
def test_bad_input_exits_2_without_traceback(args, words):
    r = _run(*args)
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert "Traceback" not in r.stderr
    assert words in r.stderr


def test_bad_petsc_type_exits_2(tmp_path):
    r = _run("hydrostatic", "--d0", "0.05", "--t-end", "0.001", "--out", str(tmp_path / "o"),
             "-ksp_type", "not_a_ksp")
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert "Traceback" not in r.stderr and "PETSc" in r.stderr


def test_broken_user_case_file(tmp_path):
    f = tmp_path / "mycase.py"
    f.write_text("import numpy as np\nraise RuntimeError('oops')\n")
    r = _run(str(f))
    assert r.returncode == 2 and "failed to import" in r.stderr and "Traceback" not in r.stderr


def test_user_case_file_outside_the_repository_runs(tmp_path):
    """A case file of one's own, in a folder outside the repository: its Params dataclass is built while the
    module is loaded from that file (the module must be registered for that), and the run writes its summary."""
    src = open(os.path.join(ROOT, "cases", "hydrostatic.py")).read()
    for old, new in (("class Hydrostatic(Case):", "class MyTank(Case):"), ('name = "hydrostatic"', 'name = "my_tank"'),
                     ("CASE = Hydrostatic", "CASE = MyTank")):
        assert src.count(old) == 1, old
        src = src.replace(old, new)
    folder = tmp_path / "mine"
    folder.mkdir()
    f = folder / "my_tank.py"
    f.write_text(src)
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, RUN, str(f), "--d0", "0.04", "--t-end", "0.01", "--out", str(out), "--quiet"],
                       capture_output=True, text=True, timeout=600, cwd=str(folder))
    assert r.returncode == 0, r.stderr[-2000:]
    with open(out / "summary.json") as fh:
        s = json.load(fh)
    assert s["case"] == "my_tank" and s["status"] == "ok" and s["steps"] == 10


def test_list():
    r = _run("--list")
    assert r.returncode == 0 and "hydrostatic" in r.stdout


def test_dfsph_benchmark_without_splishsplash_exits_2(tmp_path):
    """scripts/bench_dfsph.py needs a python with pysplishsplash: a missing one or one without the package is a
    one-line error, not a traceback (the benchmark itself runs by hand; README "Throughput")."""
    script = os.path.join(ROOT, "scripts", "bench_dfsph.py")
    for py in (str(tmp_path / "nope" / "python"), sys.executable):
        r = subprocess.run([sys.executable, script, "--splash-python", py, "--out", str(tmp_path / "o")],
                           capture_output=True, text=True, timeout=60)
        assert r.returncode == 2, (r.stdout, r.stderr)
        assert "Traceback" not in r.stderr and "error:" in r.stderr
