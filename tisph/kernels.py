"""Smoothing kernels (thesis 2.14-2.15) as Taichi functions.

Cubic B-spline in 3D with support radius 2h (Monaghan & Lattanzio 1985):

    W(q) = sigma * (1 - 1.5 q^2 + 0.75 q^3)   0 <= q < 1
         = sigma * 0.25 (2 - q)^3             1 <= q < 2
         = 0                                   q >= 2,     q = r / h,  sigma = 1 / (pi h^3)

``dW/dr`` is returned by :func:`cubic_dwdr`; the kernel gradient is ``grad_W_ij = dW/dr * x_ij / r_ij``.
The NumPy twins (``*_np``) serve tests and lattice sums.
"""
import math

import numpy as np
import taichi as ti

SUPPORT = 2.0  # support radius in units of h


@ti.func
def cubic_w(r, h):
    """The cubic spline W(r, h) = sigma [(2 - q)+^3 / 4 - (1 - q)+^3], q = r / h, sigma = 1 / (pi h^3): the
    truncated-power form has no branch, which a neighbour loop pays for with a misprediction at every other
    neighbour (q < 1 or not): 13 ns an evaluation against 2 ns (docs/performance.md)."""
    rh = 1.0 / h
    q = r * rh
    a = ti.max(2.0 - q, 0.0)
    b = ti.max(1.0 - q, 0.0)
    return rh * rh * rh * (1.0 / math.pi) * (0.25 * a * a * a - b * b * b)


@ti.func
def cubic_dwdr(r, h):
    """dW/dr = sigma / h [3 (1 - q)+^2 - 3/4 (2 - q)+^2], branch-free as :func:`cubic_w`."""
    rh = 1.0 / h
    q = r * rh
    a = ti.max(2.0 - q, 0.0)
    b = ti.max(1.0 - q, 0.0)
    return rh * rh * rh * rh * (1.0 / math.pi) * (3.0 * b * b - 0.75 * a * a)


def cubic_w_np(r, h):
    q = np.asarray(r, dtype=float) / h
    sigma = 1.0 / (math.pi * h ** 3)
    return sigma * np.where(q < 1.0, 1.0 - 1.5 * q ** 2 + 0.75 * q ** 3,
                            np.where(q < 2.0, 0.25 * np.clip(2.0 - q, 0, None) ** 3, 0.0))


def cubic_dwdr_np(r, h):
    q = np.asarray(r, dtype=float) / h
    sigma = 1.0 / (math.pi * h ** 4)
    return sigma * np.where(q < 1.0, -3.0 * q + 2.25 * q ** 2,
                            np.where(q < 2.0, -0.75 * np.clip(2.0 - q, 0, None) ** 2, 0.0))


def lattice_offsets(h_over_d0: float) -> np.ndarray:
    """Offsets (in units of d0) of the cubic lattice points strictly inside the support 2h, self included."""
    n = int(math.ceil(SUPPORT * h_over_d0)) + 1
    g = np.arange(-n, n + 1)
    pts = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3).astype(float)
    r = np.linalg.norm(pts, axis=1)
    return pts[r < SUPPORT * h_over_d0 - 1e-12]


def lattice_kernel_sum(h_over_d0: float) -> float:
    """sum_j W(r_j) d0^3 over a full cubic lattice (dimensionless; -> 1 as h/d0 grows)."""
    pts = lattice_offsets(h_over_d0)
    return float(np.sum(cubic_w_np(np.linalg.norm(pts, axis=1), h_over_d0)))


def lattice_neighbor_count(h_over_d0: float) -> int:
    """Neighbours of an interior lattice particle inside 2h, itself included (57 at h = 1.2 d0)."""
    return int(len(lattice_offsets(h_over_d0)))


def lattice_gradient_moment(h_over_d0: float) -> float:
    """lambda = -(1/3) sum_j W'(r_j) r_j d0^3 over a full lattice: sum_j V_j (x_j - x_i) (x) grad_i W_ij = lambda I.

    The continuous value is 1; on the h = 1.2 d0 lattice it differs by a couple of per cent, which is
    the uniform hydrostatic imbalance a plain (2.33) gradient leaves on a resting lattice.
    """
    pts = lattice_offsets(h_over_d0)
    r = np.linalg.norm(pts, axis=1)
    return float(-np.sum(cubic_dwdr_np(r, h_over_d0) * r) / 3.0)
