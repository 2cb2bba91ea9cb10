"""Tank with objects at d0 = 0.02 for 0.1 s, and the bunny scene's geometry (fast tier).

Bounds: at d0 = 0.02 the objects are 2-4 particles across, yet the SGFGP closure is exact for a resting
column, so the fluid profile and the pressure on the objects' surfaces must stay within 2 % and 3 % of
hydrostatic (the acceptance at d0 = 0.01 is 4 % and 6 %), nothing may enter the objects.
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
    thin = sc.wall_d == 0.0
    assert np.max(np.abs(case.solid.sdf(X[~thin]))) < 1e-6
    # the ears are thinner than d0 = 0.02 (6-12 mm): lattice points within d0 outside them stand for them,
    # each its own surface point (band.py); without them the ears would hold no wall particle
    assert 10 < thin.sum() == sc.notes["n_wall_thin"]
    st = case.solid.sdf(X[thin])
    assert np.all((st > 0) & (st < 0.02))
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


class _Shelf:
    """Water resting on a shelf 0.3 d0 thick that spans a 0.2 x 0.2 m tank."""

    @staticmethod
    def case():
        from dataclasses import dataclass

        from tisph.case import Case, ISPHParams
        from tisph.geometry import Box, Container
        from tisph.geometry.scene import solid_scene

        @dataclass
        class Params(ISPHParams):
            d0: float = 0.02
            dt: float = 1.0e-3
            t_end: float = 0.3
            output_every: float = 0.0

        class Shelf(Case):
            name = "thin_shelf"

            def build(self):
                d0 = self.params.d0
                self.shelf = Box((0.0, 0.0, 0.100), (0.2, 0.2, 0.106))
                solid = Container((0, 0, 0), (0.2, 0.2, 0.4)) | self.shelf
                sc, _ = solid_scene(solid, d0, self.params.h_factor, (0, 0, 0.12), (0.2, 0.2, 0.22),
                                    (-3 * d0, -3 * d0, -3 * d0), (0.2 + 3 * d0, 0.2 + 3 * d0, 0.4),
                                    wet_box=((0, 0, 0), (0.2, 0.2, 0.4)))
                return sc

        Shelf.Params = Params
        return Shelf


def test_water_rests_on_a_shelf_thinner_than_the_lattice(tmp_out):
    """0.1 m of water (500 particles) on a 6 mm shelf: at d0 = 0.02 no lattice point lies inside the shelf.
    With the thin-part wall particles (band.py: the lattice layers at z = 0.09 and 0.11, their surface at
    themselves) the water rests on it, as on any wall: after 0.3 s no particle is below the shelf's top
    face and none moves faster than 0.02 m/s (the resting-tank bound)."""
    cls = _Shelf.case()
    sim = make_sim(cls, tmp_out)
    res = sim.run()
    fl = res.fluid_mask()
    z = res.cols["x"][fl][:, 2]
    below = int((z < 0.106).sum())
    assert res.summary["status"] == "ok", res.summary.get("reason")
    assert res.summary["n_wall_thin"] >= 100           # at least the layer over the shelf
    assert below == 0
    assert float(np.linalg.norm(res.cols["v"][fl], axis=1).max()) < 0.02


def test_bunny_gates_level_theory_fills_the_tank_with_the_water_and_the_bunny():
    """The reference level of the bunny's hydrostatics: the 2,250 particles of d0 = 0.02 (0.018 m^3) and the
    bunny's 0.000753 m^3 above the floor (its mesh volume less the 2 mm sunk into the floor) fill the
    0.3 x 0.3 m tank to 0.20836 m; with less water, so that the bunny stands out of it, the level still
    balances the volumes: L W z = n d0^3 + V_bunny(0 < z' < z)."""
    from cases.bunny_gates import BunnyGates
    try:
        data.path("stanford_bunny", "bun_zipper.ply")
    except data.DataError as exc:
        pytest.skip(str(exc))
    case = BunnyGates(BunnyGates.Params(d0=0.02))
    case.build()
    v_mesh = case.mesh.volume()
    assert v_mesh == pytest.approx(7.552e-4, rel=1e-3)
    z = case.level_theory(2250, 0.02 ** 3)
    assert z == pytest.approx((0.018 + v_mesh) / 0.09, rel=2e-4)      # the sunk 2 mm: 2.5e-6 m^3
    assert z < (0.018 + v_mesh) / 0.09
    z = case.level_theory(500, 0.02 ** 3)
    assert 0.0444 < z < 0.1
    assert 0.09 * z == pytest.approx(500 * 0.02 ** 3 + case._bunny_volume_below(z), rel=1e-6)
