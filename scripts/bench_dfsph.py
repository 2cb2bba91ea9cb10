"""Side-by-side speed: the tisph dam break against SPlisHSPlasH's DFSPH on the same tank, column and fluid
particle count, on this machine, in one invocation.

    python scripts/bench_dfsph.py --splash-python /path/to/venv/bin/python [--d0 0.01] [--t-end 0.4]
                                  [--threads 2] [--ranks 1 2] [--out DIR] [--tisph-args "-ksp_rtol 1e-5"]
                                  [--variant "jacobi=-pc_type jacobi -ksp_rtol 1e-8" ...]

SPlisHSPlasH (pip ``pysplishsplash``) lives in its own virtual environment, given by ``--splash-python``
(``python -m venv V && V/bin/pip install pysplishsplash``). On Debian 12 its wheel crashes at import unless
Debian's ``libGLdispatch.so.0`` is preloaded; the script sets LD_PRELOAD when that library exists.

Both codes simulate the Lobovsky tank (1.61 x 0.15 x 0.6 m) with the 0.6 x 0.15 x 0.3 m water column from
t = 0 to ``--t-end`` (the collapse and, from 0.45 s, the impact). tisph runs ``dambreak_lobovsky`` as it is
(gate lifted at 3.46 m/s, LES, wall friction, SGFGP walls of 3 layers, PETSc CG/ICC(0), dt = 0.075 d0 shortened at
Courant 0.3), once per ``--ranks`` count (more than one: ``mpirun -n R``, the PPE solved on R ranks, the
particles on rank 0 with ``--threads`` threads); DFSPH runs
with the settings of SPlisHSPlasH's own dam-break scenes (volume-map boundaries, CFL-adapted dt up to 5 ms,
density error 0.05 %, divergence error 0.1 %), a particle radius chosen so that its fluid count matches
tisph's within 1 %, and no gate. The quantity compared is wall time per simulated second; also printed:
particle-steps per second and steps. Writes ``bench_dfsph.json`` and ``bench_dfsph.md`` to ``--out``.
"""
import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
GLDISPATCH = "/usr/lib/x86_64-linux-gnu/libGLdispatch.so.0"


def splash_env():
    """The environment for SPlisHSPlasH's python: Debian's libGLdispatch preloaded when it exists."""
    env = dict(os.environ)
    if os.path.exists(GLDISPATCH):
        env["LD_PRELOAD"] = GLDISPATCH
    return env

SPLASH_DRIVER = r"""
import sys, time
import pysplishsplash as sph
base = sph.Exec.SimulatorBase()
t0 = time.perf_counter()
base.init(["bench", "--no-gui", "--no-cache", "--output-dir", sys.argv[2], sys.argv[1]], "bench")
t1 = time.perf_counter()
base.run()
t2 = time.perf_counter()
print("BENCH init_s %.6f run_s %.6f" % (t1 - t0, t2 - t1), flush=True)
"""


def splash_scene(box_obj, radius, t_end, tank=(1.61, 0.15, 0.6), column=(0.6, 0.15, 0.3), rho0=997.0,
                 nu=8.9e-7):
    L, W, H = tank
    return {
        "Configuration": {
            "particleRadius": radius, "simulationMethod": 4, "gravitation": [0, 0, -9.81],
            "timeStepSize": 0.001, "cflMethod": 1, "cflFactor": 1, "cflMaxTimeStepSize": 0.005,
            "boundaryHandlingMethod": 2, "stopAt": t_end, "enablePartioExport": False, "enableVTKExport": False,
            "DFSPH": {"minIterations": 2, "maxIterations": 100, "maxError": 0.05, "maxIterationsV": 100,
                      "maxErrorV": 0.1, "enableDivergenceSolver": True},
        },
        "Materials": [{"id": "Fluid", "density0": rho0, "viscosityMethod": 1,
                       "Standard viscosity": {"viscosity": nu}}],
        "RigidBodies": [{
            "geometryFile": box_obj, "translation": [L / 2, W / 2, H / 2], "scale": [L, W, H],
            "isDynamic": False, "isWall": True, "mapInvert": True, "mapThickness": 0.0,
            "mapResolution": [max(8, int(round(L / (4 * radius)))), max(8, int(round(W / (4 * radius)))),
                              max(8, int(round(H / (4 * radius))))],
        }],
        "FluidBlocks": [{"denseMode": 0, "start": [0.0, 0.0, 0.0], "end": list(column)}],
    }


