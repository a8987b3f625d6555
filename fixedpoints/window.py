"""Choosing the window of strength levels ``m_lo .. m_hi`` that a fixed point needs.

The strong end is where densities become negligible (they fall like
``p^(-q0 2^m)``); the weak end is where the stress carried by a level,
``f_m max_n P[n, m]``, falls below the tolerance (``f_m = xi^m -> 0`` as
``m -> -inf``). Everything is done in logarithms, so no density underflows or
overflows while the window is searched.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .validate import positive, tolerance

__all__ = ["choose_window", "MAX_LEVELS", "LOG_DIVERGED", "STRONG_TOL"]

#: Hard cap on the number of levels searched on either side of the peak.
MAX_LEVELS = 400

#: The strong end is kept to at least this relative tolerance: strong levels are
#: few (densities fall like p^(-2^m)) but the linear response is sensitive to
#: them (an 8-fold j = 1 kernel at depth 100 moved by 2e-2 when the level
#: m = 3, carrying 1e-4 of the stress, was cut). Going much further is harmful:
#: levels whose densities are ~1e-11 or less make M(k) nearly defective (a
#: splitting chain feeds its mirror partner, which decays at the same rate when
#: fusion is negligible), so every k needs the slow Schur path of the slab solver.
STRONG_TOL = 1e-6

#: Weak-end cut for families whose densities diverge as m -> -inf: stop once
#: some density exceeds exp(LOG_DIVERGED) (far from overflow).
LOG_DIVERGED = 200.0


def choose_window(
    log_density: Callable[[int], np.ndarray], log_xi: float, tol: float
) -> tuple[int, int]:
    """Smallest window ``[m_lo, m_hi]`` outside which the fixed point is negligible.

    Parameters
    ----------
    log_density : callable
        ``log_density(m)`` returns ``log P[n, m]`` for every direction ``n`` at
        the integer levels ``m`` (an array), shape ``(n_dirs, len(m))`` (may
        contain ``-inf``).
    log_xi : float
        ``log xi > 0``, so ``log f_m = m log xi``.
    tol : float
        Relative tolerance in ``(0, 1)``.

    Returns
    -------
    (m_lo, m_hi) : tuple of int
        ``m_hi`` is the last level where ``max_n P >= t * max P`` or
        ``max_n f_m P >= t * max_m (f_m max_n P)``, with
        ``t = min(tol, STRONG_TOL)``; ``m_lo`` the last level
        going down where the level stress is still ``>= tol`` times its maximum.
        A family whose densities diverge at the weak end is cut where some
        density exceeds ``e^200`` (the family reports that it diverges).

    Raises
    ------
    TypeError
        If ``log_density`` is not callable or ``log_xi``, ``tol`` are not numbers.
    ValueError
        If ``log_xi <= 0``, ``tol`` is outside ``(0, 1)``, ``log_density`` returns
        the wrong shape, or no level has a finite, representable density.
    """
    if not callable(log_density):
        raise TypeError(f"log_density must be callable, got {type(log_density).__name__}")
    log_xi = positive(log_xi, "log_xi")
    tol = tolerance(tol)
    log_tol = np.log(tol)
    log_strong = np.log(min(tol, STRONG_TOL))
    ms = np.arange(-MAX_LEVELS, MAX_LEVELS + 1)
    with np.errstate(over="ignore", invalid="ignore"):
        values = np.asarray(log_density(ms), dtype=float)
        if values.ndim != 2 or values.shape[1] != ms.size:
            raise ValueError(
                f"log_density(m) must return shape (n_dirs, len(m)) = (n, {ms.size}), "
                f"got {values.shape}"
            )
        logP = np.max(values, axis=0)
        logS = logP + ms * log_xi
    finite = np.isfinite(logS) & (logP < LOG_DIVERGED)
    if not finite.any():
        raise ValueError("no level of this fixed point has a finite, representable density")
    top = int(np.argmax(np.where(finite, logS, -np.inf)))
    logS_max = logS[top]
    logP_max = np.max(np.where(finite, logP, -np.inf))

    keep_hi = finite & ((logP >= logP_max + log_strong) | (logS >= logS_max + log_strong))
    hi = top
    while hi + 1 < ms.size and keep_hi[hi + 1]:
        hi += 1
    lo = top
    while lo - 1 >= 0 and finite[lo - 1] and logS[lo - 1] >= logS_max + log_tol:
        lo -= 1
    return int(ms[lo]), int(ms[hi])
