"""Particle shifting (Skillen et al. 2013; ``--set shifting=A``, and by default in the version-1 wave-maker
layers): after the step, each fluid particle off the free surface has moved by dt v^{n+1} plus
dr = -A h |v^{n+1}| dt grad C, grad C = sum_j V_j grad W_ij over its fluid and wetted wall neighbours at the
start of the step. Checked on a resting tank with one particle pushed 0.3 d0 toward its +x neighbour and a
uniform 0.1 m/s drift: the shift of every particle is the formula (computed here from the positions), the
pushed particle moves back toward its lattice site, its neighbour away from it, and particles of the
undisturbed lattice (no wall, surface or pushed particle in their support) do not shift."""
import numpy as np
import pytest

from cases.hydrostatic import Hydrostatic
from tests.helpers import make_sim
from tisph.kernels import cubic_dwdr_np
from tisph.kinds import FLUID, WALL

pytestmark = pytest.mark.regression

A, D0, DT = 2.0, 0.05, 1e-3


def test_shift_is_the_concentration_gradient_formula(tmp_out):
    sim = make_sim(Hydrostatic, tmp_out, d0=D0, dt=DT, L=0.6, W=0.6, H=0.4, t_end=DT, shifting=A,
                   shifting_max=0.5)
    sch, ps = sim.scheme, sim.ps
    n = ps.n
    x = ps.x.to_numpy()[:n].copy()
    kind = ps.kind.to_numpy()[:n]
    fl = kind == FLUID
    centre = np.array([0.3, 0.3, 0.2])
    k = int(np.argmin(np.where(fl, np.linalg.norm(x - centre, axis=1), np.inf)))
    j = int(np.argmin(np.where(fl, np.linalg.norm(x - (x[k] + [D0, 0, 0]), axis=1), np.inf)))
    xk0 = x[k].copy()
    x[k, 0] += 0.3 * D0
    ps.x.from_numpy(np.vstack([x, ps.x.to_numpy()[n:]]))
    v = ps.v.to_numpy()
    v[:n][fl] = [0.1, 0.0, 0.0]
    ps.v.from_numpy(v)
    pid0 = ps.pid.to_numpy()[:n].copy()
    sch.prepare()
    sch.step()
    # the neighbour sort reorders the arrays: back to the order of x by the stable ids
    at = np.empty(n, dtype=np.int64)
    at[ps.pid.to_numpy()[:n]] = np.arange(n)
    o = at[pid0]
    assert ps.n == n and np.array_equal(ps.kind.to_numpy()[:n][o], kind)
    x1 = ps.x.to_numpy()[:n][o]
    v1 = ps.v.to_numpy()[:n][o]
    surf = ps.surface.to_numpy()[:n][o] == 1
    wet = sch.wet.to_numpy()[:n][o] == 1
    shift = x1 - x - DT * v1
    h = sch.cfg.h
    vol = ps.m.to_numpy()[:n] / sch.cfg.rho0
    src = (kind == FLUID) | ((kind == WALL) & wet)
    checked = 0
    for i in np.nonzero(fl & ~surf)[0]:
        r = x[i] - x[src]
        d = np.linalg.norm(r, axis=1)
        m = (d > 1e-12) & (d < 2 * h)
        gc = np.sum(vol[src][m, None] * (cubic_dwdr_np(d[m], h) / d[m])[:, None] * r[m], axis=0)
        expect = -A * h * np.linalg.norm(v1[i]) * DT * gc
        assert np.allclose(shift[i], expect, atol=1e-12 * D0), (i, shift[i], expect)
        checked += 1
    assert checked > 100
    # the run's largest shift (summary "shifting": max_shift_d0) is the largest of these
    assert sch.max_shift == pytest.approx(np.linalg.norm(shift[fl], axis=1).max(), rel=1e-6)
    assert np.all(shift[fl & surf] == pytest.approx(0.0, abs=1e-15))
    # the pushed particle moves back (-x), its neighbour away (+x); the shifts are a visible share of dt |v|
    assert shift[k, 0] < -0.05 * DT * 0.1 and shift[j, 0] > 0.0
    # undisturbed lattice: no wall, surface particle, pushed pair or the pushed particle's old site within the
    # support
    far = fl & ~surf
    for i in np.nonzero(far)[0]:
        d = np.linalg.norm(x - x[i], axis=1)
        near = (d < 2 * h) & (d > 0)
        if (kind[near] != FLUID).any() or surf[near].any() or near[k] or near[j] or i in (k, j) \
                or np.linalg.norm(x[i] - xk0) < 2 * h:
            far[i] = False
    assert far.sum() >= 8
    assert np.abs(shift[far]).max() < 1e-12 * D0