def run_splash(py, out, box_obj, radius, t_end):
    os.makedirs(out, exist_ok=True)
    path = os.path.join(out, "dfsph_scene.json")
    with open(path, "w") as f:
        json.dump(splash_scene(box_obj, radius, t_end), f, indent=1)
    t0 = time.perf_counter()
    r = subprocess.run([py, "-c", SPLASH_DRIVER, path, os.path.join(out, "dfsph_out")], capture_output=True,
                       text=True, env=splash_env())
    wall = time.perf_counter() - t0
    log = r.stdout + r.stderr
    with open(os.path.join(out, "dfsph.log"), "w") as f:
        f.write(log)
    m = re.search(r"BENCH init_s ([\d.]+) run_s ([\d.]+)", log)
    n = re.search(r"Number of fluid particles: (\d+)", log)
    dt = re.search(r"Average number: Time step size: ([\d.eE+-]+)", log)
    if not (m and n):
        raise RuntimeError(f"SPlisHSPlasH did not finish (exit {r.returncode}); see {out}/dfsph.log")
    steps = t_end / float(dt.group(1)) if dt else float("nan")
    return {"code": "SPlisHSPlasH DFSPH", "fluid_particles": int(n.group(1)), "t_end": t_end,
            "run_s": float(m.group(2)), "init_s": float(m.group(1)), "process_s": wall, "steps": steps,
            "mean_dt": float(dt.group(1)) if dt else None, "radius": radius}


