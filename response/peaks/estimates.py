"""Local estimates on one profile sampled on a uniform grid.

The grid check, and the estimates :mod:`response.peaks.detect` builds a peak
from: the vertex of the three-point (log-)parabola, the five-point height, the
second-moment width of a region and the half width at half maximum (the
equations are in :mod:`response.peaks.detect`).
"""

from __future__ import annotations

import numpy as np

__all__ = ["check_grid", "crossing", "hwhm", "refine_height", "region_moments", "vertex"]

#: Relative tolerance of the uniform-grid check on ``x``.
_UNIFORM_RTOL = 1e-6

#: Moment width error: region ends moved this fraction towards the maximum.
_TRIM = 0.1


def check_grid(x: np.ndarray, name: str = "x") -> float:
    """Validate a finite, increasing, uniform 1-D grid; return its spacing."""
    if x.ndim != 1 or x.size < 5:
        raise ValueError(f"{name} must be 1-D with at least 5 points, got shape {x.shape}")
    if not np.all(np.isfinite(x)):
        raise ValueError(f"{name} contains NaN or inf")
    dx = np.diff(x)
    h = float(dx.mean())
    if h <= 0 or np.max(np.abs(dx - h)) > _UNIFORM_RTOL * h:
        raise ValueError(f"{name} must be increasing and uniformly spaced")
    return h


def vertex(x: np.ndarray, f: np.ndarray, i: int) -> tuple[float, float]:
    """Vertex ``(position, value)`` of the parabola through samples ``i-1, i, i+1``.

    The parabola is fitted to ``log f`` when the three samples are positive.
    """
    y = f[i - 1 : i + 2]
    use_log = bool(np.all(y > 0))
    if use_log:
        y = np.log(y)
    curv = y[0] - 2.0 * y[1] + y[2]
    slope = 0.5 * (y[2] - y[0])
    t = -slope / curv if curv < 0 else 0.0
    value = y[1] + 0.5 * slope * t
    h = x[i + 1] - x[i]
    return float(x[i] + t * h), float(np.exp(value) if use_log else value)


def region_moments(
    x: np.ndarray, f: np.ndarray, lo: int, i: int, hi: int
) -> tuple[float, float, float]:
    """Mean, second-moment width and trim sensitivity of ``max(f, 0)`` on ``[lo, hi]``.

    The sensitivity is the change of the width when each end of the region is
    moved 10 % of the way towards the maximum sample ``i``.
    """

    def moments(a: int, b: int) -> tuple[float, float]:
        w = np.clip(f[a : b + 1], 0.0, None)
        total = w.sum()
        if total <= 0:
            return np.nan, np.nan
        mu = np.sum(w * x[a : b + 1]) / total
        return float(mu), float(np.sqrt(np.sum(w * (x[a : b + 1] - mu) ** 2) / total))

    mean, full = moments(lo, hi)
    trimmed = moments(lo + int(_TRIM * (i - lo)), hi - int(_TRIM * (hi - i)))[1]
    return mean, full, abs(full - trimmed)


def crossing(
    x: np.ndarray, f: np.ndarray, j: int, level: float, lo: int, hi: int
) -> tuple[float, float]:
    """Crossing of ``level`` between samples ``j`` and ``j + 1``: estimate and error.

    Quartic interpolation through the five samples ``j-2 .. j+2`` (window kept
    inside ``[lo, hi]``); the error is its difference from the cubic through
    ``j-1 .. j+2``. Lower orders where the region has fewer samples.
    """
    h = x[j + 1] - x[j]
    t_lin = (level - f[j]) / (f[j + 1] - f[j])

    def root(m: int) -> float:
        m = min(m, hi - lo + 1)
        if m <= 2:
            return t_lin
        start = min(max(j - (m - 1) // 2, lo), hi - m + 1)
        idx = np.arange(start, start + m)
        t = (x[idx] - x[j]) / h
        coef = np.polynomial.polynomial.polyfit(t, f[idx] - level, m - 1)
        r = np.polynomial.polynomial.polyroots(coef)
        r = r[(np.abs(r.imag) < 1e-9) & (r.real > -1e-9) & (r.real < 1 + 1e-9)].real
        return float(r[np.argmin(np.abs(r - t_lin))]) if r.size else t_lin

    t5 = root(5)
    return float(x[j] + t5 * h), float(abs(t5 - root(4)) * h)


def refine_height(
    x: np.ndarray, f: np.ndarray, i: int, position: float, height: float
) -> tuple[float, float]:
    """Height at ``position`` from the quartic through samples ``i-2 .. i+2``, and error.

    Same scale (``log f`` or ``f``) as :func:`vertex`. The error estimate is the
    change from the parabola's value, ``|q(position) - height|`` (conservative:
    the quartic is the more accurate of the two). Near the grid ends or with
    non-positive samples in a log fit the parabola's value is kept, error 0.
    """
    if i < 2 or i > f.size - 3:
        return height, 0.0
    y = f[i - 2 : i + 3]
    use_log = bool(np.all(f[i - 1 : i + 2] > 0))
    if use_log and not np.all(y > 0):
        return height, 0.0
    t = (x[i - 2 : i + 3] - x[i]) / (x[i + 1] - x[i])
    coef = np.polynomial.polynomial.polyfit(t, np.log(y) if use_log else y, 4)
    q = np.polynomial.polynomial.polyval((position - x[i]) / (x[i + 1] - x[i]), coef)
    q = float(np.exp(q) if use_log else q)
    return q, abs(q - height)


def hwhm(
    x: np.ndarray,
    f: np.ndarray,
    i: int,
    lo: int,
    hi: int,
    position: float,
    height: float,
    height_error: float,
) -> tuple[float, float]:
    """Half width at half maximum inside ``[lo, hi]`` around the maximum sample ``i``.

    Error: crossing interpolation errors (in quadrature, halved) plus
    ``height_error / (2 |f'|)`` at the crossings (it shifts both sides alike).
    """
    h = x[1] - x[0]
    level = 0.5 * height
    dist, cross, slope = [], [], []
    right = np.nonzero(f[i : hi + 1] < level)[0]
    if right.size:
        j = i + right[0] - 1
        xr, er = crossing(x, f, j, level, lo, hi)
        dist.append(xr - position)
        cross.append(er)
        slope.append(abs(f[j + 1] - f[j]) / h)
    left = np.nonzero(f[lo : i + 1][::-1] < level)[0]
    if left.size:
        j = i - left[0]
        xl, el = crossing(x, f, j, level, lo, hi)
        dist.append(position - xl)
        cross.append(el)
        slope.append(abs(f[j + 1] - f[j]) / h)
    if not dist:
        return np.nan, np.nan
    n = len(dist)
    err = float(np.sqrt(np.sum(np.square(cross)))) / n
    err += 0.5 * height_error * float(np.mean(1.0 / np.array(slope)))
    return float(np.mean(dist)), err
