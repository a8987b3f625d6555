"""Plate conditions of the nonlinear slab: ingoing chain densities in the paper's indexing.

Socolar (2003, Sec. 2.2) writes ``theta_n = (n - 1/2) pi / (2N)`` with ``n``
taken modulo ``4N`` (6-fold: ``(n - 1/2) pi / 3`` modulo 6), the library's
convention too, so the paper's ``n = 0, 1`` are the two downward directions
next to the vertical, ``theta = -+pi/(4N)``. Arrays are indexed
``i = n - 1``, so the paper's ``n`` is the array index ``(n - 1) mod n_dirs``:
``n = 1`` is index 0 (``theta = +pi/(4N)``) and ``n = 0`` is index
``n_dirs - 1`` (``theta = -pi/(4N)``).

At the top plate (``z = 0``) only the downward chains are ingoing, at the
bottom plate (``z = d``) only the upward ones (Socolar, Schaeffer & Claudin
2002): a condition on any other chain is refused.

Presets (:data:`PRESETS`) are the two top conditions of Socolar (2003, "Remark on
boundary conditions") for the 8-fold model, with the bottom their reflection
through the horizontal:

* ``BC1``: ``P[0,5] = P[1,5] = 1``;
* ``BC2``: ``P[0,1] = P[1,1] = xi^5`` as printed. Under ``f_m = xi^m`` it
  injects ``xi`` times the vertical force of BC1 (``f_1 xi^5 = xi^6`` against
  ``f_5 = xi^5`` per chain), not the same force as the paper says;
* ``BC2-equal``: ``P[0,1] = P[1,1] = xi^4``, the variant that does inject
  the same force as BC1.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from fixedpoints.star import Star, fourfold_star
from fixedpoints.validate import integer, interval, real_array

__all__ = [
    "BOTTOM_KINDS",
    "MAX_DENSITY",
    "PRESETS",
    "chain_index",
    "injected_stress",
    "mirror_plate",
    "plate_densities",
    "plate_kind",
    "preset",
]

#: Largest prescribed density. The 6-fold slab over an absorbing bottom selects the
#: member ``a = P_down``, admissible up to ``a = 1e6`` (``SIXFOLD_MAX_SPREAD``):
#: measured unique at ``b = 1e3`` and ``1e6``, a near-singular Newton matrix
#: (densities spread over 1e16) at ``1e8`` and ``1e12``, and a stream of overflow
#: warnings ending "not converged" at ``1e300``.
MAX_DENSITY = 1e6

#: The named bottom plates of :func:`fixedpoints.nonlinear_slab`.
BOTTOM_KINDS = ("mirror", "reflecting")

#: Preset names and their top conditions as functions of xi (8-fold model, mirror bottom).
PRESETS = {
    "BC1": lambda xi: {(0, 5): 1.0, (1, 5): 1.0},
    "BC2": lambda xi: {(0, 1): xi**5, (1, 1): xi**5},
    "BC2-equal": lambda xi: {(0, 1): xi**4, (1, 1): xi**4},
}


def chain_index(star: Star, n: int) -> int:
    """Array index ``(n - 1) mod n_dirs`` of the paper's direction ``n`` (modulo ``n_dirs``)."""
    return (integer(n, "n") - 1) % star.n_dirs


def plate_kind(spec: object, side: str, names: tuple[str, ...] = (), *, none: bool = True) -> None:
    """Refuse a plate condition of the wrong kind before its values are read.

    A plate is a mapping, an array (or a list or tuple of rows), ``None``
    (unless ``none`` is False), or one of the strings ``names``.

    Raises
    ------
    TypeError
        For anything else (bytes, other strings when ``names`` is empty, numbers, objects).
    ValueError
        For a string that is not one of ``names``.
    """
    if isinstance(spec, str) and names:
        if spec not in names:
            raise ValueError(
                f"{side} must be a mapping, an array, "
                + ", ".join(repr(n) for n in names)
                + f" or None, got {spec!r}"
            )
        return
    if (spec is None and none) or isinstance(spec, Mapping | np.ndarray | list | tuple):
        return
    kinds = ["a mapping {(n, m): density} ({n: density}, 6-fold)", "an array"]
    kinds += [repr(n) for n in names] + (["None"] if none else [])
    raise TypeError(
        f"{side} must be {', '.join(kinds[:-1])} or {kinds[-1]}, got {type(spec).__name__} {spec!r}"
    )


