"""Gaussian components of a profile: the sum, its Jacobian, the joint fit, shoulder seeds.

:func:`fit_gaussians` fits ``sum_j a_j exp(-(x - m_j)^2 / (2 s_j^2))`` over a
region (:func:`scipy.optimize.curve_fit`, imported when first called);
:func:`shoulder_seeds` finds the curvature maxima that seed extra components
(:func:`scipy.signal.find_peaks`, likewise). The method is described in
:mod:`response.peaks.detect`.
"""

from __future__ import annotations

import warnings

import numpy as np

__all__ = ["fit_gaussians", "gauss_sum", "gauss_sum_jac", "shoulder_seeds"]


def gauss_sum(x: np.ndarray, *p: float) -> np.ndarray:
    """``sum_j a_j exp(-(x - m_j)^2 / (2 s_j^2))`` with ``p = (a_1, m_1, s_1, ...)``."""
    out = np.zeros_like(x)
    for a, m, s in zip(p[0::3], p[1::3], p[2::3], strict=True):
        out += a * np.exp(-0.5 * ((x - m) / s) ** 2)
    return out


def gauss_sum_jac(x: np.ndarray, *p: float) -> np.ndarray:
    """Jacobian of :func:`gauss_sum` with respect to ``p``, shape ``(len(x), len(p))``."""
    cols = []
    for a, m, s in zip(p[0::3], p[1::3], p[2::3], strict=True):
        u = (x - m) / s
        g = np.exp(-0.5 * u**2)
        cols += [g, a * g * u / s, a * g * u**2 / s]
    return np.stack(cols, axis=1)


def fit_gaussians(
    x: np.ndarray, f: np.ndarray, lo: int, hi: int, seeds: list[tuple[float, float, float]]
) -> tuple[np.ndarray, np.ndarray] | None:
    """Joint Gaussian fit on ``[lo, hi]`` from seeds ``(a, m, s)``; ``None`` on failure.

    A region with fewer than ``3 k + 2`` samples is widened to that many.
    Returns ``(params, errors)`` with shape ``(k, 3)`` each.
    """
    from scipy.optimize import OptimizeWarning, curve_fit

    k = len(seeds)
    need = 3 * k + 2
    if x.size < need:
        return None
    if hi - lo + 1 < need:
        lo = max(0, min((lo + hi) // 2 - need // 2, x.size - need))
        hi = lo + need - 1
    xs, fs = x[lo : hi + 1], f[lo : hi + 1]
    p0 = np.asarray(seeds, dtype=float).ravel()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", OptimizeWarning)
            warnings.simplefilter("ignore", RuntimeWarning)
            p, cov = curve_fit(
                gauss_sum, xs, fs, p0=p0, jac=gauss_sum_jac, ftol=1e-12, xtol=1e-12, gtol=1e-12
            )
    except (RuntimeError, ValueError):
        return None
    p = p.reshape(k, 3)
    p[:, 2] = np.abs(p[:, 2])
    err = np.sqrt(np.abs(np.diag(cov))).reshape(k, 3)
    ok = (
        np.all(np.isfinite(p))
        and np.all(p[:, 0] > 0)
        and np.all(p[:, 2] > 0)
        and np.all((p[:, 1] >= x[lo]) & (p[:, 1] <= x[hi]))
        and np.all(p[:, 2] < x[hi] - x[lo])
    )
    return (p, err) if ok else None


def shoulder_seeds(
    x: np.ndarray, f: np.ndarray, h: float, rel_prominence: float, fmax: float
) -> np.ndarray:
    """Sample indices of significant maxima of ``-f''`` where ``f'' < 0``."""
    from scipy.signal import find_peaks

    d2 = (f[:-2] - 2.0 * f[1:-1] + f[2:]) / h**2
    neg = -d2
    top = neg.max()
    if top <= 0:
        return np.zeros(0, dtype=int)
    idx, _ = find_peaks(neg, height=0.0, prominence=rel_prominence * top)
    idx = idx + 1
    return idx[f[idx] >= rel_prominence * fmax]
