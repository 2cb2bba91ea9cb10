#!/usr/bin/env python
"""Speed against error: sweep resolution x solver variant x tolerance for one case.

    python scripts/convergence.py CASE --d0 0.02 0.01 [--variant "NAME: PETSc options" ...] [--rtol 1e-6 1e-8]
                                  [--set NAME=VALUE ...] [--t-end S] [--threads N] [--out DIR] [--metric NAME]
                                  [--resume] [--compare LABEL=SWEEP.csv ...] [--reference LABEL=SECONDS ...]

Each configuration is a separate ``scripts/run.py`` process (clean PETSc options), its summary.json is read
back, and the sweep writes into ``--out`` (default ``sweeps/CASE-<timestamp>``): ``sweep.csv`` (one row per
run: d0, variant, rtol, status, wall time, particle-steps/s, KSP iterations, every metric), ``sweep.md`` (a
markdown table) and ``speed_vs_error.png`` (the chosen error metric against wall time, one curve per
variant and tolerance). Default variant: ``default:`` (the code's solver defaults). ``--compare`` draws the
rows of another sweep's sweep.csv as one more curve (another commit of the code, say); ``--reference`` a
vertical line at a wall time (another code's run of the same scene).
``--resume`` keeps the runs of an earlier (interrupted) sweep in the same ``--out`` whose summary.json was
written by the same command line (stored as ``command.txt`` next to it) and runs only the missing ones.

A multi-level case (:mod:`tisph.multilevel`): its wall time is the chain's (Level-0 + Level-1), and
``--level0-set coarsen=1 coarsen=2 ...`` also runs its Level-0 case alone once per setting and puts the same
figures of Level-0 alone (its ``level0_`` metrics, at the same points over the same window) on the same plot:
which model the scene needs, and what the 3D level costs.
"""
import argparse
import csv
import datetime
import json
import os
import shlex
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("case")
    ap.add_argument("--d0", type=float, nargs="+", required=True)
    ap.add_argument("--variant", action="append", default=[], help='"NAME: PETSc options"')
    ap.add_argument("--rtol", type=float, nargs="+", default=[None])
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--t-end", type=float, dest="t_end")
    ap.add_argument("--threads", type=int)
    ap.add_argument("--out")
    ap.add_argument("--metric", help="error metric for the plot (default: the first metric ending in _error or _l2)")
    ap.add_argument("--compare", action="append", default=[], metavar="LABEL=SWEEP.csv",
                    help="also draw another sweep's rows (sweep.csv) as a curve")
    ap.add_argument("--reference", action="append", default=[], metavar="LABEL=SECONDS",
                    help="a vertical line at this wall time")
    ap.add_argument("--resume", action="store_true", help="reuse finished runs of the same command in --out")
    ap.add_argument("--level0-set", nargs="+", default=[], metavar="NAME=VALUE",
                    help="multi-level cases: also run the Level-0 case alone with each setting")
    args = ap.parse_args()
    variants = []
    refs, compare = [], []
    for spec, store in ((args.reference, refs), (args.compare, compare)):
        for v in spec:
            label, sep, val = v.rpartition("=")
            if not sep or not label:
                print(f"error: expected LABEL=VALUE (got {v!r})", file=sys.stderr)
                return 2
            store.append((label, val))
    try:
        refs = [(label, float(v)) for label, v in refs]
        compare = [(label, _read_csv(path)) for label, path in compare]
    except (ValueError, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    for v in args.variant or ["default:"]:
        if ":" not in v:
            print(f'error: --variant expects "NAME: PETSc options" (got {v!r})', file=sys.stderr)
            return 2
        name, opts = v.split(":", 1)
        variants.append((name.strip(), shlex.split(opts)))
    out = args.out or os.path.join("sweeps", f"{args.case}-{datetime.datetime.now():%Y%m%d-%H%M%S}")
    os.makedirs(out, exist_ok=True)
    rows = []
    for d0 in args.d0:
        for name, opts in variants:
            for rtol in args.rtol:
                tag = f"{name}_d0-{d0:g}" + (f"_rtol-{rtol:g}" if rtol else "")
                run_dir = os.path.join(out, "runs", tag)
                cmd = [sys.executable, os.path.join(ROOT, "scripts", "run.py"), args.case, "--d0", str(d0),
                       "--out", run_dir, "--quiet"]
                for s in args.set:
                    cmd += ["--set", s]
                if args.t_end:
                    cmd += ["--t-end", str(args.t_end)]
                if args.threads:
                    cmd += ["--threads", str(args.threads)]
                cmd += opts + (["-ksp_rtol", str(rtol)] if rtol else [])
                summ = os.path.join(run_dir, "summary.json")
                cmd_txt = " ".join(shlex.quote(c) for c in cmd[2:])
                stamp = os.path.join(run_dir, "command.txt")
                if args.resume and os.path.exists(summ) and os.path.exists(stamp) and open(stamp).read() == cmd_txt:
                    print(f"[sweep] {tag}: reusing {summ}", file=sys.stderr, flush=True)
                else:
                    print(f"[sweep] {tag}: {cmd_txt}", file=sys.stderr, flush=True)
                    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
                    if r.returncode == 2 or not os.path.exists(summ):
                        print(f"[sweep] {tag} did not run: "
                              f"{r.stderr.strip().splitlines()[-1] if r.stderr else r.returncode}", file=sys.stderr)
                        continue
                    with open(stamp, "w") as fh:
                        fh.write(cmd_txt)
                with open(summ) as fh:
                    s = json.load(fh)
                row = {"d0": d0, "variant": name, "rtol": s["ksp"]["rtol"], "status": s["status"],
                       "ksp": f"{s['ksp']['type']}/{s['ksp']['pc_type']}", "wall_time_s": s["wall_time_s"],
                       "particle_steps_per_s": s.get("particle_steps_per_s"), "n_particles": s["n_fluid"] + s["n_wall"],
                       "steps": s["steps"], "its_mean": s["ksp"]["iterations_mean"], "its_max": s["ksp"]["iterations_max"]}
                ph = s["time_per_phase_s"]
                tot = sum(ph.values()) or 1.0
                for k, v in ph.items():
                    row[f"share_{k}"] = v / tot
                for k, v in s.get("metrics", {}).items():
                    if isinstance(v, (int, float)):
                        row[k] = v
                if isinstance(row.get("level0_wall_time_s"), (int, float)):     # a chain: both levels' cost
                    row["level1_wall_time_s"] = row["wall_time_s"]
                    row["wall_time_s"] += row["level0_wall_time_s"]
                rows.append(row)
    rows += _level0_alone(args, out)
    if not rows:
        print("error: no run produced a summary", file=sys.stderr)
        return 1
    keys = list(dict.fromkeys(k for r in rows for k in r))
    with open(os.path.join(out, "sweep.csv"), "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    metric = args.metric or next((k for k in keys if k.endswith("_error") or k.endswith("_l2")), None)
    _markdown(rows, keys, os.path.join(out, "sweep.md"), args)
    if metric:
        _plot(rows, metric, os.path.join(out, "speed_vs_error.png"), args.case, compare, refs)
    print(os.path.join(out, "sweep.md"))
    return 0


def _level0_alone(args, out):
    """Rows of the Level-0 case of a multi-level case run alone, one per ``--level0-set`` setting."""
    if not args.level0_set:
        return []
    sys.path.insert(0, ROOT)
    from tisph.cli import build_params
    from tisph.multilevel import MultiLevelCase
    from tisph.registry import load_case
    cls = load_case(args.case)
    if not issubclass(cls, MultiLevelCase):
        print(f"error: --level0-set needs a multi-level case; {args.case} is not one", file=sys.stderr)
        return []
    rows = []
    for setting in args.level0_set:
        case = cls(build_params(cls, args.set, args.d0[0], None, args.t_end, None))
        pre = case.prerequisites()[0]
        if not isinstance(pre.case, str):
            print("error: --level0-set needs the Level-0 case as a registered name or a file", file=sys.stderr)
            return rows
        run_dir = os.path.join(out, "runs", f"level0_{setting.replace('=', '-')}")
        cmd = [sys.executable, os.path.join(ROOT, "scripts", "run.py"), pre.case, "--out", run_dir, "--quiet"]
        for k, v in pre.params.items():
            cmd += ["--set", f"{k}={v}"]
        cmd += ["--set", setting] + (["--threads", str(args.threads)] if args.threads else [])
        summ = os.path.join(run_dir, "summary.json")
        if not (args.resume and os.path.exists(summ)):
            print(f"[sweep] Level-0 alone, {setting}", file=sys.stderr, flush=True)
            r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
            if not os.path.exists(summ):
                print(f"[sweep] Level-0 {setting} did not run: {r.stderr.strip()[-300:]}", file=sys.stderr)
                continue
        with open(summ) as fh:
            s = json.load(fh)
        row = {"d0": "", "variant": f"Level-0 alone ({setting})", "rtol": None, "status": s["status"],
               "wall_time_s": s["wall_time_s"], "cell_updates_per_s": s.get("cell_updates_per_s"),
               "steps": s.get("steps")}
        for k, v in case.level0_metrics(run_dir).items():
            if isinstance(v, (int, float)):
                row[k[len("level0_"):] if k.startswith("level0_") else k] = v
        row["wall_time_s"] = s["wall_time_s"]
        rows.append(row)
    return rows


def _fmt(v):
    if isinstance(v, float):
        return f"{v:.3g}"
    return str(v)


def _markdown(rows, keys, path, args):
    skip = {k for k in keys if k.startswith("share_")}
    cols = [k for k in keys if k not in skip and k not in ("n_lost",)] + ["n_lost"]
    cols = [c for c in cols if any(c in r for r in rows)]
    lines = [f"# {args.case}: speed against error", "",
             "Command: `python scripts/convergence.py " + " ".join(shlex.quote(a) for a in sys.argv[1:]) + "`", "",
             "| " + " | ".join(cols) + " | phases % (nb/pred/asm/solve/corr/other) |",
             "|" + "---|" * (len(cols) + 1)]
    for r in rows:
        ph = "/".join(f"{100 * r.get('share_' + k, 0):.0f}" for k in
                      ("neighbors", "predictor", "assemble", "solve", "corrector", "other"))
        lines.append("| " + " | ".join(_fmt(r.get(c, "")) for c in cols) + f" | {ph} |")
    with open(path, "w") as fh:
        fh.write("\n".join(lines) + "\n")


def _read_csv(path):
    """Rows of a sweep.csv with numbers as floats."""
    out = []
    with open(path, newline="") as fh:
        for r in csv.DictReader(fh):
            row = {}
            for k, v in r.items():
                try:
                    row[k] = float(v)
                except (TypeError, ValueError):
                    row[k] = v
            out.append(row)
    return out


def _plot(rows, metric, path, case, compare=(), refs=()):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 4.5))
    groups = {}
    for r in rows:
        if isinstance(r.get(metric), (int, float)) and r["status"] == "ok":
            key = ("Level-0 alone", None) if r["variant"].startswith("Level-0 alone") else (r["variant"], r["rtol"])
            groups.setdefault(key, []).append(r)
    for (name, rtol), rs in groups.items():
        rs = sorted(rs, key=lambda r: r["wall_time_s"])
        ax.loglog([r["wall_time_s"] for r in rs], [max(r[metric], 1e-16) for r in rs], "s--" if rtol is None else "o-",
                  label=name if rtol is None else f"{name} (rtol {rtol:g})")
        for r in rs:
            tag = r["variant"][len("Level-0 alone "):].strip("()") if rtol is None else f"d0={r['d0']:g}"
            ax.annotate(tag, (r["wall_time_s"], max(r[metric], 1e-16)), fontsize=7)
    for label, rs in compare:
        rs = sorted((r for r in rs if isinstance(r.get(metric), float) and r.get("status") == "ok"),
                    key=lambda r: r["wall_time_s"])
        ax.loglog([r["wall_time_s"] for r in rs], [max(r[metric], 1e-16) for r in rs], "^:", label=label)
        for r in rs:
            ax.annotate(f"d0={r['d0']:g}", (r["wall_time_s"], max(r[metric], 1e-16)), fontsize=7)
    for label, sec in refs:
        ax.axvline(sec, color="k", ls="-.", lw=1)
        ax.annotate(label, (sec, ax.get_ylim()[1]), fontsize=7, rotation=90, va="top", ha="right")
    ax.set_xlabel("wall time (s)")
    ax.set_ylabel(metric)
    ax.set_title(f"{case}: error against wall time")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())
