"""Virtual wave maker pieces: particle removal by the neighbour sort, records (interpolation, frames, zoom),
the capacity bound, and the cell queue of thesis 4.1 in a uniform flow."""

import h5py
import numpy as np
import pytest

from tisph.kinds import FLUID, GONE
from tisph.neighbors import NeighborGrid
from tisph.particles import ParticleSet
from tisph.vwm import InflowPlane, ISPHRecord, SWELineSource, UniformSource, VirtualWaveMaker, VWMRecorder, \
    WaveMakerSpec

pytestmark = pytest.mark.unit


def test_gone_particles_are_compacted_and_lists_stay_right():
    rng = np.random.default_rng(3)
    x = rng.uniform(0, 1, size=(400, 3))
    ps = ParticleSet(500)
    ps.add(x, FLUID, 1.0)
    grid = NeighborGrid(ps, np.zeros(3) - 0.1, np.ones(3) + 0.1, 0.2, max_neighbors=200)
    grid.update()
    kind = ps.kind.to_numpy()
    pid = ps.pid.to_numpy()[: ps.n]
    gone_pids = set(pid[::7].tolist())
    kind[: ps.n][np.isin(pid, list(gone_pids))] = GONE
    ps.kind.from_numpy(kind)
    grid.update()
    assert ps.n == 400 - len(gone_pids)
    assert grid.n_gone == len(gone_pids)
    live = ps.pid.to_numpy()[: ps.n]
    assert set(live.tolist()) == set(range(400)) - gone_pids          # stable ids, nobody duplicated
    xs = ps.x.to_numpy()[: ps.n]
    ref = {int(q): x[q] for q in live}
    assert np.allclose(xs, np.array([ref[int(q)] for q in live]))      # each particle kept its position
    lists = grid.neighbor_lists()
    for i in range(0, ps.n, 37):                                       # brute force check of some lists
        d = np.linalg.norm(xs - xs[i], axis=1)
        brute = set(np.nonzero((d < 0.2) & (np.arange(ps.n) != i))[0].tolist())
        assert set(lists[i].tolist()) == brute


def _plane(d0=0.1):
    return InflowPlane((1.0, 0.0, 0.0), (1.0, 0.0, 0.0), 0.6, 0.8, d0)


def _linear_sampler(points):
    """A fake field sampler: u = (1 + x + 2 y, 0.5 z, -y) with pressure 1000 (0.5 - z) + 10 x, phi of a
    water column up to z = 0.45 + 0.1 y (linear in s), so the record is exact for bilinear reading."""
    pts = np.asarray(points)
    state = {"t": 0.0}

    def sample():
        t = state["t"]
        x, y, z = pts[:, 0], pts[:, 1], pts[:, 2]
        u = np.stack([1 + x + 2 * y + t, 0.5 * z, -y], axis=1)
        p = 1000 * (0.5 - z) + 10 * x + 100 * t
        level = 0.45 + 0.1 * y + 0.05 * t
        phi = np.clip(0.5 + (level - z) / 0.1, 0, 1)
        return p, u, phi
    sample.state = state
    return sample


