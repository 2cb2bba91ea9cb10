"""No fluid through a wall: a 5 m/s jet into a closed box's corner and onto a block's edge
(tests/regression/sites/jets.py) at two resolutions keeps every particle inside the box and outside the block."""
import os

import pytest

from tisph.registry import load_case
from tests.helpers import make_sim

pytestmark = pytest.mark.regression
SITE = os.path.join(os.path.dirname(__file__), "sites", "jets.py")


@pytest.mark.parametrize("target", ["corner", "edge"])
@pytest.mark.parametrize("d0", [0.02, 0.01])
def test_a_fast_jet_stays_out_of_the_walls(tmp_out, target, d0):
    # measured before the collided velocity was guarded: 1 particle behind the wall at the corner (both d0),
    # 11 at the edge at d0 = 0.01
    sim = make_sim(load_case(SITE), tmp_out, d0=d0, target=target)
    res = sim.run()
    s = res.summary
    assert s["status"] == "ok", s.get("reason")
    assert s["metrics"]["n_lost"] == 0
    assert s["t_end"] == pytest.approx(0.15)
