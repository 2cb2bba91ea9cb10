"""Time-series measures shared by the cases' metrics: resampling onto a uniform rate, total variation, the
peak of a running mean and a least-squares fit of sinusoids of given frequencies.

A pressure record and a simulated probe series come at different rates (the experiment's 20 kHz, one sample
per step in a run). To compare their noise both are brought to one rate first: linear interpolation onto a
grid 16 times finer than the target, then the mean over each target interval (a box filter, which removes
what lies above the target rate from the finer series and keeps a coarser series' shape).
"""
import math

import numpy as np

FINE = 16        # fine samples per target interval: the box filter's resolution


def resample_mean(t, y, rate: float, t0: float, t1: float):
    """(tc, yc): y(t) averaged over consecutive intervals of 1/rate from t0 to t1 (tc: their centres).
    Outside the sampled span y is held at its end values; an empty window gives empty arrays."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    n = int(np.floor((t1 - t0) * rate + 1e-9))
    if n < 1 or len(t) < 2:
        return np.zeros(0), np.zeros(0)
    dt = 1.0 / rate
    fine = t0 + (np.arange(n * FINE) + 0.5) * dt / FINE
    yf = np.interp(fine, t, y).reshape(n, FINE).mean(axis=1)
    return t0 + (np.arange(n) + 0.5) * dt, yf


def total_variation_rate(t, y, rate: float, t0: float, t1: float) -> float:
    """Total variation per unit time, sum |y_k+1 - y_k| / (t1 - t0), of y resampled to ``rate`` over [t0, t1]
    (a measure of oscillation: 4 A f for A sin(2 pi f t) well below the rate); NaN for an empty window."""
    _, yc = resample_mean(t, y, rate, t0, t1)
    if len(yc) < 2:
        return float("nan")
    return float(np.abs(np.diff(yc)).sum() / (t1 - t0))


def _integral(t, y, c, s):
    """The integral of the piecewise-linear y(t) from t[0] to each point s (exact; c: its values at t)."""
    k = np.clip(np.searchsorted(t, s, side="right") - 1, 0, len(t) - 2)
    d = s - t[k]
    slope = (y[k + 1] - y[k]) / (t[k + 1] - t[k])
    return c[k] + y[k] * d + 0.5 * slope * d * d


def peak_running_mean(t, y, window: float, t0: float, t1: float) -> float:
    """The largest mean of y(t) (linear between samples) over any interval of length ``window`` inside
    [t0, t1]: a peak that an isolated one-sample spike moves by its impulse over the window, not by its height.
    The interval starts are the samples, the samples less the window and a grid of window / FINE; the means
    are exact integrals. NaN when the window does not fit or y has fewer than two samples."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if len(t) < 2 or not window > 0 or t1 - t0 < window:
        return float("nan")
    c = np.concatenate(([0.0], np.cumsum(0.5 * (y[1:] + y[:-1]) * np.diff(t))))
    starts = np.concatenate((np.arange(t0, t1 - window, window / FINE), t, t - window, [t1 - window]))
    starts = starts[(starts >= t0) & (starts <= t1 - window)]
    return float(np.max(_integral(t, y, c, starts + window) - _integral(t, y, c, starts)) / window)


def harmonic_fit(t, y, omegas):
    """Least-squares fit y ~ c + sum_k A_k cos(omega_k t - phi_k): (c, [A_k], [phi_k])."""
    t = np.asarray(t, float)
    cols = [np.ones_like(t)]
    for w in omegas:
        cols += [np.cos(w * t), np.sin(w * t)]
    c, *_ = np.linalg.lstsq(np.column_stack(cols), np.asarray(y, float), rcond=None)
    amps = [math.hypot(c[1 + 2 * k], c[2 + 2 * k]) for k in range(len(omegas))]
    phases = [math.atan2(c[2 + 2 * k], c[1 + 2 * k]) for k in range(len(omegas))]
    return float(c[0]), amps, phases
