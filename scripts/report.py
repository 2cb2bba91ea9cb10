#!/usr/bin/env python
"""Write the evidence pages docs/validation/<case>.md from finished runs.

    python scripts/report.py RUN_DIR [RUN_DIR ...] [--replace] [--docs DIR]
    python scripts/report.py --sweep docs/sweeps/NAME.csv --case CASE --command "python scripts/convergence.py ..."
                             [--replace] [--docs DIR]
    python scripts/report.py --render [CASE ...] [--docs DIR]

A page has two parts. Everything above the marker line ``<!-- report.py writes below this line -->`` is
written by hand (what the case shows, its reference, its acceptance bounds) and kept as it is; everything
below the marker is regenerated on every call.

Each reported run becomes a record in ``docs/validation/<case>/runs.json``: the command line (``run.argv`` of
summary.json), the commit (``versions.git``, with ``-dirty`` when the working tree had uncommitted changes),
the date (summary.json records none: the file's modification time, i.e. when the run finished), the status,
the counts and timings, every scalar metric, and the run's plots, copied into ``docs/validation/<case>/<id>/``.
A record with the same command and commit as an earlier one replaces it; ``--replace`` first drops every
earlier record of the cases being reported. ``--sweep`` imports the rows of a ``scripts/convergence.py``
table (``sweep.csv``) instead of run folders: the per-run command is rebuilt from the sweep's command line;
the commit of the code that ran is not in the table, so the record names the commit that added the table.
``--render`` rewrites the generated part of the pages from their stored records only.

Acceptance bounds are read from the hand-written part: a markdown table whose header starts with
``| metric | bound |`` (optional further columns ``where`` and anything else), one row per bound, the metric
in backticks and the bound as ``<= X``, ``< X``, ``>= X``, ``> X``, ``= X``, ``in [A, B]`` or ``abs <= X``
(any other text is shown, not checked); ``where`` restricts a bound to runs whose parameters match, e.g.
``d0 = 0.01`` or ``version = 2, wm_case = 1``. The generated part then marks each bounded metric met or not.
"""
from __future__ import annotations

import argparse
import csv
import datetime
import hashlib
import json
import os
import re
import shlex
import shutil
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MARKER = "<!-- report.py writes below this line -->"
RUN_FIELDS = ("d0", "variant", "rtol", "status", "ksp", "wall_time_s", "particle_steps_per_s", "n_particles",
              "steps", "its_mean", "its_max")


# ---------------------------------------------------------------------------------------------- records
def _flat(metrics: dict, prefix: str = "") -> dict:
    """Scalar metrics, nested dicts as ``a.b``, short numeric lists kept as lists; the rest left out."""
    out = {}
    for k, v in metrics.items():
        name = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(_flat(v, name + "."))
        elif isinstance(v, bool) or isinstance(v, (int, float, str)) or v is None:
            out[name] = v
        elif isinstance(v, list) and 0 < len(v) <= 4 and all(isinstance(x, (int, float)) for x in v):
            out[name] = v
    return out


def _command(argv) -> str:
    """The command line as typed from the repository root: ``python scripts/run.py ...``."""
    if not argv:
        return ""
    argv = list(argv)
    if os.path.basename(argv[0]) == "run.py":
        argv[0] = "scripts/run.py"
    return "python " + shlex.join(argv)


def _record_id(key: str) -> str:
    return hashlib.sha1(key.encode()).hexdigest()[:10]


