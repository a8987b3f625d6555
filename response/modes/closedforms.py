"""Closed forms of the mirror-symmetric 6-fold fixed points (docs/numerics.rst, slow modes).

For ``P_down = a`` (``a != 1``) the needle response has one slow pair
``lambda(k) = -+ i c k - D k^2``, with

* ``c = 1/sqrt3`` (peaks along the +-30 degree chains),
* ``D(a) = 4 a^2 / (sqrt3 (a^4 - 1))`` (diverges at ``a = 1``; negative, the
  pair controlled from the bottom, for ``a < 1``),

and a deep slab transmits the fraction ``1 - a^-2`` of the injected vertical
force for ``a > 1``, none for ``a < 1``.
"""

from __future__ import annotations

import math

__all__ = ["sixfold_speed", "sixfold_diffusion", "sixfold_transmitted"]

_SQRT3 = math.sqrt(3.0)


def sixfold_speed() -> float:
    """``c = 1/sqrt3``: the slow pair's direction ``x/z = +-c`` (every ``a != 1``)."""
    return 1.0 / _SQRT3


def sixfold_diffusion(a: float) -> float:
    """``D(a) = 4 a^2 / (sqrt3 (a^4 - 1))``, the slow pair's diffusion constant.

    Raises
    ------
    ValueError
        For ``a = 1``, where ``D`` diverges (the response is elliptic-like).
    """
    a = float(a)
    if a == 1.0:
        raise ValueError("a = 1: D diverges (roots lambda = +-|k|, elliptic)")
    return 4 * a * a / (_SQRT3 * (a**4 - 1))


def sixfold_transmitted(a: float) -> float:
    """Thick-slab limit of the transmitted fraction: ``1 - a^-2`` for ``a > 1``, else 0.

    A slab of depth ``d`` transmits more, by an excess decaying as ``exp(-g d)``,
    ``g`` the spectral gap of ``M(0)`` (``a = 2``: 0.766 at ``d = 2``).
    """
    a = float(a)
    return 1 - a**-2 if a > 1 else 0.0
