"""Stars of force-chain directions: the 6-fold star and the 4N-fold stars.

A chain has a direction ``theta`` measured from the downward ``+z`` axis and a
unit vector ``n = (sin theta, cos theta)`` in the ``(x, z)`` plane. A chain
points *down* when ``cos theta > 0``, *up* when ``cos theta < 0`` and is
*horizontal* when ``cos theta = 0`` (only in the 6-fold star).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .validate import integer

__all__ = ["Star", "sixfold_star", "fourfold_star"]

#: |cos theta| below this is treated as exactly horizontal.
_HORIZONTAL_EPS = 1e-12


@dataclass(frozen=True)
class Star:
    """A discrete set of chain directions and its splitting rule.

    Parameters
    ----------
    n_dirs : int
        Number of directions (6, or ``4N``).
    s : int
        Splitting step: a chain of direction ``n`` splits into ``n + s`` and
        ``n - s``; the splitting half-angle is ``alpha = s * 2 pi / n_dirs``.
    level_shift : int
        Change of strength level in a splitting, ``m -> m - level_shift``:
        1 for the 4N-fold stars (``xi = 2 cos alpha != 1``), 0 for the 6-fold
        star (``xi = 1``, no strength ladder).

    Notes
    -----
    Directions are ``theta_n = (n - 1/2) * 2 pi / n_dirs`` for ``n = 1 .. n_dirs``;
    arrays are indexed ``i = n - 1``. Strength levels are ``f_m = xi^m`` with
    ``xi = 2 cos(alpha)`` (Socolar 2003, Sec. 2.2).
    """

    n_dirs: int
    s: int
    level_shift: int

    @property
    def alpha(self) -> float:
        """Splitting half-angle ``alpha = 2 pi s / n_dirs`` (radians)."""
        return 2.0 * np.pi * self.s / self.n_dirs

    @property
    def xi(self) -> float:
        """Force ratio of consecutive levels, ``xi = 2 cos(alpha)``."""
        return 1.0 if self.level_shift == 0 else 2.0 * np.cos(self.alpha)

    @cached_property
    def theta(self) -> np.ndarray:
        """Directions ``theta_n = (n - 1/2) 2 pi / n_dirs``, shape ``(n_dirs,)``."""
        n = np.arange(1, self.n_dirs + 1)
        return (n - 0.5) * 2.0 * np.pi / self.n_dirs

    @cached_property
    def cos(self) -> np.ndarray:
        """``cos theta_n``, with exact zeros for horizontal chains."""
        c = np.cos(self.theta)
        c[np.abs(c) < _HORIZONTAL_EPS] = 0.0
        return c

    @cached_property
    def sin(self) -> np.ndarray:
        """``sin theta_n``, with exact zeros for vertical chains."""
        s = np.sin(self.theta)
        s[np.abs(s) < _HORIZONTAL_EPS] = 0.0
        return s

    @property
    def down(self) -> np.ndarray:
        """Indices of downward chains (``cos theta > 0``)."""
        return np.flatnonzero(self.cos > 0)

    @property
    def up(self) -> np.ndarray:
        """Indices of upward chains (``cos theta < 0``)."""
        return np.flatnonzero(self.cos < 0)

    @property
    def horizontal(self) -> np.ndarray:
        """Indices of horizontal chains (``cos theta = 0``)."""
        return np.flatnonzero(self.cos == 0)

    @property
    def mirror(self) -> np.ndarray:
        """Index map of the mirror ``x -> -x``: ``n -> n_dirs + 1 - n``."""
        return self.n_dirs - 1 - np.arange(self.n_dirs)

    def levels(self, m: np.ndarray) -> np.ndarray:
        """Strengths ``f_m = xi^m`` of the levels ``m`` (``f_0 = 1``)."""
        return self.xi ** np.asarray(m, dtype=float)

    def stress(self, m: np.ndarray, P: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Stresses ``sigma_ab = sum_{n,m} f_m n_a n_b P[n, m]`` as ``(zz, xz, xx)``.

        ``P`` has shape ``(..., n_dirs, len(m))``; the stresses have its leading shape
        (a fixed point: scalars; a slab: one value per depth).
        """
        load = np.asarray(P) @ self.levels(m)
        sx, cz = self.sin, self.cos
        return (
            np.sum(cz * cz * load, axis=-1),
            np.sum(sx * cz * load, axis=-1),
            np.sum(sx * sx * load, axis=-1),
        )

    def needle_directions(self) -> np.ndarray:
        """The two downward directions nearest the vertical, ``(1, n_dirs)``, as indices."""
        return np.array([0, self.n_dirs - 1])


def sixfold_star() -> Star:
    """The 6-fold star: ``theta = 30, 90, ..., 330`` degrees, ``xi = 1``."""
    return Star(n_dirs=6, s=1, level_shift=0)


def fourfold_star(N: int, s: int = 1) -> Star:
    """The 4N-fold star with splitting step ``s``.

    Parameters
    ----------
    N : int
        ``N >= 2``; the star has ``4N`` directions.
    s : int
        Splitting step, ``1 <= s < N`` so that ``alpha = s pi / (2N) < pi / 2``.

    Raises
    ------
    TypeError
        If ``N`` or ``s`` is not an integer.
    ValueError
        If ``N < 2`` or ``s`` is outside ``[1, N)``.
    """
    N = integer(N, "N", lo=2)
    s = integer(s, "s")
    if not 1 <= s < N:
        raise ValueError(f"s must satisfy 1 <= s < N = {N} (alpha = s pi/2N < pi/2), got s = {s}")
    return Star(n_dirs=4 * N, s=s, level_shift=1)
