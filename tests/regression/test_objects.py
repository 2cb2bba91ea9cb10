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
