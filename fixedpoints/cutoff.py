"""The weak-chain cutoff: the weakest strength level a model keeps, as a parameter of the model.

Chains split into weaker ones without end in the Boltzmann equation, so the
levels ``f_m = xi^m -> 0`` proliferate as ``m -> -inf``; physically the
proliferation stops where weak chains fuse into strong ones faster than they
split (docs/physics.rst, "The weak-chain cutoff"). With a cutoff ``f_min``
(units of ``f0``, the strength of level ``m = 0``) the model keeps the levels
with ``f_m >= f_min``::

    m_lo = ceil(log(f_min) / log(xi)),

and closes the window below them conservatively
(:func:`fixedpoints.boltzmann.jacobian`, ``closure="conservative"``: a splitting
product that would fall on ``m_lo - 1`` enters ``m_lo + 1`` with its force kept),
as every window of the operator is. The weak end is then no truncation to be
converged but part of the model: the window policies move and check the
strong end only.
"""

from __future__ import annotations

import math

from .fixedpoint import FixedPoint
from .validate import instance, real

__all__ = ["CUTOFF_RTOL", "cutoff_level", "with_cutoff"]

#: ``log(f_min) / log(xi)`` this close to an integer ``m`` (relative to ``max(|m|, 1)``)
#: counts as ``m``: ``f_min = xi^m`` computed in floating point keeps the level ``m``.
CUTOFF_RTOL = 1e-9


def cutoff_level(fixed_point: FixedPoint, cutoff: object, m_hi: int) -> int:
    """The weakest level ``m_lo`` kept by the cutoff ``f_min = cutoff``: ``f_m >= f_min``.

    Parameters
    ----------
    fixed_point : FixedPoint
        A 4N-fold fixed point (the 6-fold model has a single level and no weak end).
    cutoff : float
        ``f_min`` in units of ``f0``, with ``0 < f_min <= f_{m_hi - 1} = xi^(m_hi - 1)``
        so that at least two levels are kept (the conservative closure needs two).
    m_hi : int
        The strongest level of the window the cutoff is applied to.

    Returns
    -------
    int
        ``ceil(log(f_min) / log(xi))``, an integer within :data:`CUTOFF_RTOL` of the
        ratio counting as the ratio.

    Raises
    ------
    TypeError
        If ``fixed_point`` is no :class:`FixedPoint` or ``cutoff`` is not a real number.
    ValueError
        If ``cutoff`` is not finite, outside ``(0, xi^(m_hi - 1)]``, or the model is
        the 6-fold one.
    """
    instance(fixed_point, "fixed_point", FixedPoint)
    f_min = real(cutoff, "cutoff")
    xi = fixed_point.star.xi
    if not fixed_point.star.level_shift:
        raise ValueError(
            f"cutoff must be None for {fixed_point.label}: the 6-fold model has the single "
            f"level m = 0 (xi = 1), so no weak levels to cut; got cutoff = {f_min!r}"
        )
    strongest = xi ** (m_hi - 1)
    if not 0 < f_min <= strongest * (1 + CUTOFF_RTOL):
        raise ValueError(
            f"cutoff must lie in (0, {strongest:.6g}] (f_min in units of f0; the levels "
            f"f_m = xi^m >= f_min are kept, at least two of them up to the strongest "
            f"m_hi = {m_hi}, f = {xi**m_hi:.6g}, xi = {xi:.6g}), got cutoff = {f_min!r}"
        )
    ratio = math.log(f_min) / math.log(xi)
    nearest = round(ratio)
    if abs(ratio - nearest) <= CUTOFF_RTOL * max(abs(nearest), 1):
        return int(nearest)
    return math.ceil(ratio)


def with_cutoff(fixed_point: FixedPoint, cutoff: object, m_hi: int) -> FixedPoint:
    """``fixed_point`` on the levels ``cutoff_level(...) .. m_hi`` (see :func:`cutoff_level`)."""
    return fixed_point.with_window(cutoff_level(fixed_point, cutoff, m_hi), m_hi)