def mpirun_prefix(ranks):
    """The launcher for ``ranks`` MPI processes ([] for one); root may run OpenMPI with its two variables."""
    if ranks <= 1:
        return []
    os.environ.setdefault("OMPI_ALLOW_RUN_AS_ROOT", "1")
    os.environ.setdefault("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
    return ["mpirun", "--oversubscribe", "-n", str(ranks)]


def run_tisph(d0, t_end, threads, out, extra=(), ranks=1):
    r = subprocess.run([*mpirun_prefix(ranks), sys.executable, os.path.join(ROOT, "scripts", "run.py"),
                        "dambreak_lobovsky", "--d0", str(d0),
                        "--set", f"t_end={t_end}", "--threads", str(threads), "--quiet", "--out", out, *extra],
                       capture_output=True, text=True, cwd=ROOT)
    try:
        with open(os.path.join(out, "summary.json")) as f:
            s = json.load(f)
    except OSError:
        raise RuntimeError(f"tisph did not write a summary (exit {r.returncode}): {r.stderr[-500:]}")
    if s["status"] != "ok":
        raise RuntimeError(f"tisph run {s['status']}: {s.get('reason')}")
    loop = sum(s["time_per_phase_s"].values())
    return {"code": "tisph ISPH", "fluid_particles": int(s["n_fluid"]), "wall_particles": int(s["n_wall"]),
            "t_end": float(s["t_end"]), "run_s": loop, "init_s": float(s.get("setup_s", 0.0)),
            "process_s": float(s["wall_time_s"]), "steps": int(s["steps"]), "mean_dt": float(s["dt"]),
            "time_per_phase_s": s["time_per_phase_s"], "ksp_mean_its": s.get("ksp", {}).get("iterations_mean")}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--splash-python", required=True, help="python of a venv with pysplishsplash")
    ap.add_argument("--d0", type=float, default=0.01)
    ap.add_argument("--t-end", type=float, default=0.4)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--ranks", type=int, nargs="+", default=[1], help="MPI ranks of tisph's PPE solve: one run "
                    "per count (the first gives the headline ratio)")
    ap.add_argument("--out", default=os.path.join("runs", "bench_dfsph"))
    ap.add_argument("--tisph-args", default="", help="extra scripts/run.py arguments for tisph, e.g. PETSc "
                    "options: \"-ksp_rtol 1e-5\"")
    ap.add_argument("--variant", action="append", default=[], metavar="NAME=ARGS",
                    help="also time tisph with these scripts/run.py arguments (repeatable), e.g. "
                    "\"jacobi=-pc_type jacobi -ksp_rtol 1e-8\"; every variant runs in the same invocation")
    a = ap.parse_args(argv)
    if not os.path.isfile(a.splash_python):
        print(f"error: --splash-python {a.splash_python} does not exist", file=sys.stderr)
        return 2
    if not (a.d0 > 0 and a.t_end > 0 and a.threads >= 1 and min(a.ranks) >= 1):
        print("error: --d0 and --t-end must be positive, --threads and --ranks at least 1", file=sys.stderr)
        return 2
    if max(a.ranks) > 1 and not shutil.which("mpirun"):
        print("error: --ranks above 1 needs mpirun (Debian: openmpi-bin)", file=sys.stderr)
        return 2
    probe = subprocess.run([a.splash_python, "-c", "import pysplishsplash, sys; print(sys.prefix)"],
                           capture_output=True, text=True, env=splash_env())
    if probe.returncode != 0:
        last = (probe.stderr.strip().splitlines() or ["no output"])[-1]
        print(f"error: {a.splash_python} cannot import pysplishsplash ({last})", file=sys.stderr)
        return 2
    box = os.path.join(probe.stdout.strip().splitlines()[-1], "bin", "data", "models", "UnitBox.obj")
    if not os.path.isfile(box):
        print(f"error: SPlisHSPlasH's UnitBox.obj not found at {box}", file=sys.stderr)
        return 2
    os.makedirs(a.out, exist_ok=True)
    os.environ["OMP_NUM_THREADS"] = str(a.threads)
    variants = [("tisph", a.tisph_args)]
    for v in a.variant:
        name, sep, args = v.partition("=")
        if not sep or not name.strip():
            print(f"error: --variant {v!r} must be NAME=ARGS", file=sys.stderr)
            return 2
        variants.append((name.strip(), args))
    runs = []
    for ranks in a.ranks:
        for name, args in variants:
            label = name if ranks == 1 else f"{ranks} ranks" if name == "tisph" else f"{name}, {ranks} ranks"
            print(f"tisph ({label}) dambreak_lobovsky d0 = {a.d0}, t = 0..{a.t_end} s, {a.threads} threads ...",
                  flush=True)
            tag = name if ranks == 1 else f"{name}_r{ranks}"
            r = run_tisph(a.d0, a.t_end, a.threads, os.path.join(a.out, f"tisph_{tag}"), args.split(), ranks)
            r["code"] = f"tisph ISPH ({label})" if label != "tisph" else "tisph ISPH"
            r["args"] = args
            r["ranks"] = ranks
            runs.append(r)
    ours = runs[0]
    # DFSPH's block fill (denseMode 0) puts (n - 1) particles on n spacings: match tisph's fluid count on
    # runs of one step (the fill is a lattice, so the count moves in steps: keep the closest of a few radii),
    # then one timed run
    radius, best = 0.5 * a.d0, None
    for _ in range(4):
        n = run_splash(a.splash_python, os.path.join(a.out, "dfsph"), box, radius, 1e-3)["fluid_particles"]
        ratio = n / ours["fluid_particles"]
        if best is None or abs(ratio - 1.0) < abs(best[1] / ours["fluid_particles"] - 1.0):
            best = (radius, n)
        if abs(ratio - 1.0) <= 0.01:
            break
        radius *= ratio ** (1.0 / 3.0)
    radius = best[0]
    print(f"DFSPH particle radius {radius:.5g} m ({best[1]} fluid particles) ...", flush=True)
    theirs = run_splash(a.splash_python, os.path.join(a.out, "dfsph"), box, radius, a.t_end)
    rows = []
    for r in (*runs, theirs):
        r["wall_s_per_simulated_s"] = r["run_s"] / r["t_end"]
        r["particle_steps_per_s"] = r["fluid_particles"] * r["steps"] / r["run_s"]
        rows.append(r)
    for r in runs:
        r["over_dfsph"] = r["wall_s_per_simulated_s"] / theirs["wall_s_per_simulated_s"]
    res = {"threads": a.threads, "d0": a.d0, "t_end": a.t_end, "rows": rows,
           "tisph_over_dfsph_wall_per_simulated_s": ours["over_dfsph"]}
    with open(os.path.join(a.out, "bench_dfsph.json"), "w") as f:
        json.dump(res, f, indent=1)
    lines = ["| code | fluid particles | steps | mean dt (s) | loop wall (s) | wall s per simulated s | "
             "particle-steps/s | / DFSPH | KSP its |", "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        its = r.get("ksp_mean_its")
        lines.append(f"| {r['code']} | {r['fluid_particles']} | {r['steps']:.0f} | {r['mean_dt']:.3g} | "
                     f"{r['run_s']:.1f} | {r['wall_s_per_simulated_s']:.0f} | {r['particle_steps_per_s']:.3g} | "
                     f"{r['over_dfsph']:.2f} | {'' if its is None else f'{its:.1f}'} |" if "over_dfsph" in r else
                     f"| {r['code']} | {r['fluid_particles']} | {r['steps']:.0f} | {r['mean_dt']:.3g} | "
                     f"{r['run_s']:.1f} | {r['wall_s_per_simulated_s']:.0f} | {r['particle_steps_per_s']:.3g} | | |")
    lines.append("")
    lines.append(f"tisph / DFSPH wall time per simulated second: "
                 f"{res['tisph_over_dfsph_wall_per_simulated_s']:.2f} ({a.threads} threads, t = 0..{a.t_end} s)")
    for r in runs:
        tot = sum(r["time_per_phase_s"].values())
        lines.append(f"{r['code']} phases: " + ", ".join(f"{k} {100 * v / tot:.0f} %" for k, v in
                                                         r["time_per_phase_s"].items() if v > 0))
    text = "\n".join(lines)
    with open(os.path.join(a.out, "bench_dfsph.md"), "w") as f:
        f.write(text + "\n")
    print(text)
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except RuntimeError as exc:          # a run that did not finish: say which and where its log is
        print(f"error: {exc}", file=sys.stderr)
        sys.exit(1)
