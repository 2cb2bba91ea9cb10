"""The shaken tank (cases/sloshing.py) on a coarse lattice: the whole tank moves with its harmonic motion and
the water at the gauge follows linear potential theory over its first 0.8 s."""
import numpy as np
import pytest

from cases.sloshing import Sloshing, linear_elevation
from tests.helpers import make_sim

pytestmark = pytest.mark.regression


def test_the_tank_moves_and_the_gauge_follows_linear_theory(tmp_out):
    sim = make_sim(Sloshing, tmp_out, d0=0.02, W=0.06, H=0.16, gauge_x=0.06, t_end=0.8)
    kind0 = sim.ps.kind.to_numpy()[: sim.ps.n]
    wall_x0 = sim.ps.x.to_numpy()[: sim.ps.n][kind0 == 1, 0].copy()
    res = sim.run()
    assert res.summary["status"] == "ok", res.summary.get("reason")
    c = res.cols
    wall = c["kind"] == 1
    shift = sim.case.motion.state(res.summary["t_end"])[0][0]
    assert abs(shift) > 0.003                                   # the tank has moved by 1 cm
    assert np.mean(c["x"][wall][:, 0]) - np.mean(wall_x0) == pytest.approx(shift, abs=1e-9)
    m = res.summary["metrics"]
    assert m["n_penetrated"] == 0 and m["n_lost"] == 0
    p = sim.case.params
    t = np.asarray(res.probe_t)
    eta = np.asarray(res.probe_values["eta"]) - p.H
    xg = p.gauge_x - np.array([sim.case.motion.state(float(tt))[0][0] for tt in t])
    ref = linear_elevation(sim.case.motion, p.L, p.H, p.g, xg, t)
    # measured 1-2 mm apart at d0 = 0.02 (a quarter of d0 is the bound); the response reaches 8 mm by 0.75 s
    assert np.abs(ref).max() > 0.006
    assert np.abs(eta - ref).max() < 0.25 * p.d0
