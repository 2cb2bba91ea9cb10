"""Level-0 sources: Okada (1985) through okada-wrapper against published values and the point-source limit;
boundary time series from a file; instantaneous seafloor uplift."""
import math

import numpy as np
import pytest

from tisph.case import CaseError
from tisph.swe import sources

pytestmark = pytest.mark.unit

# Okada (1985), Table 2, case 2: x = 2, y = 3, d = 4 (depth of the reference point, the lower edge),
# dip 70 deg, L = 3, W = 2, unit dislocation, Poisson ratio 0.25 (lambda = mu); (ux, uy, uz) at z = 0.
TABLE2_CASE2 = {
    (1.0, 0.0, 0.0): (-8.689e-3, -4.298e-3, -2.747e-3),     # strike-slip
    (0.0, 1.0, 0.0): (-4.682e-3, -3.527e-2, -3.564e-2),     # dip-slip
    (0.0, 0.0, 1.0): (-2.660e-4, +1.056e-2, +3.214e-3),     # tensile
}


@pytest.fixture(scope="module")
def okada():
    return pytest.importorskip("okada_wrapper", reason="optional extra: pip install okada-wrapper")


@pytest.mark.parametrize("disl", list(TABLE2_CASE2))
def test_dc3d_matches_okada_1985_table2(okada, disl):
    u = sources.okada_displacement(2.0, 3.0, 0.0, 0.0, 4.0, 70.0, (0.0, 3.0), (0.0, 2.0), disl)
    # the table gives 4 significant digits
    np.testing.assert_allclose(u[:, 0], TABLE2_CASE2[disl], rtol=0, atol=6e-6)


@pytest.mark.parametrize("rake, disl", [(0.0, (1.0, 0.0, 0.0)), (90.0, (0.0, 1.0, 0.0))])
def test_fault_frame_maps_to_table2(okada, rake, disl):
    """A fault striking east (strike 90) whose upper-edge centre is at (L/2, W cos dip), upper-edge depth
    d - W sin(dip): its uplift at (2, 3) is the table's uz (geographic frame = Okada's for strike 90)."""
    dip = 70.0
    f = sources.Fault(x=1.5, y=2.0 * math.cos(math.radians(dip)), depth=4.0 - 2.0 * math.sin(math.radians(dip)),
                      strike=90.0, dip=dip, rake=rake, slip=1.0, length=3.0, width=2.0)
    uz = sources.fault_uplift(f, np.array([2.0]), np.array([3.0]))
    assert uz[0] == pytest.approx(TABLE2_CASE2[disl][2], abs=6e-6)


def test_small_fault_tends_to_point_source(okada):
    """Far from a small fault (size s << distance r) DC3D tends to the point source DC3D0 with potency
    slip * area; the relative difference is O((s/r)^2)."""
    from okada_wrapper import dc3d0wrapper
    alpha = 2.0 / 3.0
    s, depth, dip = 0.05, 4.0, 40.0
    for disl_k in (0, 1):
        disl = [0.0, 0.0, 0.0]
        disl[disl_k] = 1.0
        # finite fault centred on the reference point
        ok, u_f, _ = okada.dc3dwrapper(alpha, [3.0, -2.0, 0.0], depth, dip, [-s / 2, s / 2], [-s / 2, s / 2], disl)
        pot = [0.0, 0.0, 0.0, 0.0]
        pot[disl_k] = s * s
        ok0, u_p, _ = dc3d0wrapper(alpha, [3.0, -2.0, 0.0], depth, dip, pot)
        assert ok == 0 and ok0 == 0
        assert np.max(np.abs(u_f - u_p)) < 1e-3 * np.max(np.abs(u_p))


def test_uplift_symmetry_of_a_vertical_strike_slip_fault(okada):
    """Strike-slip on a vertical fault: uz changes sign when mirrored along strike and keeps it under the point
    reflection through the fault centre (the quadrant pattern), whatever the strike."""
    th = math.radians(30.0)
    f = sources.Fault(x=100.0, y=-50.0, depth=1.0e3, strike=30.0, dip=90.0, rake=0.0, slip=2.0, length=2e4,
                      width=1e4)
    s_hat = np.array([math.sin(th), math.cos(th)])
    r_hat = np.array([math.cos(th), -math.sin(th)])
    a, b = 6e3, 2.5e3
    P = [a * s_hat + b * r_hat, -a * s_hat + b * r_hat, -a * s_hat - b * r_hat]
    X = np.array([100.0 + q[0] for q in P])
    Y = np.array([-50.0 + q[1] for q in P])
    uz = sources.fault_uplift(f, X, Y)
    assert abs(uz[0]) > 1e-3
    assert uz[1] == pytest.approx(-uz[0], rel=1e-9)
    assert uz[2] == pytest.approx(uz[0], rel=1e-9)


