import math

import numpy as np
import pytest
import taichi as ti
from scipy import integrate

from tisph.kernels import (cubic_dwdr, cubic_dwdr_np, cubic_w, cubic_w_np, lattice_kernel_sum,
                           lattice_neighbor_count)

pytestmark = pytest.mark.unit


@pytest.mark.parametrize("h", [0.012, 1.0, 3.7])
def test_kernel_integrates_to_one(h):
    val, _ = integrate.quad(lambda r: 4 * math.pi * r * r * cubic_w_np(r, h), 0, 2 * h, points=[h])
    assert abs(val - 1.0) < 1e-10


def test_derivative_matches_finite_difference():
    h = 0.7
    r = np.linspace(0.01, 1.99, 200) * h
    fd = (cubic_w_np(r + 1e-7, h) - cubic_w_np(r - 1e-7, h)) / 2e-7
    assert np.max(np.abs(fd - cubic_dwdr_np(r, h))) < 1e-6 * np.max(np.abs(fd))


def test_taichi_kernel_equals_numpy_and_gradient_is_antisymmetric():
    rng = np.random.default_rng(1)
    h = 0.05
    xi = rng.uniform(-0.1, 0.1, (200, 3))
    xj = rng.uniform(-0.1, 0.1, (200, 3))
    a = ti.Vector.field(3, ti.f64, shape=200)
    b = ti.Vector.field(3, ti.f64, shape=200)
    w = ti.field(ti.f64, shape=200)
    gij = ti.Vector.field(3, ti.f64, shape=200)
    gji = ti.Vector.field(3, ti.f64, shape=200)
    a.from_numpy(xi)
    b.from_numpy(xj)

    @ti.kernel
    def run():
        for k in range(200):
            xij = a[k] - b[k]
            r = xij.norm()
            w[k] = cubic_w(r, h)
            gij[k] = cubic_dwdr(r, h) * xij / r
            gji[k] = cubic_dwdr(r, h) * (-xij) / r

    run()
    r = np.linalg.norm(xi - xj, axis=1)
    assert np.allclose(w.to_numpy(), cubic_w_np(r, h), rtol=1e-13, atol=0)
    assert np.allclose(gij.to_numpy(), -gji.to_numpy(), rtol=0, atol=1e-12)
    inside = r < 2 * h
    assert inside.sum() > 10
    assert np.all(np.linalg.norm(gij.to_numpy()[~inside], axis=1) == 0)


def test_lattice_quantities_at_h_1_2():
    # 57 lattice points (self included) within 2h = 2.4 d0: 1 + 6 + 12 + 8 + 6 + 24
    assert lattice_neighbor_count(1.2) == 57
    assert abs(lattice_kernel_sum(1.2) - 1.0) < 0.02


def test_a_kernel_error_names_its_file_line_and_kernel():
    """The start-up's short source positions (tisph.backend) still point a kernel error at its source."""
    from tisph import backend
    backend.init(threads=1)
    f = ti.field(ti.f64, shape=4)

    @ti.kernel
    def misspelt():
        for i in f:
            f[i] = not_defined_anywhere + 1.0  # noqa: F821

    with pytest.raises(ti.TaichiNameError) as err:
        misspelt()
    line = next(n for n, text in enumerate(open(__file__), 1) if "= not_defined_anywhere" in text)
    msg = str(err.value)
    assert f'File "{__file__}", line {line}, in misspelt' in msg and "not_defined_anywhere" in msg