def record_from_run(run_dir: str) -> dict:
    path = os.path.join(run_dir, "summary.json")
    with open(path) as fh:
        s = json.load(fh)
    mtime = datetime.datetime.fromtimestamp(os.path.getmtime(path), tz=datetime.timezone.utc)
    command = _command(s.get("run", {}).get("argv"))
    commit = (s.get("versions") or {}).get("git")
    key = f"run|{command}|{commit}"
    info = {"steps": s.get("steps"), "t_end": s.get("t_end"), "wall_time_s": s.get("wall_time_s"),
            "threads": s.get("threads")}
    if "n_fluid" in s:
        info.update(n_fluid=s.get("n_fluid"), n_wall=s.get("n_wall"))
    if "ksp" in s:
        k = s["ksp"]
        info.update(ksp=f"{k.get('type')}/{k.get('pc_type')}", its_mean=k.get("iterations_mean"))
    if "grid" in s:
        info.update(grid=f"{s['grid'].get('nx')} x {s['grid'].get('ny')}",
                    cell_updates_per_s=s.get("cell_updates_per_s"))
    if "particle_steps_per_s" in s:
        info["particle_steps_per_s"] = s.get("particle_steps_per_s")
    return {"key": key, "id": _record_id(key), "source": "run", "case": s["case"],
            "label": os.path.basename(os.path.normpath(run_dir)) + (
                f" (d0 = {s['params']['d0']:g})" if isinstance(s.get("params", {}).get("d0"), (int, float)) else ""),
            "command": command, "commit": commit,
            "commit_note": None, "date": mtime.strftime("%Y-%m-%d %H:%M UTC"), "status": s.get("status"),
            "reason": s.get("reason"), "params": s.get("params", {}), "info": info,
            "metrics": _flat(s.get("metrics", {})), "plots": [], "_plot_src": [
                os.path.join(run_dir, p) for p in s.get("plots", [])]}


def _git(*args) -> str:
    try:
        return subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True, timeout=20).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return ""


def _sweep_runs(command: str, case: str):
    """Parse a convergence.py command line: (sets, t_end, threads, {variant: PETSc options})."""
    words = shlex.split(command)
    sets, t_end, threads, variants = [], None, None, {}
    i = 0
    while i < len(words):
        w = words[i]
        if w == "--set" and i + 1 < len(words):
            sets.append(words[i + 1])
            i += 1
        elif w == "--t-end" and i + 1 < len(words):
            t_end = words[i + 1]
            i += 1
        elif w == "--threads" and i + 1 < len(words):
            threads = words[i + 1]
            i += 1
        elif w == "--variant" and i + 1 < len(words):
            name, _, opts = words[i + 1].partition(":")
            variants[name.strip()] = opts.strip()
            i += 1
        i += 1
    for name in list(variants) or ["cg_jacobi"]:          # a variant named after a preset in solvers/
        if not variants.get(name) and os.path.exists(os.path.join(ROOT, "solvers", f"{name}.opts")):
            variants[name] = f"-options_file solvers/{name}.opts"
    return sets, t_end, threads, variants


def records_from_sweep(csv_path: str, case: str, command: str) -> list:
    rel = os.path.relpath(os.path.abspath(csv_path), ROOT)
    added = _git("log", "--follow", "--diff-filter=A", "--format=%H %cI", "--", rel).splitlines()
    commit, date = (added[-1].split() if added else (None, None))
    sets, t_end, threads, variants = _sweep_runs(command, case)
    out = []
    with open(csv_path, newline="") as fh:
        for row in csv.DictReader(fh):
            d0, variant, rtol = row.get("d0"), row.get("variant", ""), row.get("rtol", "")
            cmd = ["python", "scripts/run.py", case, "--d0", d0]
            for s_ in sets:
                cmd += ["--set", s_]
            if t_end:
                cmd += ["--t-end", t_end]
            if threads:
                cmd += ["--threads", threads]
            cmd_s = shlex.join(cmd)
            if variants.get(variant):
                cmd_s += " " + variants[variant]
            if rtol and rtol not in ("", "None") and "--rtol" in command:
                cmd_s += f" -ksp_rtol {rtol}"
            key = f"sweep|{rel}|{d0}|{variant}|{rtol}"
            params = {"d0": _num(d0), "variant": variant}
            for s_ in sets:
                name, _, value = s_.partition("=")
                params[name] = _num(value)
            metrics = {k: _num(v) for k, v in row.items() if k not in RUN_FIELDS and not k.startswith("share_")}
            info = {"steps": _num(row.get("steps")), "wall_time_s": _num(row.get("wall_time_s")),
                    "threads": _num(threads) if threads else None, "n_particles": _num(row.get("n_particles")),
                    "ksp": row.get("ksp"), "its_mean": _num(row.get("its_mean")),
                    "particle_steps_per_s": _num(row.get("particle_steps_per_s"))}
            out.append({"key": key, "id": _record_id(key), "source": "sweep", "case": case,
                        "label": f"d0 = {d0}, {variant}", "command": cmd_s, "commit": None,
                        "commit_note": (f"not recorded in the table; `{rel}` was added in `{commit[:10]}`"
                                        if commit else f"not recorded in the table `{rel}`"),
                        "date": (date[:10] if date else None), "status": row.get("status"), "reason": None,
                        "params": params, "info": info, "metrics": metrics, "plots": [], "_plot_src": [],
                        "sweep_command": command})
    return out


