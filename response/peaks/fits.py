"""Scaling laws along a track: power laws and straight lines by least squares.

:func:`fit_power_law` fits ``y = A z^b`` (peak position, width) and
:func:`fit_linear` fits ``y = slope z + intercept`` (``x = c z - x0``,
``width^2 = 2 D z + w0^2``), both on the same weighted line.
:func:`exponent_spread` measures how far data are from a power law: how much
their local exponent ``d ln y / d ln z`` varies over the fitted range; a fit
whose spread exceeds :data:`POWER_LAW_SPREAD` is not a power law.
"""

from __future__ import annotations

import numpy as np
from numpy.polynomial import Polynomial

from fixedpoints.validate import boolean, real_array
from response.peaks.records import LinearFit, PowerLawFit

__all__ = ["POWER_LAW_SPREAD", "exponent_spread", "fit_linear", "fit_power_law"]

#: Largest spread of the local exponent over a fit's range (:func:`exponent_spread`) for
#: which the fit is a power law: half the difference between the hyperbolic (1/2) and the
#: elliptic (1) width exponents that the report's exponents tell apart, so that a local
#: exponent varying by less stays nearer one of them than the other over the whole range.
#: Measured on the default report's fits (``python benchmarks/power_law_fits.py``, record
#: docs/peaks/power_law_fits.jsonl): the 6-fold widths ``sqrt(2 D z + w0^2)`` have 0.023
#: (a = 3), 0.057 (a = 2) and 0.20 (a = 1.5, whose shallow end still feels the crossover),
#: the S-shaped 8-fold isotropic width 3.9; 1 % noise on 25 depths gives about 0.02.
POWER_LAW_SPREAD = 0.25


