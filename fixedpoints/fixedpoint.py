"""The :class:`FixedPoint` result object: a homogeneous solution on a window of levels."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.sparse as sp

from .boltzmann import Closure, jacobian, rhs
from .reprs import ShortRepr
from .star import Star
from .validate import choice, integer, real_array, tolerance
from .window import MAX_LEVELS, choose_window

__all__ = ["FixedPoint", "Stress"]

_TINY = np.finfo(float).tiny


@dataclass(frozen=True)
class Stress:
    """Stress tensor ``sigma_ab = sum_{n,m} f_m n_a n_b P[n,m]`` (units of ``f0 / lambda``).

    ``n = (sin theta, cos theta)`` in ``(x, z)``; ``zz`` is the vertical
    normal stress, ``xx`` the horizontal one, ``xz`` the shear stress.
    """

    xx: float
    xz: float
    zz: float

    @property
    def tensor(self) -> np.ndarray:
        """The 2x2 tensor ``[[xx, xz], [xz, zz]]``."""
        return np.array([[self.xx, self.xz], [self.xz, self.zz]])


@dataclass(frozen=True, repr=False)
class FixedPoint(ShortRepr):
    """A homogeneous fixed point ``F(P) = 0`` of a DFCN model on a window of levels.

    Attributes
    ----------
    star : Star
        Directions and splitting rule of the model.
    family : str
        ``"sixfold"``, ``"isotropic"`` or ``"anisotropic"``.
    label : str
        Short human-readable name, e.g. ``"8-fold j=1 (symmetric), p=10"``.
    params : dict
        The closed-form parameters (``a``, ``theta0``; ``N``, ``p``, ``j``,
        ``q0``, ``x0``, ``phase``, ...).
    m : ndarray of int
        Strength levels of the window, ``m_lo .. m_hi``.
    P : ndarray, shape (n_dirs, len(m))
        Densities ``P[n, m]`` (per unit length ``lambda``).
    issues : tuple of str
        What makes the member unphysical or undefined (empty when admissible).
    remarks : tuple of str
        Non-fatal peculiarities (for example densities oscillating in ``m``).
    """

    star: Star
    family: str
    label: str
    params: dict[str, Any]
    m: np.ndarray
    P: np.ndarray
    issues: tuple[str, ...] = ()
    remarks: tuple[str, ...] = ()
    log_density: Callable[[np.ndarray], np.ndarray] | None = field(
        default=None, repr=False, compare=False
    )

    @property
    def theta(self) -> np.ndarray:
        """Chain directions ``theta_n`` from ``+z`` (radians)."""
        return self.star.theta

    @property
    def f(self) -> np.ndarray:
        """Strengths ``f_m = xi^m`` of the window's levels (units of ``f0``)."""
        return self.star.levels(self.m)

    @property
    def admissible(self) -> bool:
        """True when the member has finite, positive densities and finite stress."""
        return not self.issues

    @property
    def n_levels(self) -> int:
        """Number of strength levels in the window."""
        return self.m.size

    def density(self, m: np.ndarray) -> np.ndarray:
        """Closed-form densities ``P[n, m]`` at arbitrary integer levels, shape (n_dirs, len(m)).

        Values below the smallest normal float are returned as exact zeros.
        """
        m = np.atleast_1d(real_array(m, "m", ndim=None))
        if self.log_density is None:
            raise ValueError(f"{self.label}: no closed form is attached to this fixed point")
        with np.errstate(over="ignore", invalid="ignore"):
            P = np.exp(self.log_density(m))
        P[P < _TINY] = 0.0
        return P

    def with_window(self, m_lo: int, m_hi: int) -> FixedPoint:
        """The same fixed point evaluated on the window ``m_lo .. m_hi``."""
        m_lo, m_hi = integer(m_lo, "m_lo"), integer(m_hi, "m_hi")
        if self.star.level_shift == 0:
            if (m_lo, m_hi) != (0, 0):
                raise ValueError(
                    f"the 6-fold model has the single level m = 0: m_lo = m_hi = 0, got "
                    f"m_lo = {m_lo}, m_hi = {m_hi}"
                )
            return self
        if m_hi - m_lo >= 2 * MAX_LEVELS:
            raise ValueError(
                f"a window holds at most {2 * MAX_LEVELS} levels, got m_lo = {m_lo}, m_hi = {m_hi}"
            )
        if m_hi < m_lo:
            raise ValueError(f"need m_lo <= m_hi, got m_lo = {m_lo}, m_hi = {m_hi}")
        m = np.arange(int(m_lo), int(m_hi) + 1)
        return dataclasses.replace(self, m=m, P=self.density(m))

    def windowed(self, tol: float) -> FixedPoint:
        """The same fixed point on the window of levels that ``tol`` picks.

        The window is chosen from the closed form as the constructors do
        (:func:`fixedpoints.window.choose_window`): it keeps every level whose
        stress ``f_m max_n P[n, m]`` is at least ``tol`` times the largest at
        the weak end, and ``min(tol, 1e-6)`` at the strong end. Members with
        a single level (6-fold) or no usable closed form (inadmissible ones)
        are returned unchanged.

        Raises
        ------
        TypeError, ValueError
            If ``tol`` is not a number in ``(0, 1)``.

        Examples
        --------
        >>> import fixedpoints as fx
        >>> fp = fx.anisotropic(2, 1, 10.0)  # constructor default tol = 1e-13
        >>> [int(m) for m in fp.m[[0, -1]]], [int(m) for m in fp.windowed(1e-4).m[[0, -1]]]
        ([-84, 4], [-24, 3])
        """
        tol = tolerance(tol)
        if self.star.level_shift == 0 or not self.admissible or self.log_density is None:
            return self
        m_lo, m_hi = choose_window(self.log_density, math.log(self.star.xi), tol)
        return self.with_window(m_lo, m_hi)

    def _require_finite(self) -> None:
        if not np.all(np.isfinite(self.P)):
            raise ValueError(f"{self.label} has non-finite densities: {'; '.join(self.issues)}")

    def _require_admissible(self, what: str) -> None:
        if not self.admissible:
            raise ValueError(
                f"{self.label} is not admissible, so its {what} is meaningless: "
                + "; ".join(self.issues)
            )

    def background(self) -> tuple[np.ndarray, np.ndarray]:
        """Closed-form densities just outside the window, at ``m_lo - 1`` and ``m_hi + 1``."""
        if self.star.level_shift == 0:
            zero = np.zeros(self.star.n_dirs)
            return zero, zero
        edges = self.density(np.array([self.m[0] - 1, self.m[-1] + 1]))
        return edges[:, 0], edges[:, 1]

    def residual(self) -> float:
        """``max |F(P)| / max P`` on the window, with the closed form outside it.

        Raises
        ------
        ValueError
            If the member is not admissible (``issues`` says why: for example
            densities beyond the float range, where the residual is rounding
            of huge numbers, not a property of the member).
        """
        self._require_admissible("residual")
        below, above = self.background()
        if not (np.all(np.isfinite(below)) and np.all(np.isfinite(above))):
            raise ValueError(f"{self.label}: densities outside the window are not finite")
        F = rhs(self.star, self.P, below, above)
        return float(np.max(np.abs(F)) / np.max(self.P))

    def jacobian(self, closure: Closure = "conservative") -> sp.csr_matrix:
        """Jacobian ``dF/dP`` at the fixed point on its window (see :func:`boltzmann.jacobian`)."""
        choice(closure, "closure", ("conservative", "truncate"))
        self._require_finite()
        return jacobian(self.star, self.P, closure)

    def stress(self) -> Stress:
        """Stress tensor ``sigma_ab = sum_{n,m} f_m n_a n_b P[n, m]``.

        Raises
        ------
        ValueError
            If the member is not admissible: its stress diverges or is
            undefined (``issues`` says why), so the sum over the window is no
            value of it.
        """
        self._require_admissible("stress")
        zz, xz, xx = self.star.stress(self.m, self.P)
        return Stress(xx=float(xx), xz=float(xz), zz=float(zz))
