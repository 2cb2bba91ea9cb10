"""Output shared by every runner (ISPH and Level-0): summary.json, probes.csv, steady-loop phase timings."""
from __future__ import annotations

import json
import math

import numpy as np


def jsonable(o):
    """Plain JSON types; non-finite floats become null."""
    if isinstance(o, dict):
        return {str(k): jsonable(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [jsonable(v) for v in o]
    if isinstance(o, np.floating):
        o = float(o)
    if isinstance(o, np.integer):
        return int(o)
    if isinstance(o, np.bool_):
        return bool(o)
    if isinstance(o, np.ndarray):
        return jsonable(o.tolist())
    if isinstance(o, float) and not math.isfinite(o):
        return None
    return o


def write_summary(path, summary):
    with open(path, "w") as fh:
        json.dump(jsonable(summary), fh, indent=2)


def write_probes(path, t, values):
    """probes.csv: column ``t`` then one column per name of ``values`` (dict name -> series)."""
    names = list(values)
    with open(path, "w") as fh:
        fh.write(",".join(["t"] + names) + "\n")
        for k in range(len(t)):
            fh.write(",".join([f"{t[k]:.9g}"] + [f"{values[nm][k]:.9g}" for nm in names]) + "\n")


def loop_phases(timers, timers_at_setup, setup_s, wall, steps):
    """Phase times of the steady loop: the first step (kernel compilation) is accounted with the set-up.

    Returns (phases incl. ``other``, setup_s, loop_wall, loop_steps)."""
    if setup_s is not None and steps > 1:
        phases = {k: v - timers_at_setup.get(k, 0.0) for k, v in timers.items()}
        loop_wall, loop_steps = wall - setup_s, steps - 1
    else:
        setup_s = 0.0 if setup_s is None else setup_s
        phases = dict(timers)
        loop_wall, loop_steps = wall, steps
    phases["other"] = max(0.0, loop_wall - sum(phases.values()))
    return phases, setup_s, loop_wall, loop_steps
