"""Contact forces of a 4N-fold fixed point: their distribution, its tail and the density peaks.

* Single contact-force distribution (Socolar 2003, Sec. 3.1)::

      Pr(f_m) = sum_n P[n, m] / (f_m - f_{m-1}),     f_m = xi^m,

  the chains of level ``m`` per unit force interval; for the isotropic point
  ``P[n, m] = p^(-2^m)`` this is ``4N p^(-2^m) / (f_m - f_{m-1})`` (the paper's
  ``P_m / (f_m - f_{m-1})`` per direction).
* Its large-force tail ``Pr(f) (f_m - f_{m-1}) ~ p^(-(f/f0)^beta)`` with
  ``beta = log 2 / log xi`` (8-fold: 2, 12-fold: 1.2619).
* The level ``m*`` at which ``P[n, m]`` of an anisotropic member peaks (Eq. 3.16).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .families import eigenvector
from .fixedpoint import FixedPoint
from .reprs import ShortRepr
from .validate import instance, integer

__all__ = ["ContactForces", "TailFit", "contact_forces", "peak_level", "tail_exponent"]

_TINY = np.finfo(float).tiny


@dataclass(frozen=True, repr=False)
class ContactForces(ShortRepr):
    """The contact-force distribution ``Pr(f_m)`` of a fixed point on its window.

    Attributes
    ----------
    m : ndarray of int
        Strength levels.
    f : ndarray
        Forces ``f_m = xi^m`` (units of ``f0``).
    spacing : ndarray
        ``f_m - f_{m-1} = f_m (1 - 1/xi)``, the force interval of level ``m``.
    level_density : ndarray
        ``sum_n P[n, m]``, chains of level ``m`` per unit length.
    probability : ndarray
        ``Pr(f_m) = level_density / spacing``.
    log_probability : ndarray
        ``log Pr(f_m)``, from the closed form where the fixed point has one,
        so it stays exact where ``probability`` underflows to zero.
    n_dirs : int
        Number of chain directions ``4N``.

    Notes
    -----
    ``level_density`` and ``probability`` hold no subnormal numbers: values
    below the smallest normal float are exact zeros.
    """

    m: np.ndarray
    f: np.ndarray
    spacing: np.ndarray
    level_density: np.ndarray
    probability: np.ndarray
    log_probability: np.ndarray
    n_dirs: int


@dataclass(frozen=True)
class TailFit:
    """Least-squares fit of the large-force tail ``Pr(f) (f_m - f_{m-1}) ~ p^(-(f/f0)^beta)``.

    Attributes
    ----------
    beta : float
        Fitted exponent (slope of ``log(-log w_m)`` against ``log f_m``).
    beta_err : float
        Standard error of the slope, from the scatter about the line. It does
        not include the bias of a curved tail (see :func:`tail_exponent`).
    intercept : float
        ``log log p - beta log f0`` for a tail ``w = p^(-(f/f0)^beta)``.
    m : ndarray of int
        The levels used.
    """

    beta: float
    beta_err: float
    intercept: float
    m: np.ndarray


def _flush(x: np.ndarray) -> np.ndarray:
    x = np.array(x, dtype=float)
    x[np.abs(x) < _TINY] = 0.0
    return x


def contact_forces(fp: FixedPoint) -> ContactForces:
    """Single contact-force distribution ``Pr(f_m) = sum_n P[n, m] / (f_m - f_{m-1})``.

    Parameters
    ----------
    fp : FixedPoint
        An admissible 4N-fold fixed point (the 6-fold model has a single force).

    Returns
    -------
    ContactForces
        ``Pr(f_m)`` on the levels of ``fp``'s window.

    Raises
    ------
    ValueError
        If ``fp`` is a 6-fold fixed point or not admissible.

    Examples
    --------
    >>> import fixedpoints as fx
    >>> fit = fx.tail_exponent(fx.contact_forces(fx.isotropic(2, 10.0)))
    >>> round(fit.beta, 12)
    2.0
    """
    instance(fp, "fp", FixedPoint)
    if fp.star.level_shift == 0:
        raise ValueError("contact_forces needs a 4N-fold fixed point: the 6-fold model has xi = 1")
    if not fp.admissible:
        raise ValueError(f"{fp.label} is not admissible: {'; '.join(fp.issues)}")
    if fp.log_density is not None:
        from scipy.special import logsumexp

        log_level = logsumexp(fp.log_density(fp.m), axis=0)
    else:
        with np.errstate(divide="ignore"):
            log_level = np.log(np.sum(fp.P, axis=0))
    f = fp.f
    spacing = f * (1.0 - 1.0 / fp.star.xi)
    log_probability = log_level - np.log(spacing)
    return ContactForces(
        m=fp.m.copy(),
        f=f,
        spacing=spacing,
        level_density=_flush(np.exp(log_level)),
        probability=_flush(np.exp(log_probability)),
        log_probability=log_probability,
        n_dirs=fp.star.n_dirs,
    )


def tail_exponent(
    cf: ContactForces, *, m_min: int | None = None, m_max: int | None = None
) -> TailFit:
    """Fit the exponent ``beta`` of the tail ``Pr(f) (f_m - f_{m-1}) ~ p^(-(f/f0)^beta)``.

    Parameters
    ----------
    cf : ContactForces
        The distribution, from :func:`contact_forces`.
    m_min, m_max : int, keyword-only
        Levels to fit, inclusive. By default all strong levels: those where the
        mean density per direction ``w_m = Pr(f_m) (f_m - f_{m-1}) / 4N`` is at
        most ``1/e``, up to the end of the window.

    Returns
    -------
    TailFit
        Slope ``beta`` of ``log(-log w_m)`` against ``log f_m`` and its
        standard error.

    Raises
    ------
    ValueError
        If fewer than three levels are selected.

    Notes
    -----
    For ``w_m = p^(-(f_m/f0)^beta)``, ``log(-log w_m) = beta log f_m +
    log log p - beta log f0`` is a straight line; dividing by ``4N`` makes it
    exact for the isotropic point. An anisotropic member adds a correction:
    for ``j = 1``, ``-log w_m = log p (f_m^beta - e_max f_m^gamma) + O(1)``
    with ``gamma = log zeta_1 / log xi = 1``, which biases the slope by about
    ``e_max f^(gamma - beta)``; fit far out (small ``tol`` or a wide window).
    """
    instance(cf, "cf", ContactForces)
    m_min = None if m_min is None else integer(m_min, "m_min")
    m_max = None if m_max is None else integer(m_max, "m_max")
    log_w = cf.log_probability + np.log(cf.spacing) - math.log(cf.n_dirs)
    use = np.ones(cf.m.size, dtype=bool)
    if m_min is None:
        use &= log_w <= -1.0
    else:
        use &= cf.m >= m_min
    if m_max is not None:
        use &= cf.m <= m_max
    use &= log_w < 0
    if np.count_nonzero(use) < 3:
        raise ValueError(
            f"tail_exponent needs at least 3 strong levels (mean density < 1) between "
            f"m_min = {m_min} and m_max = {m_max}; the window has m = {cf.m[0]}..{cf.m[-1]}"
        )
    x, y = np.log(cf.f[use]), np.log(-log_w[use])
    dx = x - x.mean()
    beta = float(dx @ y / (dx @ dx))
    intercept = float(y.mean() - beta * x.mean())
    resid = y - beta * x - intercept
    beta_err = float(np.sqrt(resid @ resid / (x.size - 2) / (dx @ dx)))
    return TailFit(beta=beta, beta_err=beta_err, intercept=intercept, m=cf.m[use])


def peak_level(fp: FixedPoint) -> np.ndarray:
    """Level ``m*`` where ``P[n, m]`` peaks, for each direction (Socolar 2003, Eq. 3.16).

    For ``P[n, m] = p^(-q0 2^m + x0 y_n zeta^m)``, ``d log P / dm = 0`` gives::

        m* = [log(x0 y_n / q0) + log log zeta - log log 2] / (log 2 - log zeta),

    a maximum in continuous ``m``, independent of ``p``. ``y_n`` is the
    eigenvector of the member (``e^(j)_n``, normalised to ``sum e_n^2 = 4N``).

    Parameters
    ----------
    fp : FixedPoint
        A 4N-fold fixed point (isotropic or anisotropic).

    Returns
    -------
    ndarray, shape (n_dirs,)
        ``m*`` (real). NaN where ``P[n, m]`` has no single interior maximum in
        ``m``: the isotropic point, ``x0 y_n <= 0`` and ``0 < zeta <= 1`` (the
        density decreases monotonically with ``m``), ``zeta = 2`` (a single
        exponent ``2^m``), ``zeta < 0`` (it oscillates) and ``zeta = 0``
        (undefined).

    Raises
    ------
    ValueError
        If ``fp`` is a 6-fold fixed point (no strength ladder).

    Examples
    --------
    >>> import fixedpoints as fx
    >>> fx.peak_level(fx.anisotropic(2, 1, 10.0)).round(3)
    array([-1.228, -3.772,    nan,    nan,    nan,    nan, -3.772, -1.228])
    """
    instance(fp, "fp", FixedPoint)
    if fp.star.level_shift == 0:
        raise ValueError("peak_level needs a 4N-fold fixed point: the 6-fold model has no levels")
    nan = np.full(fp.star.n_dirs, np.nan)
    if fp.family != "anisotropic":
        return nan
    prm = fp.params
    z, q0, x0 = prm["zeta"], prm["q0"], prm["x0"]
    if not 1 < z < 2:
        return nan
    amp = x0 * eigenvector(fp.star, prm["j"], prm["phase"]) / q0
    with np.errstate(divide="ignore", invalid="ignore"):
        m_star = (np.log(amp) + math.log(math.log(z)) - math.log(math.log(2.0))) / (
            math.log(2.0) - math.log(z)
        )
    return np.where(amp > 0, m_star, np.nan)
