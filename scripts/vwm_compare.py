"""Recompute the vwm_coupling / vwm_zoom metrics of finished runs from their probes.csv.

    python scripts/vwm_compare.py RUN_DIR [RUN_DIR ...]

Reads each run's summary.json (case and parameters) and probes.csv, and prints the comparison with the
reference run named in its parameters (a table row per run)."""
import csv
import json
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def main(argv):
    if not argv:
        print(__doc__)
        return 2
    from tisph.registry import load_case
    keys = ["head_max_rel_dev", "head_max_rel_dev_smoothed", "count_max_rel_dev", "count_max_rel_dev_smoothed",
            "head_mean_rel_dev", "count_mean_rel_dev", "head_sharp_max_rel_dev", "count_sharp_max_rel_dev",
            "p_jump_rms", "created", "removed"]
    print("| run | " + " | ".join(keys) + " |")
    print("|---|" + "---|" * len(keys))
    for d in argv:
        try:
            s = json.load(open(os.path.join(d, "summary.json")))
            cls = load_case(s["case"])
            params = cls.Params(**{k: v for k, v in s["params"].items() if k in cls.Params.__dataclass_fields__})
            with open(os.path.join(d, "probes.csv")) as f:
                rows = list(csv.reader(f))
        except (OSError, KeyError, ValueError) as exc:
            print(f"{d}: cannot read the run ({exc})", file=sys.stderr)
            return 2
        data = np.array([[float(v) for v in r] for r in rows[1:]])
        pv = {k: data[:, i] for i, k in enumerate(rows[0])}
        m = cls(params).compare(pv["t"], pv)
        print(f"| {os.path.basename(d.rstrip('/'))} | " + " | ".join(
            f"{m.get(k):.4g}" if isinstance(m.get(k), float) else str(m.get(k)) for k in keys) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
