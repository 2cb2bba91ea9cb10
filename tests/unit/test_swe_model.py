"""Level-0 model known answers: lake at rest, mass, linear wave speed, boundaries (open, inflow, level)."""
import math

import numpy as np
import pytest

from tisph.swe.model import SWEModel
from tisph.swe.simulation import cfl_dt

pytestmark = pytest.mark.unit
G = 9.81


def channel(nx, dx, h=1.0, bc=None, eta=None, ny=1, **kw):
    m = SWEModel(nx, ny, dx, dx, bc=bc or {}, **kw)
    depth = np.full((nx, ny), h)
    m.set_state(depth, np.zeros_like(depth) if eta is None else eta)
    return m


def test_lake_at_rest_with_islands_stays_exactly_at_rest():
    rng = np.random.default_rng(3)
    nx, ny = 40, 30
    X, Y = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    depth = 2.0 + 0.5 * rng.uniform(-1, 1, (nx, ny)) - 3.5 * np.exp(-((X - 12) ** 2 + (Y - 15) ** 2) / 20.0)
    assert (depth < 0).sum() > 10
    m = SWEModel(nx, ny, 1.0, 1.0, bc={"left": "open", "right": "open"})
    m.set_state(depth, np.zeros_like(depth), manning=0.03)
    dt = cfl_dt(1.0, 1.0, depth.max())
    for k in range(1000):
        m.step(dt, k * dt)
    s = m.state()
    assert np.abs(s["M"]).max() < 1e-12 and np.abs(s["N"]).max() < 1e-12
    assert np.abs(s["eta"][depth > 0]).max() < 1e-12


def test_closed_basin_conserves_volume():
    nx, ny, dx = 60, 40, 1.0
    X, Y = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    eta = 0.1 * np.exp(-((X - 20) ** 2 + (Y - 25) ** 2) / 30.0)
    depth = 1.0 + 0.3 * np.sin(X / 7.0)
    m = SWEModel(nx, ny, dx, dx)
    m.set_state(depth, eta, manning=0.02)
    v0 = (eta + depth).sum()
    dt = cfl_dt(dx, dx, 1.4)
    for k in range(400):
        m.step(dt, k * dt)
    assert abs(m.state()["D"].sum() - v0) / v0 < 1e-12


def _hump(nx, dx, x0, A=1e-3, w=2.0):
    x = dx * np.arange(nx)
    return x, A * np.exp(-((x - x0) / w) ** 2)


def test_linear_wave_travels_at_sqrt_gh():
    """A small hump splits into two halves moving at c = sqrt(g h) (leap-frog: phase error O((k dx)^2))."""
    nx, dx, h = 800, 0.1, 1.0
    x, e = _hump(nx, dx, 40.0)
    m = channel(nx, dx, h, eta=e[:, None])
    dt = cfl_dt(dx, dx, h)
    n = int(round(2.5 / dt))
    for k in range(n):
        m.step(dt, k * dt)
    eta = m.state()["eta"][:, 0]
    right = x > 40.0
    xp = x[right][np.argmax(eta[right])]
    assert abs(xp - (40.0 + math.sqrt(G * h) * n * dt)) < 2 * dx
    assert eta[right].max() == pytest.approx(0.5e-3, rel=0.05)


def test_open_boundary_lets_a_wave_out():
    """Radiation M = c eta is exact for a linear long wave hitting the boundary normally: what stays
    (reflection) must be small against the incoming half-hump."""
    nx, dx, h = 300, 0.1, 1.0
    x, e = _hump(nx, dx, 20.0)
    m = channel(nx, dx, h, eta=e[:, None], bc={"left": "open", "right": "open"})
    dt = cfl_dt(dx, dx, h)
    for k in range(int(round(9.0 / dt))):          # both halves are out by t = 20 m / c + width ~ 8 s
        m.step(dt, k * dt)
    assert np.abs(m.state()["eta"]).max() < 0.03 * 0.5e-3


