"""Moving-wall kinematics, probes (gauge height, wall sensor, velocity) and the Smagorinsky eddy viscosity."""
import math

import numpy as np
import pytest

from cases.hydrostatic import Hydrostatic
from tests.helpers import make_sim
from tisph.case import Probe
from tisph.motion import Linear, Sinusoidal, Tabulated
from tisph.simulation.probes import ProbeSet, disk_points, surface_height

pytestmark = pytest.mark.unit


def _fd(m, t, e=1e-6):
    return (m.displacement(t + e) - m.displacement(t - e)) / (2 * e)


@pytest.mark.parametrize("motion", [Linear((0, 0, 3.46), 0.0, 0.2), Linear((1.0, 0, 0), 0.1, 0.5, ramp=0.05),
                                    Sinusoidal(1.57, math.pi, 0.4 * math.pi, (1, 0, 0))])
def test_motion_velocity_is_the_derivative_of_displacement(motion):
    for t in (0.03, 0.12, 0.13, 0.31, 0.47, 0.8):
        d, v, a = motion.state(t)
        assert np.allclose(_fd(motion, t), v, atol=1e-6)
        dv = (motion.state(t + 1e-6)[1] - motion.state(t - 1e-6)[1]) / 2e-6
        assert np.allclose(dv, a, atol=1e-4)


def test_linear_motion_travel_and_stop():
    m = Linear((0, 0, 2.0), 0.0, 0.3, ramp=0.1)
    assert np.allclose(m.displacement(1.0), [0, 0, 2.0 * (0.3 - 0.1)])     # trapezoid area
    assert np.allclose(m.state(1.0)[1], 0.0)
    lo, hi = m.extent(0.0, 1.0)
    assert hi[2] == pytest.approx(0.4) and lo[2] == 0.0
    with pytest.raises(ValueError):
        Linear((1, 0, 0), 0.0, 0.1, ramp=0.06)


def test_tabulated_motion_reproduces_a_polynomial():
    t = np.linspace(0, 1, 41)
    x = np.column_stack([t ** 3, 0 * t, 0 * t])
    m = Tabulated(t, x)
    d, v, a = m.state(0.5)
    assert d[0] == pytest.approx(0.125, abs=1e-4) and v[0] == pytest.approx(0.75, abs=2e-3)


def test_disk_points_lie_on_the_disk_with_equal_area():
    p = disk_points((1, 2, 3), (1, 0, 0), 0.01)
    assert len(p) == 19 and np.allclose(p[:, 0], 1.0)
    r = np.linalg.norm(p[:, 1:] - [2, 3], axis=1)
    assert r.max() <= 0.01 + 1e-12
    # equal area: the mean of r^2 over the disk is R^2 / 2
    assert np.mean(r ** 2) == pytest.approx(0.5 * 0.01 ** 2, rel=0.03)


def test_surface_height_interpolates_the_half_crossing():
    z = np.linspace(0, 1, 11)
    phi = np.clip(1.0 - (z - 0.3) / 0.2, 0, 1)           # 1 below 0.3, 0 above 0.5: crossing at 0.4
    assert surface_height(z, phi) == pytest.approx(0.4)
    assert surface_height(z, np.zeros_like(z)) == 0.0


def test_surface_height_bed_layer_ignores_water_above_an_air_gap():
    """A sheet under a lid (phi = 1 from 0.85 up) above water standing 0.4 deep, whose fraction is below 1/2
    at the bed itself (the kernel reaches into the floor): the top surface is the sheet's top, the bed
    layer the water's 0.4; with the water's lowest wet sample farther than bed_gap from the bed, or a dry
    bed under the sheet, the bed layer reads z[0]."""
    z = np.linspace(0, 1, 11)
    water = np.clip(1.0 - (z - 0.3) / 0.2, 0, 1)
    water[0] = 0.45
    phi = water + (z >= 0.85)
    assert surface_height(z, phi) == pytest.approx(1.0)
    assert surface_height(z, phi, layer="bed", bed_gap=0.1) == pytest.approx(0.4)
    assert surface_height(z, phi, layer="bed", bed_gap=0.05) == 0.0
    assert surface_height(z, (z >= 0.85).astype(float), layer="bed", bed_gap=0.1) == 0.0
    assert surface_height(z, np.ones_like(z), layer="bed") == 1.0