def test_recorder_reader_roundtrip_and_zoom(tmp_path):
    pl = _plane(0.1)
    holder = {}

    def factory(pts):
        holder["s"] = _linear_sampler(pts)
        return holder["s"]
    path = str(tmp_path / "rec.h5")
    rec = VWMRecorder(path, pl, factory, n_layers=4, rho0=1000.0, g=9.81)
    rec.record(0.0, solved=False)                       # before the first pressure solve: not recorded
    for t in (0.0, 1.0):
        holder["s"].state["t"] = t
        rec.record(t)
    rec.close()
    # read on a plane of half the spacing (zooming): same frame, finer rows
    fine = _plane(0.05)
    r = ISPHRecord(path, fine)
    assert r.d0 == 0.1 and r.has_pressure
    s, zl = fine.row_s_z()
    inner = (s > 0.05) & (s < 0.55) & (zl > 0.05) & (zl < 0.75)     # inside the record's centres
    u = r.velocity(0.5, s, zl)
    x = fine.point(np.full_like(s, -0.05), s, zl)
    # the record's u is at xi = -d0_ref / 2 = -0.05: the same x here
    exact = np.stack([1 + x[:, 0] + 2 * x[:, 1] + 0.5, 0.5 * x[:, 2], -x[:, 1]], axis=1)
    assert np.allclose(u[inner], exact[inner], atol=1e-5)             # float32 storage
    # two columns, xi = -d0_ref/2 and +d0_ref/2; the wave maker asks at its first fluid layer, xi = +d0/2
    assert np.allclose(r.u_xi, [-0.05, 0.05])
    for q in (0.025, 0.05, 0.3):                                       # 0.3: clamped to the last column
        uq = r.velocity(0.5, s, zl, q)
        xq = fine.point(np.full_like(s, min(q, 0.05)), s, zl)
        assert np.allclose(uq[inner, 0], 1 + xq[inner, 0] + 2 * xq[inner, 1] + 0.5, atol=1e-5)
    assert np.allclose(r.level(0.5, np.array([0.15, 0.35]), 0.025), lev_exact := 0.45 + 0.1 * np.array([0.15, 0.35])
                       + 0.025, atol=0.01)
    lev = r.level(0.5, np.array([0.15, 0.35]))
    assert np.allclose(lev, 0.45 + 0.1 * np.array([0.15, 0.35]) + 0.025, atol=0.01)
    xi = np.array([-0.2, 0.0, 0.12, 0.3])
    pz = r.pressure(0.25, xi, np.full(4, 0.3), np.full(4, 0.4))
    xg = 1.0 + xi
    assert np.allclose(pz, 1000 * (0.5 - 0.4) + 10 * xg + 25, rtol=1e-5)
    with pytest.raises(ValueError, match="not the wave maker's plane"):
        ISPHRecord(path, InflowPlane((1.5, 0.0, 0.0), (1.0, 0.0, 0.0), 0.6, 0.8, 0.1))
    # a version-1 record (u and level at xi = -d0/2 only, no column axis) reads as that one column
    old = str(tmp_path / "rec_v1.h5")
    with h5py.File(path) as f, h5py.File(old, "w") as g:
        g.attrs.update({k: v for k, v in f.attrs.items() if k != "u_xi"})
        g.attrs["version"] = 1
        g["t"] = f["t"][:]
        g["u"] = f["u"][:, 0]
        g["level"] = f["level"][:, 0]
    r1 = ISPHRecord(old, fine)
    assert np.allclose(r1.u_xi, [-0.05]) and not r1.has_pressure
    assert np.allclose(r1.velocity(0.5, s, zl, 0.025), u, atol=1e-12)      # whatever xi: the one column
    assert np.allclose(r1.level(0.5, np.array([0.15, 0.35]), 0.025), lev_exact, atol=0.01)


def _write_swe_record(path, x0, y0, length, n, eta, u, v):
    from tisph.swe import inflow
    with h5py.File(path, "w") as f:
        f.attrs.update(dict(format=inflow.FORMAT, version=inflow.VERSION, name="line", d0=length / (n - 1),
                            spacing=length / (n - 1), g=9.81))
        pts = np.column_stack([np.full(n, x0), y0 + np.linspace(0, length, n)])
        f["polyline"] = pts[[0, -1]]
        f["points"] = pts
        f["s"] = np.linspace(0, length, n)
        f["normal"] = np.tile([1.0, 0.0], (n, 1))
        f["depth"] = np.full(n, 0.5)
        f["t"] = np.array([0.0, 2.0])
        for k, val in (("eta", eta), ("u", u), ("v", v)):
            f[k] = np.array([np.full(n, val[0]), np.full(n, val[1])])
        f["D"] = 0.5 + f["eta"][:]


def test_swe_line_source(tmp_path):
    path = str(tmp_path / "inflow_line.h5")
    # Level-0 frame: the line at x = 101 from y = 50 to 50.6; Level-1 frame shifted by (-100, -50)
    _write_swe_record(path, 101.0, 50.0, 0.6, 7, eta=(0.0, 0.1), u=(0.2, 0.4), v=(0.0, 0.1))
    pl = _plane(0.1)
    src = SWELineSource(path, pl, z_still=0.5, xy_shift=(-100.0, -50.0))
    s, zl = pl.row_s_z()
    u = src.velocity(1.0, s, zl)
    assert np.allclose(u, [0.3, 0.05, 0.0])                  # depth-uniform, linear in time
    assert np.allclose(src.level(1.0, [0.3]), 0.55)
    assert np.allclose(src.pressure(1.0, [0.0], [0.3], [0.25]), 1000 * 9.81 * 0.3)
    with pytest.raises(ValueError, match="does not run along"):
        SWELineSource(path, pl, z_still=0.5, xy_shift=(0.0, 0.0))
    # a Level-1 run started at Level-0 time 0.5: its t = 0.5 is the record's t = 1
    late = SWELineSource(path, pl, z_still=0.5, xy_shift=(-100.0, -50.0), t_start=0.5)
    assert np.allclose(late.velocity(0.5, s, zl), u) and np.allclose(late.level(0.5, [0.3]), 0.55)
    with pytest.raises(ValueError, match="outside the record"):
        SWELineSource(path, pl, z_still=0.5, xy_shift=(-100.0, -50.0), t_start=99.0)