def test_inflow_boundary_generates_the_incident_wave():
    """Characteristic inflow eta_in(t): in a long channel with an open far end the wave inside has the
    incident amplitude (no reflection to double it)."""
    nx, dx, h, A, T = 400, 0.1, 1.0, 1e-3, 4.0
    m = channel(nx, dx, h, bc={"left": "inflow", "right": "open"})
    dt = cfl_dt(dx, dx, h)
    gauge = []
    n = int(round(12.0 / dt))
    for k in range(n):
        t = (k + 1) * dt
        m.step(dt, k * dt, levels=(A * math.sin(2 * math.pi * (t + 0.5 * dt) / T), 0, 0, 0))
        if t > 8.0:
            gauge.append(m.eta.to_numpy()[100, 0])
    assert max(gauge) == pytest.approx(A, rel=0.05)
    assert min(gauge) == pytest.approx(-A, rel=0.05)


def test_level_boundary_holds_the_given_level():
    nx, dx, h = 100, 0.1, 1.0
    m = channel(nx, dx, h, bc={"left": "level", "right": "open"})
    dt = cfl_dt(dx, dx, h)
    for k in range(int(round(5.0 / dt))):
        m.step(dt, k * dt, levels=(2e-3, 0, 0, 0))
    eta = m.state()["eta"][:, 0]
    # a step of 2 mm has entered the channel; the first cell sits at the imposed level
    assert eta[0] == pytest.approx(2e-3, rel=0.05)
    assert eta[30] == pytest.approx(2e-3, rel=0.1)


