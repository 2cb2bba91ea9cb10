"""Dam break with a moving gate, coarse and short: the scene, the gate motion, probes and the dt guard."""
import json
import math
import os

import numpy as np
import pytest

from cases.dambreak_lobovsky import DamBreakLobovsky
from tests.helpers import make_sim

pytestmark = pytest.mark.regression


def test_scene_gate_and_probes(tmp_out):
    sim = make_sim(DamBreakLobovsky, tmp_out, d0=0.02, t_end=0.06)
    p = sim.params
    c0 = sim.ps.to_numpy()
    n = sim.ps.n
    gate = c0["body"][:n] == 0
    assert gate.sum() > 0 and np.all(c0["kind"][:n][gate] == 1)
    z0 = c0["x"][:n][gate][:, 2].copy()
    pid0 = c0["pid"][:n][gate]
    res = sim.run()
    assert res.summary["status"] == "ok"
    assert res.summary["bodies"][0]["name"] == "gate"
    c = res.cols
    g = c["body"] == 0
    order0 = np.argsort(pid0)
    order1 = np.argsort(c["pid"][g])
    lift = c["x"][g][order1][:, 2] - z0[order0]
    # the gate rose at the thesis' median speed for every one of its particles
    assert np.allclose(lift, 3.46 * res.summary["t_end"], atol=1e-9)
    assert list(res.probe_values) == ["sensor1", "sensor2", "sensor2L", "sensor3", "sensor4", "H1", "H2", "H3", "H4",
                                      "fluid_ke", "fluid_pe", "fluid_px", "fluid_py", "fluid_pz"]
    # H1 sits in the still column; the other gauges are dry; sensors are dry before the front arrives
    assert res.probe_values["H1"][0] == pytest.approx(p.H, abs=0.25 * p.d0)
    assert np.all(res.probe_values["H3"] == 0.0)
    assert np.all(res.probe_values["sensor1"] == 0.0)
    m = res.summary["metrics"]
    assert m["fluid_volume_ratio"] == pytest.approx(7 / 7.5)     # 7 rows fit across 0.15 m at d0 = 0.02
    assert m["n_penetrated"] == 0 and m["n_lost"] == 0
    assert m["n_lost_over_rim"] == 0 and m["n_lost_through_walls"] == 0
    with open(os.path.join(tmp_out, "exits.csv")) as fh:
        assert fh.read().splitlines() == ["pid,t,x,y,z,vx,vy,vz,lost"]


def test_lost_particles_are_told_apart_by_where_they_left_the_tank(tmp_out):
    """Spray that leaves the tank's footprint above its walls is 'over the rim'; a particle that leaves it
    below the wall top went through a wall. Both are lost; one that leaves and comes back is not, and for one
    that leaves again the last exit counts (the open tank, ``lid = false``)."""
    sim = make_sim(DamBreakLobovsky, tmp_out, d0=0.02, t_end=0.02, lid=False)
    p = sim.params
    y1 = sim.case.y0 + p.W
    x = sim.ps.x.to_numpy()
    fl = np.nonzero(sim.ps.kind.to_numpy()[: sim.ps.n] == 0)[0]
    a, b, c, d = (int(i) for i in fl[:4])
    spots = {a: (0.3, y1 + 0.05, p.tank() + 0.1),     # beside the tank, above the side wall's top
             b: (0.3, y1 + 0.05, 0.2),                 # beside the tank, below the wall top
             c: (0.3, y1 + 0.05, 0.25)}                # out for one sample, then put back
    for i, pos in spots.items():
        x[i] = pos
    sim.ps.x.from_numpy(x)
    sim.scheme.t = 0.01
    sim.exits.track(sim.scheme.t)
    x[c] = (0.3, 0.5 * (sim.case.y0 + y1), 0.25)
    x[d] = (0.3, y1 + 0.02, 0.1)                       # out through the wall ...
    sim.ps.x.from_numpy(x)
    sim.scheme.t = 0.015
    sim.exits.track(sim.scheme.t)
    x[d] = (0.3, 0.5 * (sim.case.y0 + y1), 0.1)        # ... back in ...
    sim.ps.x.from_numpy(x)
    sim.scheme.t = 0.016
    sim.exits.track(sim.scheme.t)
    x[d] = (0.3, y1 + 0.05, p.tank() + 0.05)           # ... and out over the rim: that exit counts
    sim.ps.x.from_numpy(x)
    sim.scheme.t = 0.017
    sim.exits.track(sim.scheme.t)
    cols = sim.ps.to_numpy()
    rows = {r["pid"]: r for r in sim.exits.rows(cols, sim.ps.n)}
    pid = cols["pid"]
    assert set(rows) == {int(pid[a]), int(pid[b]), int(pid[c]), int(pid[d])}
    assert rows[int(pid[a])]["lost"] and rows[int(pid[b])]["lost"] and not rows[int(pid[c])]["lost"]
    assert rows[int(pid[a])]["t"] == pytest.approx(0.01)      # still outside: its exit is not re-recorded
    assert rows[int(pid[d])]["t"] == pytest.approx(0.017)
    assert sim.case.lost_split(rows.values()) == (2, 1)


