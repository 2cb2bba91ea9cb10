import numpy as np
import pytest

from tisph.kinds import FLUID
from tisph.neighbors import NeighborGrid
from tisph.particles import ParticleSet

pytestmark = pytest.mark.unit


def _brute(x, rc):
    d2 = np.sum((x[:, None, :] - x[None, :, :]) ** 2, axis=-1)
    np.fill_diagonal(d2, np.inf)
    return [set(np.nonzero(d2[i] < rc * rc)[0]) for i in range(len(x))]


def test_neighbor_list_equals_brute_force_with_points_on_cell_faces():
    rng = np.random.default_rng(7)
    rc = 0.1
    x = rng.uniform(0, 0.5, (600, 3))
    # points exactly on cell faces and corners of the grid (cell size rc, origin 0)
    faces = rng.integers(0, 6, (150, 3)) * rc
    faces[:, 1] = rng.uniform(0, 0.5, 150)
    corners = rng.integers(0, 6, (50, 3)) * rc
    x = np.vstack([x, faces, corners])
    ps = ParticleSet(len(x))
    ps.add(x, FLUID, 1.0)
    grid = NeighborGrid(ps, (0, 0, 0), (0.6, 0.6, 0.6), rc, max_neighbors=200)
    grid.update()
    xs = ps.live("x")
    pid = ps.live("pid")
    lists = grid.neighbor_lists()
    ref = _brute(xs, rc)
    for i in range(len(xs)):
        assert set(lists[i].tolist()) == ref[i], i
        assert np.all(np.diff(lists[i]) > 0), "neighbour lists must be sorted"
    # the permutation kept every particle exactly once
    assert sorted(pid.tolist()) == list(range(len(x)))
    assert np.allclose(xs[np.argsort(pid)], x)


def test_overflow_is_reported():
    from tisph.neighbors import NeighborOverflow
    x = np.random.default_rng(0).uniform(0, 0.01, (50, 3))
    ps = ParticleSet(50)
    ps.add(x, FLUID, 1.0)
    grid = NeighborGrid(ps, (0, 0, 0), (0.1, 0.1, 0.1), 0.1, max_neighbors=10)
    with pytest.raises(NeighborOverflow):
        grid.update()


def test_neighbor_list_equals_brute_force_outside_the_grid_box():
    """Particles that left the grid box are clamped into its edge cells: pairs of them outside the same
    face or edge, and pairs across the face, are still found (the edge cells reach to infinity)."""
    rng = np.random.default_rng(11)
    rc = 0.1
    x = rng.uniform(-0.08, 0.58, (900, 3))
    ps = ParticleSet(len(x))
    ps.add(x, FLUID, 1.0)
    grid = NeighborGrid(ps, (0.1, 0.1, 0.1), (0.4, 0.4, 0.4), rc, max_neighbors=200)
    grid.update()
    xs = ps.live("x")
    outside = np.any((xs < 0.1) | (xs > 0.4), axis=1)
    assert outside.sum() > 500
    lists = grid.neighbor_lists()
    ref = _brute(xs, rc)
    for i in range(len(xs)):
        assert set(lists[i].tolist()) == ref[i], i
