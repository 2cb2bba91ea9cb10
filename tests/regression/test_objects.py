"""Tank with objects at d0 = 0.02 for 0.1 s, and the bunny scene's geometry (fast tier).

Bounds: at d0 = 0.02 the objects are 2-4 particles across, yet the SGFGP closure is exact for a resting
column, so the fluid profile and the pressure on the objects' surfaces must stay within 2 % and 3 % of
hydrostatic (the issue's acceptance at d0 = 0.01 is 4 % and 6 %), nothing may enter the objects.
"""
import numpy as np
import pytest

from cases.bunny_static import BunnyStatic
from cases.hydrostatic_objects import HydrostaticObjects
from tests.helpers import make_sim
from tisph import data

pytestmark = pytest.mark.regression


def test_objects_coarse(tmp_out):
    sim = make_sim(HydrostaticObjects, tmp_out, d0=0.02, t_end=0.1)
    res = sim.run()
    s = res.summary
    assert s["status"] == "ok", s.get("reason")
    m = s["metrics"]
    assert m["p_profile_rel_l2"] < 0.02
    assert m["p_surface_rel_l2"] < 0.03
    assert m["n_surface_points"] > 50
    assert m["n_lost"] == 0 and m["n_penetrated"] == 0
    assert 0 < m["wall_band_fraction"] < 1


def test_bunny_scene_geometry():
    try:
        data.path("stanford_bunny", "bun_zipper.ply")
    except data.DataError as exc:
        pytest.skip(str(exc))
    case = BunnyStatic(BunnyStatic.Params(d0=0.02))
    sc = case.build()
    assert case.mesh.n_holes == 0            # the repaired copy is watertight
    assert np.all(case.mesh.sdf(sc.fluid_x) > 0)
    X = sc.wall_x - sc.wall_d[:, None] * sc.wall_n
    assert np.max(np.abs(case.solid.sdf(X))) < 1e-6
    assert len(case.points) == 6
    # every probe point lies on the bunny's surface
    P = np.array(list(case.points.values()))
    assert np.max(np.abs(case.mesh.sdf(P))) < 1e-9


def test_bunny_gates_shutters_close_the_slots():
    """The end walls above the gate slots start lifted by the slot height (the gates pass under them) and,
    once closed, sit exactly where the tank's own wall band is: the closed tank has no gap and no doubled
    particle."""
    from cases.bunny_gates import BunnyGates
    from tisph.geometry.scene import band_thickness
    try:
        data.path("stanford_bunny", "bun_zipper.ply")
    except data.DataError as exc:
        pytest.skip(str(exc))
    p = BunnyGates.Params(d0=0.02)
    case = BunnyGates(p)
    sc = case.build()
    t = band_thickness(p.d0, p.h_factor)
    names = [b.name for b in sc.bodies]
    assert names == ["shutter_left", "shutter_right", "gate_left", "gate_right"]
    fixed = sc.wall_body < 0
    for k, side in enumerate(((sc.wall_x[:, 0] < 0), (sc.wall_x[:, 0] > p.L))):
        mine = sc.wall_body == k
        slot = ((sc.wall_x[:, 2] > p.gate_z - t) & (sc.wall_x[:, 2] < p.gate_z) & (sc.wall_x[:, 1] > 0)
                & (sc.wall_x[:, 1] < p.W))
        assert not np.any(side & slot & (fixed | mine))       # open while the gates pass
        motion = sc.bodies[k].motion
        assert np.allclose(motion.displacement(0.0), 0.0)
        gate_out = sc.bodies[2 + k].motion.t_stop
        assert motion.t_start == pytest.approx(gate_out)       # it moves only once its gate is out
        closed = sc.wall_x[mine] + motion.displacement(case.t_closed)
        assert np.allclose(motion.displacement(case.t_closed), [0.0, 0.0, -t])
        # closed: the end wall is one lattice (the fixed lower part plus the shutter), no gap, no duplicate
        wall = np.concatenate([sc.wall_x[fixed & side], closed])
        keys = np.round(wall / (0.5 * p.d0)).astype(int)
        assert len(np.unique(keys, axis=0)) == len(keys)
        zs = np.unique(np.round(wall[:, 2] / p.d0 - 0.5).astype(int))
        assert np.all(np.diff(zs) == 1)                       # every lattice row from the floor band up