def _num(v):
    if v is None:
        return None
    if isinstance(v, (int, float)):
        return v
    s = str(v).strip()
    if s.lower() in ("true", "false"):
        return s.lower() == "true"
    try:
        return int(s)
    except ValueError:
        pass
    try:
        return float(s)
    except ValueError:
        return s


# ---------------------------------------------------------------------------------------------- bounds
_BOUND = re.compile(r"^\s*(abs\s+)?(<=|>=|<|>|=)\s*([-+0-9.eE]+)\s*$")
_RANGE = re.compile(r"^\s*in\s*\[\s*([-+0-9.eE]+)\s*,\s*([-+0-9.eE]+)\s*\]\s*$")


def parse_bounds(head: str) -> list:
    """Rows of the hand-written ``| metric | bound | where | ...`` table: (metric, bound text, check, where)."""
    bounds = []
    lines = head.splitlines()
    for i, line in enumerate(lines):
        cells = [c.strip().lower() for c in line.strip().strip("|").split("|")]
        if len(cells) >= 2 and cells[0] == "metric" and cells[1] == "bound":
            where_col = cells.index("where") if "where" in cells else None
            for row in lines[i + 2:]:
                if not row.strip().startswith("|"):
                    break
                c = [x.strip() for x in row.strip().strip("|").split("|")]
                m = re.search(r"`([^`]+)`", c[0])
                if not m or len(c) < 2:
                    continue
                where = c[where_col] if where_col is not None and where_col < len(c) else ""
                bounds.append((m.group(1), c[1], _check(c[1]), _where(where)))
    return bounds


def _check(text: str):
    m = _BOUND.match(text)
    if m:
        use_abs, op, x = bool(m.group(1)), m.group(2), float(m.group(3))
        ops = {"<=": lambda v: v <= x, "<": lambda v: v < x, ">=": lambda v: v >= x, ">": lambda v: v > x,
               "=": lambda v: abs(v - x) <= 1e-12 * max(1.0, abs(x))}
        return lambda v: ops[op](abs(v) if use_abs else v)
    m = _RANGE.match(text)
    if m:
        a, b = float(m.group(1)), float(m.group(2))
        return lambda v: a <= v <= b
    return None


def _where(text: str) -> dict:
    cond = {}
    for part in text.split(","):
        if "=" in part:
            k, _, v = part.partition("=")
            k = k.strip().strip("`")
            if k:
                cond[k] = _num(v.strip().strip("`"))
    return cond


def _applies(where: dict, params: dict) -> bool:
    for k, v in where.items():
        have = params.get(k)
        if isinstance(v, (int, float)) and isinstance(have, (int, float)) and not isinstance(v, bool):
            if abs(have - v) > 1e-9 * max(1.0, abs(v)):
                return False
        elif have != v:
            return False
    return True


# ---------------------------------------------------------------------------------------------- render
def _fmt(v) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, list):
        return "(" + ", ".join(_fmt(x) for x in v) + ")"
    return str(v).replace("|", "\\|")


def _commit(rec) -> str:
    c = rec.get("commit")
    if not c:
        return rec.get("commit_note") or "not recorded"
    dirty = c.endswith("-dirty")
    return f"`{c[:10]}`" + (" with uncommitted changes in the working tree" if dirty else "")