@pytest.fixture(scope="module")
def tank(tmp_path_factory):
    sim = make_sim(Hydrostatic, str(tmp_path_factory.mktemp("probes")), d0=0.02, alpha=0.0)
    sim.scheme.prepare()
    sim.scheme.step()
    return sim


def test_gauge_reads_the_still_water_level(tank):
    """Fluid fills z in [0, H] (particle faces); the phi = 1/2 crossing is the surface within d0/4."""
    p = tank.params
    ps = ProbeSet(tank.ps, tank.grid, tank.cfg.h, p.d0, p.rho0,
                  [Probe("g", (p.L / 2, p.W / 2, 0.0), "elevation", z_range=(0.0, 0.3)),
                   Probe("u", (p.L / 2, p.W / 2, 0.1), "velocity")], walls=tank.scheme.walls)
    row = ps.sample()
    assert ps.columns == ["g", "u_u", "u_v", "u_w"]
    assert row[0] == pytest.approx(p.H, abs=0.25 * p.d0)
    assert np.all(np.abs(row[1:]) < 1e-3)


def test_wall_sensor_reads_hydrostatic_pressure_at_the_floor(tank):
    p = tank.params
    ps = ProbeSet(tank.ps, tank.grid, tank.cfg.h, p.d0, p.rho0,
                  [Probe("s", (p.L / 2, p.W / 2, 0.0), "pressure", radius=0.005, normal=(0, 0, -1)),
                   Probe("wall_side", (0.0, p.W / 2, 0.1), "pressure", normal=(-1, 0, 0))], walls=tank.scheme.walls)
    s, side = ps.sample()
    rg = p.rho0 * p.g
    assert s == pytest.approx(rg * p.H, rel=0.01)
    assert side == pytest.approx(rg * (p.H - 0.1), rel=0.02)


def test_smagorinsky_viscosity_of_a_shear_flow(tmp_path):
    """u = (gamma z, 0, 0): the particle strain rate (2.42) is gamma in the interior, nu_T = (Cs d0)^2 gamma."""
    sim = make_sim(Hydrostatic, str(tmp_path), d0=0.02, les=True)
    sch = sim.scheme
    sch.prepare()
    gamma = 3.0
    c = sim.ps.to_numpy()
    n = sim.ps.n
    v = c["v"]
    v[:n, 0] = np.where(c["kind"][:n] == 0, gamma * c["x"][:n, 2], 0.0)
    sim.ps.v.from_numpy(v)
    sch.les.eddy_viscosity(n)
    nut = sch.nu_t.to_numpy()[:n]
    x = c["x"][:n]
    p = sim.params
    interior = (c["kind"][:n] == 0) & np.all(np.abs(x - [p.L / 2, p.W / 2, p.H / 2]) < [0.05, 0.05, 0.05], axis=1)
    assert interior.sum() > 8
    expect = (0.2 * p.d0) ** 2 * gamma
    assert np.allclose(nut[interior], expect, rtol=0.03)


@pytest.mark.parametrize("offset", [0.0, 0.3, 0.5, 0.9])
def test_box_share_gives_the_fluid_volume_of_a_lattice_at_any_offset(offset):
    """A lattice of spacing d0 filling more than the box: the cube shares add up to the box volume / d0^3 (the
    sharp count of centres would change by a whole column of 5 x 4 particles as the offset moves)."""
    from tisph.simulation.simulation import box_share
    d0 = 0.1
    g = (np.arange(-5, 25) + 0.5 + offset) * d0
    x = np.stack(np.meshgrid(g, (np.arange(4) + 0.5) * d0, (np.arange(5) + 0.5) * d0, indexing="ij"),
                 axis=-1).reshape(-1, 3)
    lo, hi = np.array([0.6, 0.0, 0.0]), np.array([1.6, 0.4, 0.5])
    w = box_share(x, lo, hi, d0)
    assert w.sum() == pytest.approx(10 * 4 * 5, rel=1e-12)
    assert np.all((w >= 0) & (w <= 1))
    # a particle centred on the box's face counts by half
    assert box_share(np.array([[0.6, 0.2, 0.25]]), lo, hi, d0)[0] == pytest.approx(0.5)


