"""Inflow-line record: layout, exact read-back of uniform and linear fields, time and arc-length
interpolation, and time alignment of u with eta in a run (linear seiche)."""
import math

import h5py
import numpy as np
import pytest

from tisph.swe.inflow import InflowLineWriter, InflowRecord, StaggeredSampler, resample_polyline

pytestmark = pytest.mark.unit


def test_polyline_spacing_and_normals():
    v = [(0.0, 0.0), (1.0, 0.0), (1.0, 0.55)]
    p, s, n = resample_polyline(v, 0.1)
    assert np.max(np.diff(s)) <= 0.1 + 1e-12
    np.testing.assert_allclose(np.hypot(*np.diff(p, axis=0).T), np.diff(s), atol=1e-12)
    assert any(np.allclose(q, (1.0, 0.0)) for q in p)          # vertices kept
    np.testing.assert_allclose(p[-1], (1.0, 0.55))
    assert s[-1] == pytest.approx(1.55)
    np.testing.assert_allclose(np.hypot(n[:, 0], n[:, 1]), 1.0)
    np.testing.assert_allclose(n[1], (0.0, 1.0))                # left of +x travel
    with pytest.raises(ValueError):
        resample_polyline([(0, 0)], 0.1)


def _grid():
    return dict(x0=0.0, y0=0.0, dx=0.1, dy=0.2, nx=30, ny=20)


def _linear_fields(g, t):
    """eta, D, M, N linear in x, y and t on the staggered grid (bilinear sampling is exact for them)."""
    xc = g["x0"] + g["dx"] * np.arange(g["nx"])
    yc = g["y0"] + g["dy"] * np.arange(g["ny"])
    xf = g["x0"] - 0.5 * g["dx"] + g["dx"] * np.arange(g["nx"] + 1)
    yf = g["y0"] - 0.5 * g["dy"] + g["dy"] * np.arange(g["ny"] + 1)
    h = 2.0 + 0.0 * xc[:, None] + 0.0 * yc[None, :]
    eta = 0.01 + 0.02 * xc[:, None] - 0.01 * yc[None, :] + 0.003 * t
    M = 0.3 + 0.05 * xf[:, None] + 0.02 * yc[None, :] - 0.01 * t
    N = -0.2 + 0.01 * xc[:, None] + 0.04 * yf[None, :] + 0.02 * t
    return h, eta, eta + h, M, N


def test_uniform_flow_reads_back_exactly(tmp_path):
    g = _grid()
    nx, ny = g["nx"], g["ny"]
    h = np.full((nx, ny), 2.0)
    eta = np.full((nx, ny), 0.1)
    M = np.full((nx + 1, ny), 0.42)
    N = np.full((nx, ny + 1), -0.21)
    path = str(tmp_path / "inflow_a.h5")
    w = InflowLineWriter(path, "a", [(0.5, 0.3), (2.5, 3.1)], 0.05, (0.0, 0.0, 0.1, 0.2, nx, ny), h)
    for t in (0.0, 0.5, 1.0):
        w.write(t, eta, eta + h, M, N)
    w.close()
    with InflowRecord.open(path) as r:
        assert r.attrs["d0"] == 0.05 and r.attrs["spacing"] <= 0.05
        np.testing.assert_allclose(r.times, [0.0, 0.5, 1.0])
        a = r.at(0.7)
        np.testing.assert_allclose(a["eta"], 0.1, rtol=1e-14)
        np.testing.assert_allclose(a["u"], 0.42 / 2.1, rtol=1e-14)
        np.testing.assert_allclose(a["v"], -0.21 / 2.1, rtol=1e-14)
        np.testing.assert_allclose(r.depth, 2.0, rtol=1e-14)
        t_hat = np.array([2.0, 2.8]) / math.hypot(2.0, 2.8)
        un = r.normal_velocity(0.3)
        np.testing.assert_allclose(un, (0.42 * -t_hat[1] + -0.21 * t_hat[0]) / 2.1, rtol=1e-12)
    with h5py.File(path) as f:
        assert {"polyline", "points", "s", "normal", "depth", "t", "eta", "u", "v", "D"} <= set(f)


