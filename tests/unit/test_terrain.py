"""Terrain from an elevation grid: distances, closest points and normals against an analytic plane and
paraboloid, the sign, unions with other solids, and the bad inputs (one GeometryError sentence each)."""
from types import SimpleNamespace

import numpy as np
import pytest

from tisph.geometry import Box, GeometryError, Terrain

pytestmark = pytest.mark.unit


def _grid(f, x0=0.0, x1=1.0, y0=0.0, y1=0.8, dx=0.02):
    x = np.arange(x0, x1 + 0.5 * dx, dx)
    y = np.arange(y0, y1 + 0.5 * dx, dx)
    X, Y = np.meshgrid(x, y, indexing="ij")
    return SimpleNamespace(x=x, y=y, depth=-f(X, Y), source="analytic")


def _points(rng, n, lo, hi):
    return rng.uniform(lo, hi, size=(n, 3))


def test_tilted_plane_distance_closest_point_and_normal_are_exact():
    a, b, c = 0.1, -0.05, 0.2
    t = Terrain(_grid(lambda X, Y: a * X + b * Y + c), (0.0, 1.0, 0.0, 0.8), d0=0.02)
    rng = np.random.default_rng(1)
    p = _points(rng, 400, (0.3, 0.25, 0.0), (0.7, 0.55, 1.0))        # the middle, away from the block's sides
    p[:, 2] = a * p[:, 0] + b * p[:, 1] + c + 0.16 * (p[:, 2] - 0.5)     # within a wall band (4 d0) of the ground
    s, cp = t.sdf_closest(p)
    up = np.array([-a, -b, 1.0]) / np.sqrt(1 + a * a + b * b)
    s_exact = (p[:, 2] - (a * p[:, 0] + b * p[:, 1] + c)) / np.sqrt(1 + a * a + b * b)
    assert np.allclose(s, s_exact, atol=1e-10)                          # outside (above) > 0, inside < 0
    assert np.allclose(cp, p - s_exact[:, None] * up, atol=1e-10)
    d, n, _ = t.wall_frame(p[s < 0])
    assert np.allclose(n, -up, atol=1e-9)                               # from the fluid into the ground
    assert np.allclose(p[s < 0] - d[:, None] * n, cp[s < 0], atol=1e-10)


@pytest.mark.parametrize("dx", [0.04, 0.02])
def test_paraboloid_distance_within_the_triangulation_error(dx):
    """A bowl z = r^2 / (2 R): the triangles lie within dx^2 / (2 R) of the surface (two triangles a cell,
    second derivative 1/R), so the distance to the triangulated ground is that close to the smooth one."""
    R = 1.0
    t = Terrain(_grid(lambda X, Y: ((X - 0.5) ** 2 + (Y - 0.4) ** 2) / (2 * R), dx=dx), (0, 1, 0, 0.8), d0=0.02)
    # points on the bowl's normals at known distance h: (r, z) = surface point + h * normal
    rng = np.random.default_rng(2)
    r0 = rng.uniform(0.0, 0.2, 300)
    phi = rng.uniform(0, 2 * np.pi, 300)
    h = rng.uniform(-0.05, 0.05, 300)                                   # |h| well below R: the normal is closest
    z0 = r0 ** 2 / (2 * R)
    nr, nz = -r0 / R, np.ones_like(r0)
    norm = np.hypot(nr, nz)
    nr, nz = nr / norm, nz / norm
    rr, zz = r0 + h * nr, z0 + h * nz
    p = np.column_stack([0.5 + rr * np.cos(phi), 0.4 + rr * np.sin(phi), zz])
    s, cp = t.sdf_closest(p)
    tol = dx * dx / (2 * R)
    assert np.max(np.abs(s - h)) <= tol
    surf = np.column_stack([0.5 + r0 * np.cos(phi), 0.4 + r0 * np.sin(phi), z0])
    assert np.max(np.linalg.norm(cp - surf, axis=1)) <= 4 * dx        # the closest point: the same spot
    assert np.allclose(t.elevation(p[:, 0], p[:, 1]), ((p[:, 0] - 0.5) ** 2 + (p[:, 1] - 0.4) ** 2) / (2 * R),
                       atol=tol)


def test_terrain_combines_with_a_building_by_union():
    t = Terrain(_grid(lambda X, Y: 0.1 + 0 * X), (0.0, 1.0, 0.0, 0.8), d0=0.02)
    house = Box((0.4, 0.3, 0.05), (0.6, 0.5, 0.3))
    u = t | house
    p = np.array([[0.5, 0.4, 0.2], [0.2, 0.2, 0.05], [0.2, 0.2, 0.2], [0.5, 0.4, 0.35]])
    assert list(u.contains(p)) == [True, True, False, False]
    s, c = u.sdf_closest(p[2:3])
    assert s[0] == pytest.approx(0.1) and c[0] == pytest.approx([0.2, 0.2, 0.1])


def test_bad_inputs_are_one_sentence():
    g = _grid(lambda X, Y: 0.1 + 0 * X)
    with pytest.raises(GeometryError, match="outside the grid"):
        Terrain(g, (0.5, 1.5, 0.0, 0.8), d0=0.02)
    with pytest.raises(GeometryError, match="finer than d0/4"):
        Terrain(g, (0.0, 1.0, 0.0, 0.8), d0=0.1)
    with pytest.raises(GeometryError, match="coarser than 8 d0"):
        Terrain(g, (0.0, 1.0, 0.0, 0.8), d0=0.002)
    g.depth[10, 10] = np.nan
    with pytest.raises(GeometryError, match="no value"):
        Terrain(g, (0.0, 1.0, 0.0, 0.8), d0=0.02)
    Terrain(g, (0.3, 1.0, 0.0, 0.8), d0=0.02)                          # the hole cropped out: fine


def test_inside_test_agrees_with_the_winding_number_of_the_closed_block():
    """The heightfield's inside test (under the ground, above the base, within the crop) gives the sign the
    mesh's generalised winding number gives, at points near the ground, the sides and the base."""
    from tisph.geometry.mesh import Mesh
    t = Terrain(_grid(lambda X, Y: 0.1 * np.sin(6 * X) * np.cos(5 * Y)), (0.1, 0.9, 0.1, 0.7), d0=0.02)
    rng = np.random.default_rng(3)
    p = rng.uniform((0.0, 0.0, t.base - 0.05), (1.0, 0.8, 0.15), size=(3000, 3))
    wn = Mesh._winding(t, p) > 0.5
    assert np.array_equal(t._winding(p) > 0.5, wn)
    V, F = t.surface()
    assert len(F) == 2 * (len(t.x) - 1) * (len(t.y) - 1) and np.allclose(V[:, 2], t.z.ravel())
