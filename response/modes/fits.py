"""Small-``k`` fits of one slow branch: power, ``c``, ``D`` or ``b``, kind, range of validity.

A ladder point enters a branch's fit only if it is *resolved*,
``|Re lambda| >= 10 e0`` with ``e0`` the size the zero eigenvalues of ``M(0)``
have in floating point, and *asymptotic*, ``|lambda| <= 0.1 min |lambda_fast|``.
The power ``Re lambda ~ k^p`` is the slope of ``log |Re lambda|`` against
``log k`` (``p < 3/2``: elliptic, else hyperbolic); then ``c`` and ``D`` (or
``b``) follow by least squares over the fitted points (see the notes of
:mod:`response.modes.slow`). :func:`validity_range` says up to which ``k``
the branch follows its expansion.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fixedpoints.validate import real, tolerance

__all__ = ["K_VALID_RTOL", "MIN_POINTS", "BranchFit", "branch_kind", "fit_branch", "validity_range"]

_EPS = np.finfo(float).eps

#: A point is resolved when ``|Re lambda|`` exceeds this many times the zero-eigenvalue floor.
_RESOLVED = 10.0
#: A point is asymptotic when ``|lambda|`` is below this fraction of the nearest fast modulus.
_ASYMPTOTIC = 0.1
#: Fewest ladder points a branch needs for a trusted fit.
MIN_POINTS = 4

#: Relative agreement of a branch with its small-``k`` expansion that defines ``SlowMode.k_valid``.
K_VALID_RTOL = 0.1


def _coefficient(k: np.ndarray, y: np.ndarray, lead: int, step: int) -> float:
    """``a_lead`` in ``y = a_0 + a_lead k^lead + a_(lead+step) k^(lead+step) + ...``.

    Ordinary least squares (rounding errors of eigenvalues are absolute),
    keeping ``n - 1`` terms, at most 4, for ``n`` points.
    """
    n_terms = min(4, k.size - 1)
    x = k / np.max(k)
    A = np.column_stack([x**p for p in [0] + [lead + step * i for i in range(n_terms - 1)]])
    coef = np.linalg.lstsq(A, y, rcond=None)[0]
    return float(coef[1] / np.max(k) ** lead)


@dataclass(frozen=True)
class BranchFit:
    """Fitted small-``k`` coefficients of one branch on one window.

    Attributes
    ----------
    power : float
        Exponent ``p`` of ``|Re lambda| ~ k^p``.
    c, D, b : float
        As in :class:`response.modes.records.SlowMode` (``D`` NaN when
        ``power < 3/2``, ``b`` NaN otherwise).
    n_fit : int
        Ladder points both resolved and asymptotic.
    """

    power: float
    c: float
    D: float
    b: float
    n_fit: int

    @property
    def rate(self) -> float:
        """``b`` (elliptic) or ``D`` (hyperbolic): positive when the mode decays with ``z``."""
        return self.b if self.power < 1.5 else self.D


def fit_branch(ks: np.ndarray, lam: np.ndarray, fast_min: np.ndarray, e0: float) -> BranchFit:
    """Power, ``c`` and ``D`` or ``b`` of one branch ``lam`` on the ladder ``ks``.

    ``fast_min`` is the smallest fast modulus at each ``k``, ``e0`` the
    zero-eigenvalue floor. With fewer than :data:`MIN_POINTS` points both
    resolved and asymptotic, the best :data:`MIN_POINTS` are fitted (and
    ``n_fit`` says how many qualified).
    """
    resolved = np.abs(lam.real) >= _RESOLVED * e0
    asymptotic = np.abs(lam) <= _ASYMPTOTIC * fast_min
    use = resolved & asymptotic
    n_fit = int(use.sum())
    if n_fit < MIN_POINTS:
        score = np.minimum(
            np.abs(lam.real) / (_RESOLVED * e0), _ASYMPTOTIC * fast_min / np.abs(lam)
        )
        use = np.zeros(ks.size, dtype=bool)
        use[np.argsort(score)[-MIN_POINTS:]] = True
    k, z = ks[use], lam[use]
    power = float(np.polyfit(np.log(k), np.log(np.maximum(np.abs(z.real), _EPS * e0)), 1)[0])
    if power < 1.5:
        b = -_coefficient(k, z.real, 1, 1)
        c = -_coefficient(k, z.imag, 1, 1)
        D = np.nan
    else:
        D = -_coefficient(k, z.real, 2, 2)
        c = -_coefficient(k, z.imag, 1, 2)
        b = np.nan
    return BranchFit(power, c, D, b, n_fit)


def branch_kind(side: str, fit: BranchFit) -> str:
    """``"hyperbolic"`` or ``"elliptic"`` (after ``fit.power``), or ``"ill-posed"`` where
    ``fit.rate`` has the wrong sign for the controlling ``side``."""
    ok = fit.rate > 0 if side == "top" else fit.rate < 0
    if not ok:
        return "ill-posed"
    return "elliptic" if fit.power < 1.5 else "hyperbolic"


def validity_range(
    k: np.ndarray,
    lam: np.ndarray,
    c: float,
    rate: float,
    power: float,
    *,
    floor: float = 0.0,
    rtol: float = K_VALID_RTOL,
) -> float:
    """Largest ``k`` up to which a slow branch follows its small-``k`` expansion.

    The expansion is ``q(k) = -i c k - D k^2`` (``power >= 3/2``, ``rate = D``)
    or ``q(k) = -i c k - b k`` (``rate = b``). A ladder point agrees when::

        |Re lambda - Re q| <= rtol |Re lambda| + 10 e0   and
        |Im lambda - Im q| <= rtol |lambda|    + 10 e0,

    ``e0 = floor`` being the size the zero eigenvalues have in floating point
    (the fits absorb it as a constant). Going up from the smallest ``k``, the
    result is where the ratio of error to allowance first reaches one,
    interpolated linearly in ``log k`` between the bracketing ladder points.

    Parameters
    ----------
    k : ndarray
        The ladder (any order, positive).
    lam : ndarray, complex
        The branch ``lambda(k)`` on the ladder.
    c, rate, power : float
        The fitted coefficients (``c``, ``D`` or ``b``, ``power`` of
        :class:`response.modes.records.SlowMode`).
    floor : float, keyword-only
        Zero-eigenvalue floor ``e0 >= 0``.
    rtol : float, keyword-only
        Relative agreement in ``(0, 1)`` (default :data:`K_VALID_RTOL`).

    Returns
    -------
    float
        ``max(k)`` when every point agrees, 0 when the smallest does not, or
        NaN when ``c`` or ``rate`` is not finite (no expansion to compare with).

    Raises
    ------
    ValueError
        For ``rtol`` outside ``(0, 1)``, a negative ``floor``, or ``k`` and ``lam``
        of different lengths.
    """
    rtol = tolerance(rtol, "rtol")
    if not real(floor, "floor") >= 0:
        raise ValueError(f"floor must be >= 0, got {floor}")
    if np.shape(k) != np.shape(lam):
        raise ValueError(
            f"k and lam must have the same shape, got {np.shape(k)} and {np.shape(lam)}"
        )
    if not (np.isfinite(c) and np.isfinite(rate)):
        return float("nan")
    order = np.argsort(k)
    k, lam = np.asarray(k, dtype=float)[order], np.asarray(lam)[order]
    q = -1j * c * k - rate * k ** (1 if power < 1.5 else 2)
    slack = 10.0 * floor + _EPS * np.abs(lam)
    ratio = np.maximum(
        np.abs(lam.real - q.real) / (rtol * np.abs(lam.real) + slack),
        np.abs(lam.imag - q.imag) / (rtol * np.abs(lam) + slack),
    )
    bad = np.flatnonzero(ratio > 1.0)
    if not bad.size:
        return float(k[-1])
    i = int(bad[0])
    if i == 0:
        return 0.0
    lo, hi = np.log(ratio[i - 1]) if ratio[i - 1] > 0 else -np.inf, np.log(ratio[i])
    t = 0.0 if np.isinf(lo) else lo / (lo - hi)
    return float(np.exp(np.log(k[i - 1]) + t * (np.log(k[i]) - np.log(k[i - 1]))))