def test_a_polyline_record_drives_one_wave_maker_per_segment(tmp_path):
    """An L-shaped inflow line (up x = 0, then along y = 0.4): each segment's plane has the fluid on its right
    and its source reads that segment's points only."""
    from tisph.swe import inflow
    verts = [(0.0, 0.0), (0.0, 0.4), (0.3, 0.4)]
    pts, s, nrm = inflow.resample_polyline(verts, 0.05)
    path = str(tmp_path / "inflow_line.h5")
    eta = np.where(pts[:, 1] < 0.4 - 1e-9, 0.01, 0.02)          # 1 cm on the first segment, 2 cm on the second
    eta[np.isclose(pts[:, 1], 0.4) & np.isclose(pts[:, 0], 0.0)] = 0.015
    with h5py.File(path, "w") as f:
        f.attrs.update(dict(format=inflow.FORMAT, version=inflow.VERSION, name="line", d0=0.05, spacing=0.05,
                            g=9.81))
        f["polyline"], f["points"], f["s"], f["normal"] = np.array(verts), pts, s, nrm
        f["depth"] = np.full(len(s), 0.2)
        f["t"] = np.array([0.0, 1.0])
        for k, val in (("eta", eta), ("u", 0.1 + 0 * eta), ("v", 0 * eta)):
            f[k] = np.array([val, val])
        f["D"] = 0.2 + f["eta"][:]
    a, b = InflowPlane.along_polyline(verts, 0.3, 0.05, z=-0.2)
    assert np.allclose(a.n_f, [1, 0, 0]) and np.allclose(b.n_f, [0, -1, 0])     # the fluid on the right
    assert np.allclose(a.o, [0, 0, -0.2]) and np.allclose(b.o, [0, 0.4, -0.2]) and b.width == pytest.approx(0.3)
    sa, sb = (SWELineSource(path, pl, z_still=0.0) for pl in (a, b))
    assert np.allclose(sa.level(0.5, [0.025, 0.2, 0.325]), 0.2 + 0.01)
    assert np.allclose(sb.level(0.5, [0.075, 0.15, 0.275]), 0.2 + 0.02)
    assert np.allclose(sb.velocity(0.5, [0.1], [0.0])[0, :2], [0.1, 0.0])
    with pytest.raises(ValueError, match="runs against"):           # the fluid on the line's left
        SWELineSource(path, InflowPlane((0.3, 0.4, 0.0), (0.0, 1.0, 0.0), 0.3, 0.3, 0.05), z_still=0.0)
    with pytest.raises(ValueError, match="at least two"):
        InflowPlane.along_polyline([(0.0, 0.0)], 0.3, 0.05)


def test_capacity_bound_covers_the_releases():
    pl = _plane(0.1)
    spec = WaveMakerSpec(pl, UniformSource(u=(0.3, 0.0, 0.0), level=0.5))
    bound = VirtualWaveMaker.capacity_bound_for(spec, t_end=2.0, dt=0.01)
    rows = pl.n_s * 5                                         # rows below the level 0.5
    # 0.6 m of travel = 6 releases per wet row, plus the rows' cells
    assert bound >= rows * 6 + 3 * rows
    assert bound <= rows * 8 + 3 * pl.n_rows + 3 * pl.n_rows


def test_spec_validation():
    pl = _plane(0.1)
    assert WaveMakerSpec(pl, UniformSource(), version=3).validate()
    src = UniformSource()
    src.has_pressure = False
    assert any("version 1 needs" in e for e in WaveMakerSpec(pl, src, version=1).validate())
    assert any("level0_xi" in e for e in WaveMakerSpec(pl, UniformSource(), level0_xi=4.0).validate())
    assert not WaveMakerSpec(pl, UniformSource(), level0_xi=-0.5).validate()
    # where the Level-0 state is read: the first fluid layer in version 2, the front cells in version 1
    assert WaveMakerSpec(pl, UniformSource()).xi0 == 0.5
    assert WaveMakerSpec(pl, UniformSource(), version=1).xi0 == -0.5
    assert WaveMakerSpec(pl, UniformSource(), version=1, level0_xi=0.0).xi0 == 0.0
    with pytest.raises(ValueError, match="whole number of cells"):
        InflowPlane((0, 0, 0), (1, 0, 0), 0.65, 0.8, 0.1)
    with pytest.raises(ValueError, match="horizontal"):
        InflowPlane((0, 0, 0), (1, 0, 1), 0.6, 0.8, 0.1)