def test_the_lid_closes_the_tank_with_a_slot_for_the_gate(tmp_out):
    """With the lid (the default) the tank is closed at its top: wall particles under the whole top, their
    normals up, none in the slot the gate is lifted through, which the lifted gate's lower face closes flush
    with the lid; fluid above the lid went through a wall."""
    sim = make_sim(DamBreakLobovsky, tmp_out, d0=0.02, t_end=0.02)
    p = sim.params
    c = sim.ps.to_numpy()
    n = sim.ps.n
    x, nrm, body, kind = c["x"][:n], c["nw"][:n], c["body"][:n], c["kind"][:n]
    t = 3 * p.d0
    lid = (kind == 1) & (body < 0) & (x[:, 2] >= p.tank() - 1e-9)
    y0, y1 = sim.case.y0, sim.case.y0 + p.W
    inner = lid & (x[:, 0] > t) & (x[:, 0] < p.L - t) & (x[:, 1] > y0 + t) & (x[:, 1] < y1 - t)
    assert inner.sum() > 0 and np.allclose(nrm[inner], (0.0, 0.0, 1.0))
    assert len(np.unique(np.round(x[inner][:, 2], 9))) == 3          # three layers
    # every lattice column over the interior has lid particles, except those in the gate's slot
    xg0, xg1, _ = sim.case.gate_box
    slot = (x[:, 0] > xg0 + 1e-9) & (x[:, 0] < xg1 - 1e-9)
    assert not np.any(lid & slot)
    cols_x = set(np.round(x[lid][:, 0], 9))
    lattice_x = np.round(np.unique(x[kind == 1][:, 0]), 9)
    interior = [v for v in lattice_x if 0.0 <= v <= p.L]
    missing = [v for v in interior if v not in cols_x]
    assert missing and all(xg0 < v < xg1 for v in missing)
    # the lifted gate's lower face ends at the lid's lower face
    assert p.tank() == pytest.approx(0.6)
    d = c["d"][:n]
    lid_face = x[inner][:, 2] - d[inner] * nrm[inner][:, 2]          # the lid's wetted-surface points
    assert np.allclose(lid_face, p.tank(), atol=1e-9)
    g = body == 0
    surf = x[g] - d[g, None] * nrm[g]                  # the gate's wetted-surface points
    motion = sim.scene.bodies[0].motion
    lift = motion.displacement(motion.t_stop + 1.0)    # at rest after it stops
    assert np.allclose(lift, (0.0, 0.0, p.tank()), atol=1e-9)
    assert surf[:, 2].min() + lift[2] == pytest.approx(p.tank(), abs=1e-9)
    assert np.all((x[g][:, 0] > xg0) & (x[g][:, 0] < xg1))       # it fits the slot
    # fluid above the lid, inside the footprint, is outside the fluid region: lost through a wall
    above = np.array([[1.0, sim.case.y0 + 0.5 * p.W, p.tank() + 0.5 * p.d0]])
    below = np.array([[1.0, sim.case.y0 + 0.5 * p.W, p.tank() - 0.5 * p.d0]])
    assert not sim.scene.fluid_region(above)[0] and sim.scene.fluid_region(below)[0]
    assert sim.case.lost_split([{"lost": True, "x": above[0]}]) == (0, 1)


