#!/usr/bin/env python
"""Print a markdown table of summary.json files: metrics, KSP iterations, wall time and phase shares.

    python scripts/summarize_runs.py runs/study/*/summary.json
"""
import json
import sys


def main(paths):
    rows = []
    keys = None
    for p in paths:
        with open(p) as fh:
            s = json.load(fh)
        m = {k: v for k, v in s.get("metrics", {}).items() if isinstance(v, (int, float))}
        keys = keys or [k for k in m if not k.endswith("_pa")]
        ph = s["time_per_phase_s"]
        tot = sum(ph.values()) or 1.0
        rows.append((p.split("/")[-2], s["status"], s["params"].get("d0"), s["ksp"]["type"] + "/" + s["ksp"]["pc_type"],
                     s["ksp"]["iterations_mean"], s["ksp"]["iterations_max"], s["wall_time_s"],
                     {k: m.get(k) for k in keys}, {k: 100 * v / tot for k, v in ph.items()}))
    hdr = ["run", "status", "d0", "KSP/PC", "its mean", "its max", "wall s"] + keys + ["phases % (nb/pred/asm/solve/corr/other)"]
    print("| " + " | ".join(hdr) + " |")
    print("|" + "---|" * len(hdr))
    for r in rows:
        ph = r[8]
        cells = [r[0], r[1], f"{r[2]:g}", r[3], f"{r[4]:.1f}", str(r[5]), f"{r[6]:.1f}"]
        cells += [("" if r[7][k] is None else (f"{r[7][k]:.3g}" if isinstance(r[7][k], float) else str(r[7][k])))
                  for k in keys]
        cells.append("/".join(f"{ph.get(k, 0):.0f}" for k in ("neighbors", "predictor", "assemble", "solve",
                                                              "corrector", "other")))
        print("| " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main(sys.argv[1:])