@pytest.mark.parametrize("top_row, created, dropped", [("fraction", 162, 18), ("centre", 144, 0)])
def test_released_volume_is_the_level0_flux(top_row, created, dropped):
    """Uniform inflow 0.3 m/s, level 0.45 m on cells of 0.1 m, 6 line positions, 2 s: 0.6 m of travel, six
    releases per wet row. "fraction": rows whose bottom is below the level (5), the top one half wet, releases
    half of its cells: 0.3 x 2 x 0.45 x 0.6 / 0.1^3 = 162, the Level-0 volume. "centre": the 4 rows whose
    centre is below the level, 144 (the level rounded down to 0.4 m)."""
    pl = _plane(0.1)
    spec = WaveMakerSpec(pl, UniformSource(u=(0.3, 0.0, 0.0), level=0.45), top_row=top_row)
    dt, n_steps = 0.01, 200
    ps = ParticleSet(VirtualWaveMaker.capacity_bound_for(spec, n_steps * dt, dt) + 100)
    vw = VirtualWaveMaker(ps, spec, mass=1.0, rho0=1000.0, gravity=(0.0, 0.0, -9.81))
    vw.start(0.0)
    wet_rows = 5 if top_row == "fraction" else 4
    assert int(vw.active_np.sum()) == 6 * wet_rows and ps.n == 3 * 6 * wet_rows
    for k in range(n_steps):
        t = k * dt
        vw.U_np = vw._level0(t + 0.5 * dt)[0]          # what set_kinematics gives the step (no scheme here)
        vw.advance(t, dt)
    assert vw.n_created == created and vw.n_dropped == dropped
    kind = ps.kind.to_numpy()[: ps.n]
    assert int((kind == FLUID).sum()) == created and int((kind == GONE).sum()) == dropped
    # the flux diagnostic is the same volume per second
    assert vw.volume_flux == pytest.approx(0.3 * 0.6 * (0.45 if top_row == "fraction" else 0.4), rel=1e-12)


def test_over_a_sloping_bed_each_column_starts_at_its_bed_and_releases_the_level0_volume():
    """Bed rising 0.03 m per line position (0 .. 0.15 m above the origin), level 0.45 m, 0.3 m/s, 20 s: each
    position's rows start at its bed, no cell lies below it, and the released volume is the Level-0 flux
    u (level - bed) through the line, within 1 % (one release per position of rounding)."""
    d0 = 0.1
    bed = 0.03 * np.arange(6)
    pl = InflowPlane((1.0, 0.0, 0.0), (1.0, 0.0, 0.0), 0.6, 0.8, d0, bed=bed)
    s, zl = pl.row_s_z()
    assert np.allclose(zl.reshape(6, 8)[:, 0], bed + 0.5 * d0)
    assert pl.zl_range() == (0.0, pytest.approx(0.95))
    spec = WaveMakerSpec(pl, UniformSource(u=(0.3, 0.0, 0.0), level=0.45))
    dt, n_steps = 0.01, 2000
    ps = ParticleSet(VirtualWaveMaker.capacity_bound_for(spec, n_steps * dt, dt) + 100)
    vw = VirtualWaveMaker(ps, spec, mass=1.0, rho0=1000.0, gravity=(0.0, 0.0, -9.81))
    vw.start(0.0)
    for k in range(n_steps):
        t = k * dt
        vw.U_np = vw._level0(t + 0.5 * dt)[0]
        vw.advance(t, dt)
    released = vw.n_created * d0 ** 3
    level0 = 0.3 * n_steps * dt * np.sum(0.45 - bed) * d0
    assert abs(released / level0 - 1.0) < 0.01, (released, level0)
    n = ps.n
    kind = ps.kind.to_numpy()[:n]
    x = ps.x.to_numpy()[:n]
    is_ = np.clip(np.floor(x[:, 1] / d0).astype(int), 0, 5)       # the line position (e_s = +y for N_f = +x)
    live = (kind != GONE)
    assert np.all(x[live, 2] >= bed[is_[live]] + 0.5 * d0 - 1e-12)      # cells and released water above the bed
    with pytest.raises(ValueError, match="one finite height per line position"):
        InflowPlane((1.0, 0.0, 0.0), (1.0, 0.0, 0.0), 0.6, 0.8, d0, bed=[0.0, 0.1])