def _werner_wengle_ut2(u, y, nu):
    """u_tau^2 of the Werner-Wengle wall law, solved here by bisection on u+ = 8.3 y+^(1/7) (or u+ = y+)."""
    lo, hi = 1e-8, u
    for _ in range(200):
        ut = 0.5 * (lo + hi)
        yp = y * ut / nu
        up = yp if yp <= 8.3 ** (7.0 / 6.0) else 8.3 * yp ** (1.0 / 7.0)
        lo, hi = (ut, hi) if ut * up < u else (lo, ut)
    return ut * ut


def _sliding_layers(tmp_path, d0, U, nu, film=False):
    """Water sliding at U over the slip floor of a 0.4 x 0.4 m tank with ``wall_friction = werner_wengle``
    (a film of one layer with ``film``): the acceleration per particle beyond gravity, positions and fluid
    mask, after one predictor."""
    from tisph.kinds import GONE
    sim = make_sim(Hydrostatic, str(tmp_path), d0=d0, L=0.4, W=0.4, H=0.1, nu=nu, alpha=0.0,
                   wall_friction="werner_wengle")
    sch = sim.scheme
    if film:
        c = sim.ps.to_numpy()
        k = c["kind"]
        k[: sim.ps.n][(k[: sim.ps.n] == 0) & (c["x"][: sim.ps.n, 2] > d0)] = GONE
        sim.ps.from_numpy({"kind": k})
    sch.prepare()                       # sorts the particles (drops the GONE) and builds the neighbour lists
    c = sim.ps.to_numpy()
    n = sim.ps.n
    fl = c["kind"][:n] == 0
    v = c["v"]
    v[:n, 0] = np.where(fl, U, 0.0)
    sim.ps.v.from_numpy(v)
    sch.wall_velocity(n)
    sch.predictor.predict(n)
    a = (sch.vs.to_numpy()[:n] - v[:n]) / sch.dt - np.array(sim.cfg.gravity)
    x = c["x"][:n]
    mid = fl & np.all(np.abs(x[:, :2] - [0.2, 0.2]) < 2.5 * sim.cfg.h, axis=1)
    return sim, a, x, v, mid


@pytest.mark.parametrize("film", [False, True])
def test_werner_wengle_wall_friction_gives_the_wall_stress(tmp_path, film):
    """Water sliding at U over a slip floor: a particle at height y loses w(y) u_tau(U, y)^2 of acceleration,
    u_tau from the wall law at y. The weights w of the particle layers above a unit floor area add up to 1,
    for a deep layer and for a one-layer film alike, so the water loses tau_w = rho0 u_tau^2 of momentum per
    unit area and second. At rest, or moving normal to the wall: no stress."""
    d0, U, nu = 0.02, 1.5, 1.0e-6
    sim, a, x, v, mid = _sliding_layers(tmp_path, d0, U, nu, film)
    h = sim.cfg.h
    wsum, layers = 0.0, 0
    for y in np.unique(np.round(x[mid, 2], 9)):
        layer = mid & (np.abs(x[:, 2] - y) < 1e-6)
        assert np.allclose(a[layer, 1:], 0.0, atol=1e-9)          # against the slip velocity only
        w = -a[layer, 0] / _werner_wengle_ut2(U, y, nu)
        assert np.allclose(w, w[0], rtol=1e-9)                    # the same in the whole layer
        if y > 2 * h:
            assert np.allclose(a[layer, 0], 0.0, atol=1e-9)       # beyond the kernel's reach
        wsum += w[0] * d0
        layers += 1
    assert layers == (1 if film else 5)
    # 0.992 for the column (a wall piece hands its force to the fluid in the marker's support, a fluid particle
    # takes it from the wall particles in its own), 0.9994 for the film
    assert wsum == pytest.approx(1.0, abs=0.015)
    # water moving into the floor (normal to it) feels no wall stress
    n = sim.ps.n
    fl = sim.ps.to_numpy()["kind"][:n] == 0
    v[:n, 0] = 0.0
    v[:n, 2] = np.where(fl, -0.5, 0.0)
    sim.ps.v.from_numpy(v)
    sim.scheme.wall_velocity(n)
    sim.scheme.predictor.predict(n)
    a = (sim.scheme.vs.to_numpy()[:n] - v[:n]) / sim.scheme.dt - np.array(sim.cfg.gravity)
    assert np.allclose(a[mid, :2], 0.0, atol=1e-9)            # (the Morris term acts along z only)
