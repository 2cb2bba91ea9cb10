"""The sloshing case's reference (linear potential theory of a shaken rectangular tank) and the harmonic motion."""
import math

import numpy as np
import pytest

from cases.sloshing import forced_response, linear_elevation, natural_frequency
from tisph.motion import Harmonic, Motion

pytestmark = pytest.mark.unit

L, H, G = 0.4, 0.15, 9.81


def test_natural_frequency_of_the_first_mode():
    # omega_1^2 = g k tanh(k H), k = pi / L: 9.81 * 7.854 * tanh(1.178) = 63.71
    assert natural_frequency(1, L, H, G) ** 2 == pytest.approx(G * math.pi / L * math.tanh(math.pi * H / L))
    assert natural_frequency(1, L, H, G) == pytest.approx(7.9817, abs=1e-3)


class _SlowPush(Motion):
    """A tank acceleration rising slowly (over 20 first-mode periods) to a constant a0."""

    def __init__(self, a0, T):
        self.a0, self.T = a0, T

    def state(self, t):
        r = math.sin(0.5 * math.pi * min(t, self.T) / self.T) ** 2
        z = np.zeros(3)
        return z, z.copy(), np.array([self.a0 * r, 0.0, 0.0])


def test_a_constant_acceleration_tilts_the_surface_to_minus_a_over_g():
    # the static solution eta = -(a/g) (x - L/2): water piles up at the rear wall (x = 0)
    a0 = 0.5
    T = 20 * 2 * math.pi / natural_frequency(1, L, H, G)
    x = np.array([0.0, 0.1, 0.3, L])
    t = np.full(len(x), 1.2 * T)
    eta = linear_elevation(_SlowPush(a0, T), L, H, G, x, t, n_modes=60)
    assert eta == pytest.approx(-(a0 / G) * (x - L / 2), abs=0.01 * a0 / G * L / 2)


def test_a_harmonic_motion_from_rest_matches_the_modal_closed_form():
    # X = A sin(w t) from t = 0: each odd mode beta_n = c_n F / (w_n^2 - w^2) (sin w t - (w / w_n) sin w_n t),
    # F = -A w^2, c_n = (w_n^2 / g) 4 L / (n pi)^2
    A, w = 0.01, 0.6 * natural_frequency(1, L, H, G)
    t = np.linspace(0.0, 3.0, 301)
    x = 0.05
    eta = linear_elevation(Harmonic(amplitude=A, omega=w), L, H, G, x, t, n_modes=25)
    ref = np.zeros_like(t)
    for n in range(1, 50, 2):
        wn = natural_frequency(n, L, H, G)
        c = wn ** 2 / G * 4 * L / (n * math.pi) ** 2
        ref += c * (-A * w * w) / (wn ** 2 - w * w) * (np.sin(w * t) - w / wn * np.sin(wn * t)) * math.cos(n * math.pi * x / L)
    assert np.max(np.abs(eta - ref)) < 1e-6 * A


def test_harmonic_motion_derivatives_and_ramp():
    m = Harmonic(amplitude=0.02, omega=5.0, ramp=1.0)
    for t in (0.3, 0.99, 1.5, 4.0):
        e = 1e-5
        x0, v0, a0 = m.state(t)
        xp, vp, _ = m.state(t + e)
        xm, vm, _ = m.state(t - e)
        assert v0[0] == pytest.approx((xp[0] - xm[0]) / (2 * e), abs=1e-7)
        assert a0[0] == pytest.approx((vp[0] - vm[0]) / (2 * e), abs=1e-5)
    x, v, a = m.state(1e-9)
    assert abs(x[0]) < 1e-12 and abs(v[0]) < 1e-9 and abs(a[0]) < 1e-6      # starts from rest
    assert m.state(2.0)[0][0] == pytest.approx(0.02 * math.sin(10.0))
    with pytest.raises(ValueError):
        Harmonic(amplitude=0.01, omega=0.0)


def test_forced_response_separates_the_forced_and_the_free_oscillation():
    # sim: the forced sine 10 % larger, lagging 0.03 of a period, a free mode damped to a third, a mean offset
    # and noise; ref: the undamped theory's pair. The fit recovers each part.
    t = np.linspace(0, 6.5, 6501)
    w, w1 = 4.79, 7.98
    ref = np.sin(w * t) + 0.15 * np.sin(w1 * t)
    rng = np.random.default_rng(1)
    sim = 1.1 * np.sin(w * (t - 0.03 * 2 * math.pi / w)) + 0.05 * np.sin(w1 * t) + 0.2 + 0.05 * rng.standard_normal(len(t))
    fr = forced_response(t, sim, ref, w, w1)
    assert fr["amplitude_rel_error"] == pytest.approx(0.1, abs=3e-3)
    assert fr["phase_error"] == pytest.approx(0.03, abs=1e-3)
    assert fr["free_mode_sim"] == pytest.approx(0.05, abs=3e-3) and fr["free_mode_theory"] == pytest.approx(0.15, abs=1e-6)
    assert fr["mean_offset"] == pytest.approx(0.2, abs=3e-3)
    # a lead is a negative lag, and lags wrap into half a period either way
    assert forced_response(t, np.sin(w * t + 0.2), np.sin(w * t), w, w1)["phase_error"] == pytest.approx(-0.2 / (2 * math.pi), abs=1e-6)
