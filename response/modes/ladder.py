"""The ``k`` ladder of the slow-mode fits, and the spectral gap of ``M(0)`` that scales it.

:func:`response.modes.slow.slow_modes` fits every slow branch on a geometric
ladder of wavenumbers, by default ``k = 1e-2 .. 1e-6``. A ladder point is
used only where the branch is *asymptotic*, ``|lambda| <= 0.1 min
|lambda_fast|``, and at the smallest ``k`` the slow eigenvalues must be
apart from the fast ones. The fast eigenvalues near ``k = 0`` are those of
``M(0)`` beyond its zero modes, so their smallest modulus, the *spectral
gap* (:func:`spectral_gap`), sets how large ``k`` may be: the default
ladder assumes a gap of at least :data:`LADDER_GAP` = 0.05, and
:func:`k_ladder` scales both its ends down by ``gap / 0.05`` where the gap
is smaller (never up): the 12-fold ``j = 1`` member at ``K = 0.5`` has a gap
of ``0.014`` on its ``tol = 1e-4`` window, the 16-fold one ``2.6e-5``.
"""

from __future__ import annotations

import math

import numpy as np

from fixedpoints.fixedpoint import FixedPoint
from fixedpoints.linear import transport
from fixedpoints.neutral import DEFAULT_RTOL, zero_modes
from fixedpoints.validate import instance, positive

__all__ = ["K_MAX", "K_MIN", "LADDER_GAP", "k_ladder", "spectral_gap", "spectral_gaps"]

#: Largest ``k`` of the default ladder of :func:`response.modes.slow.slow_modes`.
K_MAX = 1e-2
#: Smallest ``k`` of the default ladder.
K_MIN = 1e-6
#: Smallest spectral gap of ``M(0)`` for which the default ladder is used as it is.
LADDER_GAP = 0.05


def spectral_gaps(fixed_point: FixedPoint, *, rank_rtol: float = DEFAULT_RTOL) -> tuple[float, ...]:
    """Per sub-network, the smallest ``|lambda|`` of ``M(0)`` beyond its zero modes.

    The zero modes are counted as in :func:`response.modes.slow.slow_modes`:
    the algebraic multiplicity ``n0`` of the eigenvalue 0, from the ranks of
    powers of ``M(0)`` (:func:`fixedpoints.neutral.zero_modes`); the gap is
    then the ``(n0 + 1)``-th smallest eigenvalue modulus of ``M(0)`` on the
    sub-network.

    Parameters
    ----------
    fixed_point : FixedPoint
        A fixed point on its window.
    rank_rtol : float, keyword-only
        Rank tolerance of the zero-mode count.

    Returns
    -------
    tuple of float
        In the order of ``Transport.subnetworks``; inf for a sub-network whose
        eigenvalues are all zero modes.
    """
    instance(fixed_point, "fixed_point", FixedPoint)
    T = transport(fixed_point)
    zm = zero_modes(T, rtol=rank_rtol)
    out = []
    for sub, dims in zip(T.subnetworks, zm.kernel_dims, strict=True):
        w = np.sort(np.abs(np.linalg.eigvals(zm.A0[np.ix_(sub, sub)])))
        n0 = dims[-1]
        out.append(float(w[n0]) if w.size > n0 else math.inf)
    return tuple(out)


def spectral_gap(fixed_point: FixedPoint, *, rank_rtol: float = DEFAULT_RTOL) -> float:
    """The spectral gap of ``M(0)``: the smallest of :func:`spectral_gaps` (inf if none).

    Examples
    --------
    >>> import fixedpoints as fx
    >>> gap = spectral_gap(fx.sixfold(2.0))
    >>> round(gap, 4), k_ladder(gap)  # a gap above LADDER_GAP: the default ladder
    (1.2372, {'k_max': 0.01, 'k_min': 1e-06})
    """
    return min(spectral_gaps(fixed_point, rank_rtol=rank_rtol), default=math.inf)


def k_ladder(gap: float) -> dict[str, float]:
    """The ends of the ``k`` ladder for a spectral gap ``gap`` of ``M(0)``.

    The default ladder ``k = K_MAX .. K_MIN`` scaled by ``min(1, gap / LADDER_GAP)``:
    a smaller gap brings the fast eigenvalues closer to 0, so the slow
    branches stay asymptotic (``|lambda| <= 0.1 min |lambda_fast|``) and
    separated from the fast ones only at proportionally smaller ``k``. The
    ladder keeps its span in decades, and is never scaled up.

    Parameters
    ----------
    gap : float
        ``> 0``, or inf (no fast eigenvalue: the default ladder), e.g.
        :func:`spectral_gap`.

    Returns
    -------
    dict
        ``{"k_max": ..., "k_min": ...}``, keyword arguments of
        :func:`response.modes.slow.slow_modes`.

    Examples
    --------
    >>> k_ladder(1.0)
    {'k_max': 0.01, 'k_min': 1e-06}
    >>> k_ladder(0.025)
    {'k_max': 0.005, 'k_min': 5e-07}
    """
    if gap != math.inf:
        gap = positive(gap, "gap")
    scale = min(1.0, gap / LADDER_GAP)
    return {"k_max": K_MAX * scale, "k_min": K_MIN * scale}