def plate_densities(
    star: Star,
    spec: Mapping | np.ndarray | None,
    m: np.ndarray,
    side: str,
) -> np.ndarray:
    """Ingoing densities at one plate on the window of levels ``m``, shape ``(n_dirs, len(m))``.

    Parameters
    ----------
    star : Star
        The model.
    spec : mapping, ndarray or None
        ``{(n, m): value}`` (4N-fold) or ``{n: value}`` (6-fold) in the paper's
        indexing (see the module docstring); or an array of shape
        ``(n_dirs, len(m))`` in array order; ``None``: all zero.
    m : ndarray of int
        The window's levels (``[0]`` for the 6-fold model).
    side : {"top", "bottom"}
        Which plate: the ingoing chains are the downward ones at the top and
        the upward ones at the bottom.

    Raises
    ------
    ValueError
        For a negative or non-finite density or one above :data:`MAX_DENSITY`, a
        level outside the window, an outgoing chain, or an array of the wrong shape.
    TypeError
        For a ``spec`` of another kind (:func:`plate_kind`), keys that are not
        integers (or pairs of integers), or array entries that are not numbers.
    """
    plate_kind(spec, side)
    ingoing = star.down if side == "top" else star.up
    name = f"{side}"
    P = np.zeros((star.n_dirs, len(m)))
    if spec is None:
        return P
    if isinstance(spec, Mapping):
        for key, value in spec.items():
            if star.level_shift:
                if not (isinstance(key, tuple) and len(key) == 2):
                    raise TypeError(
                        f"{name} keys must be (n, m) pairs for the 4N-fold model, got {key!r}"
                    )
                n, level = (
                    integer(key[0], f"{name} direction n"),
                    integer(key[1], f"{name} level m"),
                )
            else:
                n, level = integer(key, f"{name} direction n"), 0
            i = chain_index(star, n)
            if i not in ingoing:
                raise ValueError(
                    f"{name}: direction n = {n} "
                    f"(theta = {np.degrees(star.theta[i]):.4g} deg) is not "
                    f"ingoing at the {side} plate; ingoing there are the paper's n in "
                    f"{sorted(int((k + 1) % star.n_dirs) for k in ingoing)}"
                )
            if not m[0] <= level <= m[-1]:
                raise ValueError(
                    f"{name}: level m = {level} lies outside the window {m[0]} .. {m[-1]}"
                )
            v = interval(
                value,
                f"{name}[{key!r}]",
                0.0,
                MAX_DENSITY,
                why="a density, at most MAX_DENSITY",
            )
            P[i, level - m[0]] = v
        return P
    A = real_array(spec, f"{name} densities", ndim=None, shape=P.shape, lo=0.0, hi=MAX_DENSITY)
    outgoing = np.setdiff1d(np.arange(star.n_dirs), ingoing)
    if np.any(A[outgoing] != 0):
        raise ValueError(
            f"{name}: only the ingoing chains (array rows {list(ingoing)}) may be prescribed"
        )
    return A


def mirror_plate(star: Star, top: np.ndarray) -> np.ndarray:
    """The reflection of top-plate densities through the horizontal: ``theta -> pi - theta``.

    The paper's direction ``n`` goes to ``2N + 1 - n`` (6-fold: ``4 - n``), so a
    downward chain at the top becomes the upward chain at the bottom with the
    same angle to the vertical.
    """
    nd = star.n_dirs
    i = np.arange(nd)
    # theta_i = (i + 1/2) 2 pi/nd  ->  pi - theta_i = theta_{nd/2 - 1 - i}
    return top[(nd // 2 - 1 - i) % nd]


def preset(name: str, N: int = 2) -> dict:
    """The top condition of a preset for the ``4N``-fold model."""
    if name not in PRESETS:
        raise ValueError(f"preset must be one of {sorted(PRESETS)}, got {name!r}")
    return PRESETS[name](fourfold_star(N).xi)


def injected_stress(star: Star, top: Mapping) -> float:
    """Vertical stress ``sum f_m cos^2(theta_n) P[n, m]`` carried by the prescribed top chains."""
    total = 0.0
    for key, value in top.items():
        n, m = key if isinstance(key, tuple) else (key, 0)
        i = chain_index(star, n)
        total += star.xi**m * star.cos[i] ** 2 * value
    return total