def test_manning_friction_decays_a_uniform_current():
    """Spatially uniform current in a wide channel (periodic-like: fluxes uniform, depth constant):
    dM/dt = -g n^2 M|M| / D^(7/3) has the exact solution M(t) = M0 / (1 + k M0 t), k = g n^2 / D^(7/3).
    Walls stop the ends; the middle of a long channel sees the uniform solution until the wall signal arrives."""
    nx, dx, h, n_m, M0 = 2000, 1.0, 1.0, 0.03, 0.5
    m = SWEModel(nx, 1, dx, dx)
    depth = np.full((nx, 1), h)
    M = np.full((nx + 1, 1), M0)
    M[0] = M[-1] = 0.0
    m.set_state(depth, np.zeros_like(depth), M=M, manning=n_m)
    dt = 0.05
    n = 200                                         # 10 s: the walls' signal travels 31 m of the 1000 m half
    for k in range(n):
        m.step(dt, k * dt)
    k_f = G * n_m ** 2 / h ** (7 / 3)
    # the flux at step n is M^{n+1/2}: t = (n + 1/2) dt, M0 at t = dt/2
    exact = M0 / (1 + k_f * M0 * n * dt)
    assert m.state()["M"][nx // 2, 0] == pytest.approx(exact, rel=2e-3)


@pytest.mark.parametrize("form, tol", [("downstream", 0.01), ("face", None)])
def test_uniform_current_on_a_curved_bed_has_the_exact_convection(form, tol):
    """A uniform current u over a parabolic bed (flat surface): d(u^2 D)/dx = u^2 h'(x) exactly. Upwinding the
    face flux M^2/D (TUNAMI-N2, "face") shifts the derivative by dx/2, a drag of u^2 (dx/2) |h''| that does
    not vanish for the uniform current (the Thacker damping); u^2 times the downstream cell depth
    ("downstream") differences two cell depths across the face and is centred."""
    nx, dx, U, a = 80, 0.02, 0.5, 1.0
    xc = (np.arange(nx) - nx / 2 + 0.5) * dx
    depth = 0.1 * (1.0 - (xc / a) ** 2)                   # 0.06 .. 0.1 m, no dry cell
    m = SWEModel(nx, 1, dx, dx, convection_depth=form)
    M = np.zeros((nx + 1, 1))
    Df = 0.5 * (depth[:-1] + depth[1:])
    M[1:-1, 0] = U * Df
    m.set_state(depth[:, None], np.zeros((nx, 1)), M=M)
    dt = 1e-4
    m.momentum(dt, *m._kinds, 0.0, 0.0, 0.0, 0.0)
    conv = (M[:, 0] - m.Mn.to_numpy()[:, 0]) / dt
    xf = (np.arange(nx + 1) - nx / 2) * dx
    exact = U ** 2 * (-0.2 * xf / a ** 2)
    inner = slice(3, nx - 2)
    err = np.abs(conv[inner] - exact[inner]).max() / np.abs(exact[inner]).max()
    drag = U ** 2 * dx / 2 * 0.2 / a ** 2 / np.abs(exact[inner]).max()   # the first-order shift
    if tol is None:
        assert err == pytest.approx(drag, rel=0.1)         # the known first-order error of the face form
    else:
        assert err < tol * drag


def test_cross_convection_reads_a_shoreline_film_with_its_own_depth():
    """A current (U, V) = (0.3, 0.5) m/s over a film of 2 um next to 5 mm deep water. The cross term
    d(u v D)/dy of the deep row's x-faces takes v on the film row from the y-faces' discharge over their own
    depth; dividing that discharge by the film's x-face depth (what the face form does) reads v ~ 600 V and
    once turned Thacker's receding shoreline into 100 m/s films. The tendency stays within the physical
    scale u (u D_x + v D_y), here about U V (5 mm) / dy."""
    nx, ny, dx, U, V = 8, 4, 0.02, 0.3, 0.5
    D = np.array([0.0, 2e-6, 5e-3, 5e-3])[None, :].repeat(nx, 0)
    h = np.full((nx, ny), 0.01)
    eta = D - h
    M = np.zeros((nx + 1, ny))
    N = np.zeros((nx, ny + 1))
    M[1:-1] = U * D[1:]                       # uniform depth along x: the face depth is the cell depth
    N[:, 1:-1] = V * 0.5 * (D[:, :-1] + D[:, 1:])
    tend = []
    for conv in (True, False):
        m = SWEModel(nx, ny, dx, dx, convection=conv, eps_dry=1e-7)
        m.set_state(h, eta, M=M, N=N)
        dt = 1e-6                              # the positivity cap 0.25 D dx / dt stays far away
        m.momentum(dt, *m._kinds, 0.0, 0.0, 0.0, 0.0)
        tend.append(m.Mn.to_numpy())
    conv_x = (tend[1] - tend[0]) / dt          # = d(u^2 D)/dx + d(u v D)/dy at each x-face
    scale = U * V * 5e-3 / dx
    assert np.abs(conv_x[2:-2, 2]).max() < 2.0 * scale


@pytest.mark.parametrize("axis", ["x", "y"])
def test_a_receding_shoreline_face_advects_with_its_own_velocity(axis):
    """A uniform current u = 0.5 m/s leaves a shoreline toward deeper water (flat surface, depth rising 2 mm
    per cell from a film of 2 mm). Every wet face's momentum flux difference is u^2 (D_downstream - D_upstream)
    / dx = u^2 h' (the exact d(u^2 D)/dx), the face behind the last wet cell included: its upstream face is
    dry, so it advects with its own velocity (otherwise it would keep its discharge while the film drains,
    and u = M / D_f would grow: Thacker's receding tail)."""
    n, dx, U = 12, 0.02, 0.5
    depth = 0.002 * (np.arange(n) - 2.0)            # cells 0-2 dry land (h <= 0), cell 3 a 2 mm film
    D = np.maximum(depth, 0.0)
    q = np.zeros(n + 1)
    for k in range(1, n):                           # face k between cells k-1 and k
        if D[k - 1] > 0 and D[k] > 0:
            q[k] = U * 0.5 * (D[k - 1] + D[k])
    if axis == "x":
        m = SWEModel(n, 1, dx, dx, eps_dry=1e-6)
        m.set_state(depth[:, None], np.zeros((n, 1)), M=q[:, None])
    else:
        m = SWEModel(2, n, dx, dx, eps_dry=1e-6)    # two identical columns
        m.set_state(np.repeat(depth[None, :], 2, 0), np.zeros((2, n)), N=np.repeat(q[None, :], 2, 0))
    dt = 1e-6                                       # the positivity cap stays far away
    m.momentum(dt, *m._kinds, 0.0, 0.0, 0.0, 0.0)
    new = m.Mn.to_numpy()[:, 0] if axis == "x" else m.Nn.to_numpy()[0, :]
    tend = (q - new) / dt
    exact = U ** 2 * 0.002 / dx                     # u^2 h' = 0.025 m^2/s^2
    assert tend[5:n] == pytest.approx(exact, rel=1e-9)          # faces behind wet faces: the exact term
    front = 4                                       # the face between the film (cell 3) and cell 4
    assert tend[front] == pytest.approx(exact, rel=1e-9)


class _FullSweep(SWEModel):
    """The same model sweeping every cell and face each step (the reference for the active spans)."""

    def step(self, dt, t, levels=(0.0, 0.0, 0.0, 0.0), arrival=1e30):
        kL, kR, kB, kT = self._kinds
        self.activity(kL, kR, kB, kT)
        self.lo.fill(0)
        self.hi.fill(self.ny)
        self.continuity(dt, t + dt, arrival)
        self.momentum(dt, kL, kR, kB, kT, *[float(v) for v in levels])
        self.commit()


@pytest.mark.parametrize("form", ["downstream", "face"])
def test_the_active_spans_give_the_full_sweep_bit_for_bit(form):
    """A bowl whose water sloshes over dry land (moving shoreline, thin films on the land) and a beach flooded
    from a ``level`` boundary over dry cells: sweeping only the rows' spans of wet cells and cells with flow
    gives every field and map of the full sweep exactly, while skipping a large part of the grid."""
    n = 60
    x = 0.02 * np.arange(n)
    X, Y = np.meshgrid(x, x, indexing="ij")
    r2 = (X - x.mean()) ** 2 + (Y - x.mean()) ** 2
    bowl = 0.1 * (1.0 - r2 / (0.3 * x.max()) ** 2)
    film = np.where(bowl < 0, -bowl + 5e-6 * (np.arange(n * n).reshape(n, n) % 3), 0.02 * (X - x.mean()) / x.max())
    beach = 0.05 - 0.1 * X / x.max()
    scenes = [(bowl, film, None, lambda t: (0.0, 0.0, 0.0, 0.0), 0.01),
              (beach, np.zeros_like(beach), {"left": "level", "bottom": "level", "top": "open"},
               lambda t: (0.03 + 0.02 * math.sin(3 * t), 0.0, 0.02 * math.sin(2 * t), 0.0), 0.02)]
    for depth, eta, bc, levels, manning in scenes:
        ms = [C(n, n, 0.02, 0.02, bc=bc, convection_depth=form) for C in (SWEModel, _FullSweep)]
        for m in ms:
            m.set_state(depth, eta, manning=manning)
        dt = 0.5 * cfl_dt(0.02, 0.02, 0.2)
        active = []
        for k in range(300):
            before = ms[0].active_sum[None]
            for m in ms:
                m.step(dt, k * dt, levels((k + 1) * dt))
            active.append((ms[0].active_sum[None] - before) / n ** 2)
        a, b = ms[0].state(), ms[1].state()
        for q in a:
            assert np.array_equal(a[q], b[q]), q
        ma, mb = ms[0].maps(), ms[1].maps()
        for q in ma:
            assert np.array_equal(ma[q], mb[q], equal_nan=True), q
        assert max(active[10:]) < 0.8                       # the dry land is skipped
