"""Probes on the ground: the run-up at a point and the inundation map, on particle positions over a known
ground (a plane rising at 1:10), against the values worked out by hand."""
import numpy as np
import pytest

from tisph.scene import Probe
from tisph.simulation.ground import GroundProbes

pytestmark = pytest.mark.unit
D0 = 0.01


def ground(x, y):
    return 0.1 * (np.asarray(x, float) - 1.0)          # the shore at x = 1, rising landward


def _layer(x0, x1, layers):
    """Fluid lattice over the ground from x0 to x1 (y in [0, 0.1)), ``layers`` particles deep."""
    xs = np.arange(x0 + D0 / 2, x1, D0)
    ys = np.arange(D0 / 2, 0.1, D0)
    X, Y, K = np.meshgrid(xs, ys, np.arange(layers), indexing="ij")
    Z = ground(X, Y) + (K + 0.5) * D0
    return np.column_stack([X.ravel(), Y.ravel(), Z.ravel()])


def test_runup_and_inundation_follow_the_wet_front():
    probes = [Probe("r", (1.2, 0.05, 0.0), kind="runup", radius=0.05, ground=ground),
              Probe("map", (0.9, 0.0, 0.0), kind="inundation", box_hi=(1.4, 0.1, 0.0), ground=ground)]
    gp = GroundProbes(probes, D0)
    assert gp.names() == ["r"]
    assert np.isnan(gp.sample(0.0, _layer(0.9, 1.1, 2))[0])          # the water ends 0.05 m short of the circle
    r = gp.sample(1.0, _layer(0.9, 1.22, 1))[0]                        # one layer up to x = 1.22
    assert r == pytest.approx(ground(1.215, 0.0), abs=1e-12)           # the highest particle column in reach
    gp.sample(2.0, _layer(0.9, 1.0, 3))                                 # recedes, deeper below the shore
    m = gp.maps[0].arrays()
    assert m["max_depth"].shape == (50, 10)
    i = lambda x: int((x - 0.9) / D0)                                   # noqa: E731
    # a cell's depth: top particle + d0/2 above the ground at the cell centre (the ground is linear: exact)
    assert m["max_depth"][i(0.95), 3] == pytest.approx(3 * D0)
    assert m["max_depth"][i(1.15), 3] == pytest.approx(D0)
    assert m["first_wet_time"][i(0.95), 3] == 0.0 and m["first_wet_time"][i(1.15), 3] == 1.0
    assert np.all(np.isnan(m["max_depth"][i(1.25):, :]))                # never reached


def test_ground_probes_need_their_ground_and_box():
    with pytest.raises(ValueError, match="ground elevation"):
        GroundProbes([Probe("r", (0, 0, 0), kind="runup", radius=0.1)], D0)
    with pytest.raises(ValueError, match="radius"):
        GroundProbes([Probe("r", (0, 0, 0), kind="runup", ground=ground)], D0)
    with pytest.raises(ValueError, match="box_hi"):
        GroundProbes([Probe("m", (0, 0, 0), kind="inundation", ground=ground)], D0)