def _run_line(rec) -> str:
    i = rec.get("info", {})
    parts = [f"status {rec.get('status')}"]
    if i.get("steps") is not None:
        parts.append(f"{i['steps']:,} steps" if isinstance(i["steps"], int) else f"{_fmt(i['steps'])} steps")
    if i.get("wall_time_s") is not None:
        th = i.get("threads")
        parts.append(f"{i['wall_time_s']:.0f} s wall" + (f" on {_fmt(th)} thread{'s' if th != 1 else ''}"
                                                         if th else ""))
    if i.get("n_fluid") is not None:
        parts.append(f"{i['n_fluid']:,} fluid + {i.get('n_wall', 0):,} wall particles")
    elif i.get("n_particles") is not None:
        parts.append(f"{i['n_particles']:,} particles" if isinstance(i["n_particles"], int)
                     else f"{_fmt(i['n_particles'])} particles")
    if i.get("grid"):
        parts.append(f"grid {i['grid']}")
    if i.get("ksp"):
        parts.append(f"KSP {i['ksp']}" + (f", {i['its_mean']:.1f} iterations per solve"
                                          if isinstance(i.get("its_mean"), (int, float)) else ""))
    if rec.get("reason"):
        parts.append(f"reason: {rec['reason']}")
    return "; ".join(parts)


def render(case: str, head: str, records: list, docs: str) -> str:
    bounds = parse_bounds(head)
    out = [MARKER, "", "## Runs", ""]
    if not records:
        out += ["No run reported yet. To add one:", "", "```bash",
                f"python scripts/run.py {case} --out runs/{case}",
                f"python scripts/report.py runs/{case}", "```", ""]
        return "\n".join(out)
    out += [f"Written by `scripts/report.py` from {len(records)} run{'s' if len(records) != 1 else ''}; "
            "edit the part above the marker, not this one.", ""]
    checked = [b for b in bounds if b[2] is not None]
    if checked:
        names = []
        for b in checked:
            if b[0] not in names:
                names.append(b[0])
        out += ["| run | " + " | ".join(f"`{n}`" for n in names) + " |",
                "|---|" + "---|" * len(names)]
        for rec in records:
            cells = []
            for n in names:
                v = rec["metrics"].get(n)
                marks = [b for b in checked if b[0] == n and _applies(b[3], rec["params"])]
                if v is None or isinstance(v, (str, list)):
                    cells.append(_fmt(v))
                elif marks:
                    ok = all(b[2](v) for b in marks)
                    cells.append(f"{_fmt(v)} ({'met' if ok else 'NOT met'}: {', '.join(b[1] for b in marks)})")
                else:
                    cells.append(_fmt(v))
            out.append(f"| {rec['label']} | " + " | ".join(cells) + " |")
        out.append("")
    for rec in records:
        out += [f"### {rec['label']}", "", "```bash", rec["command"] or "(command not recorded)", "```", "",
                f"Commit: {_commit(rec)}. Date: {rec.get('date') or 'not recorded'}. {_run_line(rec)}.", ""]
        if rec.get("sweep_command"):
            out += [f"Part of the sweep `{rec['sweep_command']}`.", ""]
        if not rec["metrics"]:
            out += ["No metrics (the run stopped before its first step, or failed before they were computed).", ""]
            continue
        out += ["| metric | value | bound |", "|---|---|---|"]
        for k, v in rec["metrics"].items():
            marks = [b for b in bounds if b[0] == k and _applies(b[3], rec["params"])]
            btxt = ", ".join(b[1] for b in marks)
            if marks and isinstance(v, (int, float)) and not isinstance(v, bool) and any(b[2] for b in marks):
                ok = all(b[2](v) for b in marks if b[2])
                btxt += " (met)" if ok else " (NOT met)"
            out.append(f"| `{k}` | {_fmt(v)} | {btxt} |")
        out.append("")
        for p in rec.get("plots", []):
            out += [f"![{os.path.basename(p)}]({case}/{p})", ""]
    return "\n".join(out)


def _split(text: str):
    if MARKER in text:
        head, _, _ = text.partition(MARKER)
        return head.rstrip() + "\n\n"
    return text.rstrip() + "\n\n"