def test_linear_fields_interpolate_exactly_in_space_and_time(tmp_path):
    g = _grid()
    path = str(tmp_path / "inflow_b.h5")
    h, *_ = _linear_fields(g, 0.0)
    verts = [(0.3, 0.5), (1.7, 1.1), (2.2, 3.0)]
    w = InflowLineWriter(path, "b", verts, 0.07, (g["x0"], g["y0"], g["dx"], g["dy"], g["nx"], g["ny"]), h)
    for t in (0.0, 1.0, 2.0):
        _, eta, D, M, N = _linear_fields(g, t)
        w.write(t, eta, D, M, N)
    w.close()
    with InflowRecord.open(path) as r:
        px, py = r.points[:, 0], r.points[:, 1]
        t = 1.25
        a = r.at(t)
        eta_ex = 0.01 + 0.02 * px - 0.01 * py + 0.003 * t
        np.testing.assert_allclose(a["eta"], eta_ex, atol=1e-13)
        # u = M/D is stored per output; in time the reader interpolates u linearly between outputs
        D1, D2 = 2.0 + eta_ex - 0.003 * 0.25, 2.0 + eta_ex + 0.003 * 0.75
        u1 = (0.3 + 0.05 * px + 0.02 * py - 0.01 * 1.0) / D1
        u2 = (0.3 + 0.05 * px + 0.02 * py - 0.01 * 2.0) / D2
        np.testing.assert_allclose(a["u"], 0.75 * u1 + 0.25 * u2, atol=1e-13)
        # along the line: linear between points (exact on a straight segment for a linear field)
        s_mid = 0.5 * (r.s[2] + r.s[3])
        b = r.sample(t, [s_mid])
        assert b["eta"][0] == pytest.approx(0.5 * (a["eta"][2] + a["eta"][3]), abs=1e-14)
        # clamped outside the record
        np.testing.assert_allclose(r.at(-1.0)["eta"], r.series("eta")[0])
        np.testing.assert_allclose(r.at(9.0)["eta"], r.series("eta")[-1])


def test_record_aligns_u_with_eta_in_a_seiche(tmp_path):
    """Linear seiche in a closed 1D basin: eta = A cos(k x) cos(w t), u = A w/(k h) sin(k x) sin(w t),
    k = pi/L, w = c k. The record's u (M averaged over the two leap-frog levels) must match the exact u at the
    record times within 0.1 % of its amplitude: one leap-frog level alone is dt/2 off in time, a phase error
    w dt / 2 = 0.28 % of the amplitude here, while 200 cells leave a dispersion error near 1e-5."""
    from tisph.swe.case import InflowLine, SWECase, SWEParams, SWEScene
    from tisph.swe.simulation import SWESimulation, cfl_dt

    L, h, A, nx = 10.0, 1.0, 1e-3, 200
    dx = L / nx
    k = math.pi / L
    c = math.sqrt(9.81 * h)
    w = c * k

    class Seiche(SWECase):
        name = "seiche"

        def build(self):
            x = 0.5 * dx + dx * np.arange(nx)          # cell centres; walls at 0 and L
            eta = A * np.cos(k * x)[:, None]
            dt = self.params.dt
            xf = dx * np.arange(nx + 1)
            M = (h * A * w / (k * h) * np.sin(k * xf) * math.sin(w * 0.5 * dt))[:, None]
            return SWEScene(x0=0.5 * dx, y0=0.0, dx=dx, dy=dx, depth=np.full((nx, 1), h), eta=eta, M=M,
                            inflow_lines=[InflowLine("mid", [(2.0, 0.0), (8.0, 0.0)], 0.5)])

    dt = cfl_dt(dx, dx, h)
    T = 2 * math.pi / w
    n = int(round(0.3 * T / dt))
    p = SWEParams(t_end=n * dt, dt=dt, record_every=0.05 * T, convection=False)
    sim = SWESimulation(Seiche(p), str(tmp_path / "run"), quiet=True)
    sim.run()
    with InflowRecord.open(str(tmp_path / "run" / "inflow_mid.h5")) as r:
        x = r.points[:, 0]
        for j, t in enumerate(r.times):
            if t == 0:
                continue
            u_ex = A * w / (k * h) * np.sin(k * x) * math.sin(w * t)
            e_ex = A * np.cos(k * x) * math.cos(w * t)
            assert np.max(np.abs(r.series("u")[j] - u_ex)) < 1e-3 * A * w / (k * h)
            assert np.max(np.abs(r.series("eta")[j] - e_ex)) < 1e-3 * A
