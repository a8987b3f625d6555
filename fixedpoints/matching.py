"""Comparable members of a ``j``-family across ``N``: the member with a given stress ratio.

The normal form ``q0 = x0 = 1`` is not a comparable member across ``N``: for
``j = 1``, ``zeta_1 = xi -> 2`` as ``N`` grows, so ``-q0 2^m + x0 e_n zeta^m``
stays positive up to high levels (at ``N = 6``, ``p = 10`` the densities reach
``1e17`` near ``m = 8`` and the member's stress ratio is ``0.017``). Since the
rescalings of Socolar (2003, Eqs. 3.13) map every ``(p, q0, x0)`` onto the
normal form, a ``j``-family is nearly a one-parameter set of physical states.
(Only nearly: the shift ``m -> m + nu`` of the force scale is an exact symmetry
for integer ``nu`` only, since the ladder samples the closed form at integer
levels; ``K``-matched members at ``p = 3`` and ``p = 30`` have normal-form
``p`` that differ by ``4e-4``, while those at ``p`` and ``p^2`` are one state
shifted by one level.) This module labels the members by a macroscopic
quantity,

    K = sigma_xx / sigma_zz,   sigma_ab = sum_{n,m} f_m n_a n_b P[n, m]

(the ratio of horizontal to vertical normal stress, Janssen's coefficient of a
granular column). ``K`` is invariant under the exact rescalings (an integer
shift of the force scale multiplies every stress component by the same
factor; ``(p, q0, x0) -> (p^q0, 1, x0/q0)`` changes nothing), equals 1 at
the isotropic point, and is what an experiment on a slab measures, so members
with the same ``K`` are compared like with like whatever ``N``.

``K`` moves away from 1 at first order in ``x0`` for ``j = 2`` and at second
order for ``j = 1``; for ``j >= 3`` on fine stars (``4N >= 12``) the
harmonics ``cos(j theta)`` and ``cos(2 theta)`` are orthogonal on the star,
``K`` hardly moves (``N = 6``, ``j = 3``: ``|K - 1| < 1e-3`` over the whole
family) and cannot label the members; :func:`stress_ratio_member` then says
which range is reachable.
"""

from __future__ import annotations

import math

from .families import DEFAULT_TOL, anisotropic
from .fixedpoint import FixedPoint
from .validate import integer, positive, real, tolerance

__all__ = ["stress_ratio", "stress_ratio_member", "RATIO_RTOL"]

#: Agreement of the returned member's ``K`` with the request (absolute, on ``K``).
RATIO_RTOL = 1e-12

#: Smallest ``x0`` (relative to ``q0 = 1``) searched: the member is isotropic to
#: about this relative order.
_X0_MIN = 1e-8

#: Growth factor of ``x0`` while bracketing.
_X0_STEP = 1.5


def stress_ratio(fixed_point: FixedPoint) -> float:
    """``K = sigma_xx / sigma_zz`` of a fixed point on its window.

    Raises
    ------
    ValueError
        If the densities are not finite (see :meth:`FixedPoint.stress`).
    """
    s = fixed_point.stress()
    return s.xx / s.zz


def stress_ratio_member(
    N: int,
    j: int,
    ratio: float,
    *,
    p: float = 10.0,
    symmetric: bool | None = None,
    s: int = 1,
    tol: float = DEFAULT_TOL,
) -> FixedPoint:
    """The member of the ``j``-family with ``sigma_xx / sigma_zz = ratio``.

    The member is ``P = p^(-2^m + x0 e_n zeta_j^m)`` (:func:`fixedpoints.anisotropic`
    with ``q0 = 1``) with ``x0 > 0`` found by root finding (Brent's method on
    ``log x0``) so that its stress ratio ``K`` (:func:`stress_ratio`, on the
    window that ``tol`` picks) equals ``ratio``. ``p`` and ``p^2`` give the
    same state one level apart (Socolar 2003, Eqs. 3.13 with ``nu = 1``);
    other values of ``p`` place the ladder differently on the closed form,
    a small difference (see the module notes).

    Parameters
    ----------
    N : int
        ``N >= 2`` (a ``4N``-fold star).
    j : int
        Family label, ``1 <= j <= 4N - 1``, as in :func:`fixedpoints.anisotropic`.
    ratio : float
        The requested ``K > 0``. ``K = 1`` is the isotropic point (refused: it
        is not a member of an anisotropic family); the reachable side and range
        depend on ``(N, j)`` (``j = 1``: ``K < 1``, down to ``0.17`` at
        ``N = 2``).
    p : float, keyword-only
        ``p > 1`` of the returned member (default 10).
    symmetric : bool or None, keyword-only
        As in :func:`fixedpoints.anisotropic`.
    s : int, keyword-only
        Splitting step.
    tol : float, keyword-only
        Window tolerance of the returned member and of the stresses that
        ``K`` is computed from.

    Returns
    -------
    FixedPoint
        With ``|stress_ratio(fp) - ratio| <= RATIO_RTOL * max(1, ratio)``.

    Raises
    ------
    ValueError
        If ``ratio`` is not reachable in the family at this ``p`` (the message
        gives the range reached before the densities left the float range, or
        the member became inadmissible), or for invalid parameters.
    TypeError
        For parameters of the wrong type.

    Examples
    --------
    >>> from fixedpoints.matching import stress_ratio, stress_ratio_member
    >>> fp = stress_ratio_member(4, 1, 0.5)
    >>> round(stress_ratio(fp), 12)
    0.5
    """
    N = integer(N, "N", lo=2)
    j = integer(j, "j", lo=1)
    ratio = positive(ratio, "ratio")
    p = real(p, "p")
    tol = tolerance(tol)
    from scipy.optimize import brentq

    if ratio == 1.0:
        raise ValueError("ratio = 1 is the isotropic point (fixedpoints.isotropic), got 1.0")

    def member(log_x0: float) -> FixedPoint:
        return anisotropic(N, j, p, symmetric, x0=math.exp(log_x0), s=s, tol=tol)

    def excess(log_x0: float) -> float:
        return stress_ratio(member(log_x0)) - ratio

    lo = math.log(_X0_MIN)
    first = member(lo)
    if not first.admissible:
        raise ValueError(
            f"the j = {j} family of the {4 * N}-fold model is not admissible near the "
            f"isotropic point: {'; '.join(first.issues)}"
        )
    f_lo = excess(lo)
    reached = [f_lo + ratio]
    hi = lo
    while True:
        nxt = hi + math.log(_X0_STEP)
        fp = member(nxt)
        if not fp.admissible:
            break
        f_hi = excess(nxt)
        reached.append(f_hi + ratio)
        if f_hi == 0.0 or math.copysign(1.0, f_hi) != math.copysign(1.0, f_lo):
            root = nxt if f_hi == 0.0 else brentq(excess, hi, nxt, xtol=1e-14, rtol=1e-15)
            out = member(root)
            err = abs(stress_ratio(out) - ratio)
            if not err <= RATIO_RTOL * max(1.0, ratio):
                raise ValueError(
                    f"ratio = {ratio:g}: the root finder reached K within {err:.3g} only "
                    "(K is not continuous in x0 at this window tolerance)"
                )
            return out
        hi, f_lo = nxt, f_hi
    raise ValueError(
        f"ratio must lie between {min(reached):.10g} and {max(reached):.10g} for the j = {j} "
        f"family of the {4 * N}-fold model at p = {p:g} (the range reached before the member "
        f"became inadmissible: {'; '.join(fp.issues)}), got {ratio:g}"
    )