def test_fault_errors(okada):
    f = sources.Fault(0, 0, -1.0, 0, 100.0, 0, 1, 1, 1)
    with pytest.raises(CaseError, match="dip"):
        sources.fault_uplift(f, np.zeros(1), np.zeros(1))


def test_seafloor_uplift_copies_to_the_sea_surface():
    depth = np.array([[10.0, 1.0, -2.0]])
    eta = np.zeros_like(depth)
    uz = np.array([[0.5, 2.0, 0.3]])
    d2, e2 = sources.apply_seafloor_uplift(depth, np.maximum(eta, -depth), uz)
    np.testing.assert_allclose(d2, [[9.5, -1.0, -2.3]])
    np.testing.assert_allclose(e2[0, :2], [0.5, 2.0])       # wet cells: the surface moves with the floor
    assert e2[0, 2] == pytest.approx(2.3)                    # land: eta = ground


def test_boundary_series_from_file(tmp_path):
    p = tmp_path / "wave.txt"
    p.write_text("time(s)  level(cm)\n0 0\n1 2\n2 -1\n")
    s = sources.BoundarySeries.from_file(str(p), scale=0.01)
    assert s(0.5) == pytest.approx(0.01)
    assert s(1.5) == pytest.approx(0.005)
    assert s(2.0) == pytest.approx(-0.01)
    assert s(2.5) == 0.0 and s.t_last == 2.0
    q = tmp_path / "bad.txt"
    q.write_text("t v\n0 0\n1 x\n")
    with pytest.raises(CaseError, match="not numbers"):
        sources.BoundarySeries.from_file(str(q))
    with pytest.raises(CaseError, match="increase"):
        sources.BoundarySeries([0, 0], [1, 2])


def test_solitary_wave_shape():
    x = np.linspace(-50, 50, 2001)
    eta, u = sources.solitary_wave(x, 0.02, 1.0, 0.0)
    assert eta.max() == pytest.approx(0.02)
    gam = math.sqrt(3 * 0.02 / 4)
    # eta = H/20 at x = arccosh(sqrt(20))/gamma (the BP1 definition of the wave's half-length)
    L = math.acosh(math.sqrt(20.0)) / gam
    assert np.interp(L, x, eta) == pytest.approx(0.001, rel=1e-3)
    np.testing.assert_allclose(u, -math.sqrt(9.81) * eta)


def test_okada_source_drives_a_run(okada, tmp_path):
    """An Okada uplift as the initial condition of a Level-0 run: the sea surface starts as the seafloor
    uplift on wet cells, the volume of water is conserved in the closed basin, and the hump spreads."""
    from tisph.swe.case import SWECase, SWEParams, SWEScene
    from tisph.swe.simulation import SWESimulation

    n, dx = 60, 2.0e3
    x = dx * np.arange(n)
    X, Y = np.meshgrid(x, x, indexing="ij")
    fault = sources.Fault(x=60e3, y=60e3, depth=5e3, strike=0.0, dip=20.0, rake=90.0, slip=5.0, length=40e3,
                          width=20e3)
    uz = sources.fault_uplift(fault, X, Y)

    class Quake(SWECase):
        name = "quake"

        def build(self):
            depth0 = np.full((n, n), 2000.0)
            depth, eta = sources.apply_seafloor_uplift(depth0, np.zeros_like(depth0), uz)
            return SWEScene(x0=0.0, y0=0.0, dx=dx, dy=dx, depth=depth, eta=eta)

    sim = SWESimulation(Quake(SWEParams(t_end=300.0)), str(tmp_path / "q"), quiet=True)
    res = sim.run()
    assert res.summary["status"] == "ok"
    assert uz.max() > 0.5 and uz.min() < 0                    # thrust: uplift and subsidence
    v0 = np.sum(res.scene.eta + res.scene.depth)
    assert abs(np.sum(res.state["D"]) - v0) / v0 < 1e-12
    assert np.abs(res.state["eta"]).max() < 0.8 * np.abs(uz).max()
    assert np.isfinite(res.maps["arrival_time"]).sum() > np.sum(uz > res.summary["arrival_threshold_m"])