def _page_head(case: str) -> str:
    return (f"# {case}\n\nWhat the case shows, its reference and its acceptance bounds: write them here, above "
            "the marker.\n\n")


def load_records(docs: str, case: str) -> list:
    path = os.path.join(docs, case, "runs.json")
    if not os.path.exists(path):
        return []
    with open(path) as fh:
        return json.load(fh)


def save(docs: str, case: str, records: list):
    folder = os.path.join(docs, case)
    page = os.path.join(docs, f"{case}.md")
    head = _page_head(case)
    if os.path.exists(page):
        with open(page, encoding="utf-8") as fh:
            head = _split(fh.read())
    if records:
        os.makedirs(folder, exist_ok=True)
        with open(os.path.join(folder, "runs.json"), "w") as fh:
            json.dump([{k: v for k, v in r.items() if not k.startswith("_")} for r in records], fh, indent=1)
    elif os.path.exists(os.path.join(folder, "runs.json")):
        os.remove(os.path.join(folder, "runs.json"))
    # plot folders no record refers to any more
    if os.path.isdir(folder):
        keep = {r["id"] for r in records}
        for name in os.listdir(folder):
            p = os.path.join(folder, name)
            if os.path.isdir(p) and name not in keep:
                shutil.rmtree(p)
        if not os.listdir(folder):
            os.rmdir(folder)
    with open(page, "w", encoding="utf-8") as fh:
        fh.write(head + render(case, head, records, docs) + "\n")
    return page


def add(docs: str, new: list, replace: bool):
    by_case = {}
    for rec in new:                       # the same command at the same commit: the last one given wins
        recs = by_case.setdefault(rec["case"], [])
        recs[:] = [r for r in recs if r["key"] != rec["key"]] + [rec]
    pages = []
    for case, recs in by_case.items():
        old = [] if replace else load_records(docs, case)
        keys = {r["key"] for r in recs}
        records = [r for r in old if r["key"] not in keys] + recs
        for rec in recs:
            dest = os.path.join(docs, case, rec["id"])
            if os.path.isdir(dest):
                shutil.rmtree(dest)
            for src in rec.get("_plot_src", []):
                if os.path.isfile(src):
                    os.makedirs(dest, exist_ok=True)
                    shutil.copy2(src, os.path.join(dest, os.path.basename(src)))
                    rec["plots"].append(f"{rec['id']}/{os.path.basename(src)}")
        pages.append(save(docs, case, records))
    return pages


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="*", help="run folders (each with summary.json)")
    ap.add_argument("--docs", default=os.path.join(ROOT, "docs", "validation"))
    ap.add_argument("--replace", action="store_true", help="drop the earlier records of the cases reported")
    ap.add_argument("--sweep", help="a convergence.py sweep.csv to import instead of run folders")
    ap.add_argument("--case", help="the case of --sweep")
    ap.add_argument("--command", help="the convergence.py command line that wrote --sweep")
    ap.add_argument("--render", nargs="*", metavar="CASE", help="re-render pages (all pages when no case given)")
    args = ap.parse_args(argv)
    os.makedirs(args.docs, exist_ok=True)
    if args.render is not None:
        cases = args.render or sorted(f[:-3] for f in os.listdir(args.docs) if f.endswith(".md"))
        for case in cases:
            print(save(args.docs, case, load_records(args.docs, case)))
        return 0
    new = []
    if args.sweep:
        if not args.case or not args.command:
            print("error: --sweep needs --case and --command", file=sys.stderr)
            return 2
        new += records_from_sweep(args.sweep, args.case, args.command)
    for d in args.runs:
        if not os.path.isfile(os.path.join(d, "summary.json")):
            print(f"error: {d}: no summary.json", file=sys.stderr)
            return 2
        new.append(record_from_run(d))
    if not new:
        ap.print_usage(sys.stderr)
        return 2
    for page in add(args.docs, new, args.replace):
        print(page)
    return 0


if __name__ == "__main__":
    sys.exit(main())