def _check_xy(
    z: np.ndarray, y: np.ndarray, sigma_y: np.ndarray | None, name_z: str = "z"
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Validate fit data: equal 1-D shapes, at least 3 finite points, positive errors."""
    z = real_array(z, name_z)
    y = real_array(y, "y")
    if z.ndim != 1 or y.shape != z.shape:
        raise ValueError(f"{name_z} and y must be 1-D of equal length, got {z.shape}, {y.shape}")
    if z.size < 3:
        raise ValueError(f"need at least 3 points to fit with errors, got {z.size}")
    if not (np.all(np.isfinite(z)) and np.all(np.isfinite(y))):
        raise ValueError(f"{name_z} or y contains NaN or inf")
    s = None
    if sigma_y is not None:
        s = real_array(sigma_y, "sigma_y")
        if s.shape != z.shape:
            raise ValueError(f"sigma_y shape {s.shape} does not match {z.shape}")
        if not (np.all(np.isfinite(s)) and np.all(s > 0)):
            raise ValueError("sigma_y must be finite and positive")
    return z, y, s


def _weighted_line(
    u: np.ndarray, v: np.ndarray, s: np.ndarray | None, absolute_sigma: bool
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``v = p0 + p1 u`` by weighted least squares; parameters, covariance, residuals."""
    w = np.ones_like(u) if s is None else 1.0 / s
    X = np.stack([np.ones_like(u), u], axis=1)
    Xw, vw = X * w[:, None], v * w
    p, *_ = np.linalg.lstsq(Xw, vw, rcond=None)
    r = v - X @ p
    cov = np.linalg.inv(Xw.T @ Xw)
    if s is None or not absolute_sigma:
        cov = cov * (np.sum((r * w) ** 2) / (u.size - 2))
    return p, cov, r


def exponent_spread(z: np.ndarray, y: np.ndarray, sigma_y: np.ndarray | None = None) -> float:
    """How much the local exponent ``b(z) = d ln y / d ln z`` varies over the range of ``z``.

    ``ln y`` is fitted by a polynomial ``q`` of degree ``min(3, n - 1)`` in
    ``u = ln z`` (``n`` distinct depths; weighted by ``y / sigma_y`` as in
    :func:`fit_power_law`), and the spread is ``max b - min b`` of
    ``b = q'(u)`` on ``[ln z_min, ln z_max]`` (the ends and the extremum of the
    quadratic ``q'``). It is 0 for a power law ``y = A z^b``; a cubic is the
    lowest degree that also sees an S-shaped ``ln y`` (steep in the middle of
    the range, flat at both ends), whose ends a quadratic would miss.

    Parameters
    ----------
    z, y : ndarray, shape (n,)
        Positive, finite, ``n >= 3``.
    sigma_y : ndarray, shape (n,), optional
        Positive standard errors of ``y``.

    Returns
    -------
    float
        The spread, in units of the exponent.

    Raises
    ------
    ValueError
        As :func:`fit_power_law`.
    """
    z, y, s = _positive_xy(z, y, sigma_y)
    return _spread(np.log(z), np.log(y), None if s is None else y / s)


def _positive_xy(
    z: np.ndarray, y: np.ndarray, sigma_y: np.ndarray | None
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """:func:`_check_xy`, and ``z``, ``y`` positive (for logarithms)."""
    z, y, s = _check_xy(z, y, sigma_y)
    if np.any(z <= 0):
        raise ValueError("z must be positive for a power-law fit")
    if np.any(y <= 0):
        raise ValueError("y must be positive for a power-law fit")
    return z, y, s


def _spread(u: np.ndarray, v: np.ndarray, w: np.ndarray | None) -> float:
    """``max - min`` of ``q'`` on ``[min u, max u]``, ``q`` the cubic (at most) fit of ``v(u)``."""
    degree = min(3, np.unique(u).size - 1)
    if degree < 2:
        return 0.0
    slope = Polynomial.fit(u, v, degree, w=w).deriv()
    lo, hi = float(u.min()), float(u.max())
    ends = [lo, hi] + [float(r.real) for r in slope.deriv().roots() if lo < r.real < hi]
    b = slope(np.array(ends))
    return float(b.max() - b.min())


def fit_power_law(
    z: np.ndarray,
    y: np.ndarray,
    sigma_y: np.ndarray | None = None,
    *,
    absolute_sigma: bool = False,
) -> PowerLawFit:
    """Fit ``y = A z^b`` by linear least squares of ``log y = log A + b log z``.

    With ``sigma_y`` the points are weighted by ``1 / sigma_log``,
    ``sigma_log = sigma_y / y`` (first-order propagation). The covariance
    ``(X^T W X)^-1`` is scaled by the reduced chi-square ``sum (w r)^2 / (n - 2)``
    unless ``absolute_sigma`` (then ``sigma_y`` are taken as absolute errors).
    ``prefactor_error = A se(log A)``. The fit is a power law
    (``power_law``) when the local exponent varies by at most
    :data:`POWER_LAW_SPREAD` over the range (:func:`exponent_spread`).

    Parameters
    ----------
    z, y : ndarray, shape (n,)
        Positive, finite, ``n >= 3``.
    sigma_y : ndarray, shape (n,), optional
        Positive standard errors of ``y``.
    absolute_sigma : bool
        Do not rescale the covariance by the residuals.

    Returns
    -------
    PowerLawFit

    Raises
    ------
    ValueError
        Shapes, fewer than 3 points, NaN/inf, or non-positive ``z``, ``y``, ``sigma_y``.
    """
    z, y, s = _positive_xy(z, y, sigma_y)
    absolute_sigma = boolean(absolute_sigma, "absolute_sigma")
    u, v = np.log(z), np.log(y)
    p, cov, r = _weighted_line(u, v, None if s is None else s / y, absolute_sigma)
    a = float(np.exp(p[0]))
    spread = _spread(u, v, None if s is None else y / s)
    return PowerLawFit(
        exponent=float(p[1]),
        exponent_error=float(np.sqrt(cov[1, 1])),
        prefactor=a,
        prefactor_error=a * float(np.sqrt(cov[0, 0])),
        residual=float(np.sqrt(np.mean(r**2))),
        n_points=int(z.size),
        z_range=(float(z.min()), float(z.max())),
        exponent_spread=spread,
        power_law=spread <= POWER_LAW_SPREAD,
    )


def fit_linear(
    z: np.ndarray,
    y: np.ndarray,
    sigma_y: np.ndarray | None = None,
    *,
    absolute_sigma: bool = False,
) -> LinearFit:
    """Fit ``y = slope z + intercept`` by (weighted) linear least squares.

    Used for ``x = c z - x0`` and ``width^2 = 2 D z + w0^2``. Standard errors from
    ``(X^T W X)^-1``, scaled by the reduced chi-square unless ``absolute_sigma``.

    Parameters
    ----------
    z, y : ndarray, shape (n,)
        Finite, ``n >= 3``.
    sigma_y : ndarray, shape (n,), optional
        Positive standard errors of ``y`` (weights ``1 / sigma_y^2``).
    absolute_sigma : bool
        Do not rescale the covariance by the residuals.

    Returns
    -------
    LinearFit

    Raises
    ------
    ValueError
        Shapes, fewer than 3 points, NaN/inf, non-positive ``sigma_y``.
    """
    z, y, s = _check_xy(z, y, sigma_y)
    absolute_sigma = boolean(absolute_sigma, "absolute_sigma")
    p, cov, r = _weighted_line(z, y, s, absolute_sigma)
    return LinearFit(
        slope=float(p[1]),
        slope_error=float(np.sqrt(cov[1, 1])),
        intercept=float(p[0]),
        intercept_error=float(np.sqrt(cov[0, 0])),
        residual=float(np.sqrt(np.mean(r**2))),
        n_points=int(z.size),
    )
