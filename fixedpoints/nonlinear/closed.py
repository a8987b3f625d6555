"""The fixed point of a closed window nearest to a family member.

A family member is an exact fixed point of the infinite ladder of levels;
the nonlinear slab (:mod:`fixedpoints.nonlinear.slab`) and its linearisation
use the window closed conservatively (:func:`fixedpoints.boltzmann.rhs`).
:func:`closed_fixed_point` moves a member onto the closed window's fixed
point, so that a slab whose plates carry its ingoing densities sits on it.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from fixedpoints.boltzmann import jacobian, rhs
from fixedpoints.fixedpoint import FixedPoint

__all__ = ["closed_fixed_point"]


def closed_fixed_point(
    fixed_point: FixedPoint, *, tol: float = 1e-13, max_iter: int = 50
) -> FixedPoint:
    """The homogeneous fixed point of the closed window nearest to ``fixed_point``.

    A family member is an exact fixed point of the infinite ladder, not of
    the window closed conservatively (:func:`fixedpoints.boltzmann.rhs`),
    whose last levels differ. Gauss-Newton with least-squares steps (the
    Jacobian is singular along the family) moves it onto
    ``F_closed(P) = 0``; a slab whose plates carry its ingoing densities then
    sits exactly on it, and its linear response (with the conservative
    closure of :func:`fixedpoints.boltzmann.jacobian`) is the exact
    linearisation of the nonlinear slab. 6-fold points are returned unchanged.
    The step is halved until ``|F|`` falls (measured: the full step from the
    8-fold ``j = 1``, ``p = 10`` member overshoots by seven orders).

    Raises
    ------
    ValueError
        If the iteration does not reach ``max |F| <= tol * max P``.
    """
    if not fixed_point.star.level_shift:
        return fixed_point
    star, P = fixed_point.star, np.array(fixed_point.P, dtype=float)
    scale = float(P.max())
    F = rhs(star, P, closure="conservative")
    for _ in range(max_iter):
        if np.max(np.abs(F)) <= tol * scale:
            break
        J = jacobian(star, P, "conservative").toarray()
        step = np.linalg.lstsq(J, -F.ravel(), rcond=1e-13)[0].reshape(P.shape)
        t, norm = 1.0, np.linalg.norm(F)
        while t > 1e-8:  # halve the step until |F| falls
            P_new = np.maximum(P + t * step, 0.0)
            F_new = rhs(star, P_new, closure="conservative")
            if np.linalg.norm(F_new) < (1 - 1e-4 * t) * norm:
                break
            t /= 2
        P, F = P_new, F_new
    else:
        raise ValueError(f"{fixed_point.label}: no fixed point of the closed window found near it")
    change = float(
        np.max(np.abs(P - fixed_point.P) * fixed_point.f) / np.max(fixed_point.P * fixed_point.f)
    )
    return dataclasses.replace(
        fixed_point,
        label=fixed_point.label + " (closed window)",
        P=P,
        remarks=fixed_point.remarks
        + (f"moved onto the closed window's fixed point (stress-weighted change {change:.2g})",),
    )