def test_time_step_beyond_the_stable_range_stops_with_the_courant_reason(tmp_out):
    sim = make_sim(DamBreakLobovsky, tmp_out, d0=0.02, dt=0.02, t_end=0.6, courant_target=0.0)
    res = sim.run()
    with open(os.path.join(tmp_out, "summary.json")) as fh:
        s = json.load(fh)
    assert s["status"] == "failed"
    assert s["reason"].startswith("time step too large (Courant")
    assert res.summary["steps"] < 30
    with open(os.path.join(tmp_out, "probes.csv")) as fh:
        body = fh.read()
    assert "nan" not in body.lower()


def test_adaptive_time_step_runs_where_the_fixed_one_stops(tmp_out):
    """A too-large dt (4x the case's 1.5e-3 s at d0 = 0.02, which stops a fixed-step run on the Courant
    guard) with ``courant_target`` = 0.2: dt = min(dt, 0.2 h / |v|max) per step, so the run reaches
    t_end exactly, every step's Courant number stays below the guard (0.5) and the front is where the
    default step puts it (gauge H2, 0.865 m from the back wall, wet by t = 0.3 s)."""
    sim = make_sim(DamBreakLobovsky, tmp_out, d0=0.02, dt=0.006, t_end=0.3, courant_target=0.2)
    res = sim.run()
    s = res.summary
    assert s["status"] == "ok", s.get("reason")
    assert s["t_end"] == pytest.approx(0.3, abs=1e-12)
    a = s["dt_adaptive"]
    assert a["courant_target"] == 0.2 and a["min"] < 0.006 and a["steps_below_dt"] > 0
    assert s["steps"] > 0.3 / 0.006
    # the Courant number grows within a step by dt |a| / h; with g and the impact-free flow here, < 1.5 x target
    assert s["max_courant"] < 0.3
    t = np.asarray(res.probe_t)
    assert np.all(np.diff(t) > 0) and t[-1] == pytest.approx(0.3, abs=1e-12)
    assert res.probe_values["H2"][-1] > 0.0


def test_auto_time_step_and_end_time():
    p = DamBreakLobovsky.Params(d0=0.015)
    assert p.effective_dt() == pytest.approx(1.125e-3)
    assert p.effective_t_end() == pytest.approx(7.0 / math.sqrt(9.81 / 0.3))
    assert any("gate_speed" in e for e in DamBreakLobovsky.Params(H=0.45).validate())


def test_result_does_not_depend_on_the_thread_count(tmp_path):
    """The collapsing column on 1 and on 2 threads ends bit-identical: every kernel reads the state of the
    start of its loop (the corrector once moved particles in the loop whose gradients read the neighbours'
    positions; then 1 and 2 threads differed by 1 mm in the gauges after 0.3 s at d0 = 0.03)."""
    import subprocess
    import sys
    import meshio
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    procs = {}
    for th in (1, 2):
        out = str(tmp_path / f"threads{th}")
        procs[th] = (out, subprocess.Popen(
            [sys.executable, os.path.join(root, "scripts", "run.py"), "dambreak_lobovsky", "--d0", "0.03",
             "--t-end", "0.3", "--output-every", "0.3", "--threads", str(th), "--out", out],
            cwd=root, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True))
    snaps = {}
    for th, (out, pr) in procs.items():
        _, err = pr.communicate(timeout=900)
        assert pr.returncode == 0, err[-2000:]
        files = sorted(f for f in os.listdir(os.path.join(out, "snapshots")) if f.endswith(".vtu"))
        snaps[th] = meshio.read(os.path.join(out, "snapshots", files[-1]))
    a, b = snaps[1], snaps[2]
    oa, ob = np.argsort(a.point_data["pid"]), np.argsort(b.point_data["pid"])
    assert np.array_equal(a.point_data["pid"][oa], b.point_data["pid"][ob])
    assert np.abs(a.points[oa] - b.points[ob]).max() == 0.0
    assert np.abs(a.point_data["velocity"][oa] - b.point_data["velocity"][ob]).max() == 0.0
    assert np.abs(a.point_data["pressure"][oa] - b.point_data["pressure"][ob]).max() == 0.0
