"""The linearised transport operator about a fixed point, with x-gradients restored.

Perturbing ``P = Pbar + u`` with ``u ~ exp(i k x)`` turns
``(sin th d/dx + cos th d/dz) P = F(P)`` into (PHYSICS.md, "Linear response")::

    C du/dz = (J - i k S) u,      C = diag(cos th),  S = diag(sin th),

with ``J`` the Jacobian of ``F`` at ``Pbar`` under the conservative closure.
Rows with ``cos th = 0`` (the 6-fold horizontal chains) are algebraic; they
are eliminated by a Schur complement, leaving ``du_a/dz = M(k) u_a`` on the
*active* (non-horizontal) components::

    M(k) = C_a^-1 (A_aa - A_ah A_hh^-1 A_ha),    u_h = -A_hh^-1 A_ha u_a,
    A = J - i k S.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from .boltzmann import Closure, jacobian
from .fixedpoint import FixedPoint

__all__ = ["Transport", "transport"]


@dataclass(frozen=True)
class Transport:
    """The operator ``C du/dz = (J - i k S) u`` of a fixed point on its window.

    Attributes
    ----------
    fixed_point : FixedPoint
        The background ``Pbar``.
    J : ndarray, shape (n, n)
        Dense Jacobian ``dF/dP`` (``n = n_dirs * n_levels``, direction-major).
    active, horizontal : ndarray of int
        Flat indices with ``cos th != 0`` and ``cos th = 0``.
    cos, sin : ndarray, shape (n,)
        ``cos th`` and ``sin th`` of every flat index.
    f : ndarray, shape (n,)
        Strength ``f_m`` of every flat index.
    """

    fixed_point: FixedPoint
    J: np.ndarray
    active: np.ndarray
    horizontal: np.ndarray
    cos: np.ndarray
    sin: np.ndarray
    f: np.ndarray
    pattern: sp.csr_matrix

    @property
    def down(self) -> np.ndarray:
        """Positions in ``active`` of the downward chains (prescribed at the top, ``z = 0``)."""
        return np.flatnonzero(self.cos[self.active] > 0)

    @property
    def up(self) -> np.ndarray:
        """Positions in ``active`` of the upward chains (prescribed at the bottom, ``z = d``)."""
        return np.flatnonzero(self.cos[self.active] < 0)

    @property
    def size(self) -> int:
        """Number of active components (the order of ``M(k)``)."""
        return self.active.size

    def _blocks(self, k: float) -> tuple[np.ndarray, ...]:
        A = self.J - 1j * k * np.diag(self.sin) if k else self.J.astype(complex)
        a, h = self.active, self.horizontal
        return A[np.ix_(a, a)], A[np.ix_(a, h)], A[np.ix_(h, a)], A[np.ix_(h, h)]

    def matrix(self, k: float = 0.0) -> np.ndarray:
        """``M(k)`` with ``du_a/dz = M(k) u_a`` (complex; real-valued when ``k = 0``).

        Raises
        ------
        ValueError
            If ``k`` is not finite.
        """
        k = float(k)
        if not np.isfinite(k):
            raise ValueError(f"k must be finite, got {k}")
        Aaa, Aah, Aha, Ahh = self._blocks(k)
        if self.horizontal.size:
            Aaa = Aaa - Aah @ np.linalg.solve(Ahh, Aha)
        M = Aaa / self.cos[self.active][:, None]
        return M.real.copy() if k == 0 else M

    def rebuild(self, k: float, u_active: np.ndarray) -> np.ndarray:
        """Full perturbation ``u`` from its active part (``u_h = -A_hh^-1 A_ha u_a``).

        ``u_active`` has the active components on its first axis; extra axes
        (depths, loads) are carried along.
        """
        u_active = np.asarray(u_active)
        out = np.zeros((self.cos.size,) + u_active.shape[1:], dtype=complex)
        out[self.active] = u_active
        if self.horizontal.size:
            _, _, Aha, Ahh = self._blocks(float(k))
            flat = u_active.reshape(u_active.shape[0], -1)
            out[self.horizontal] = (-np.linalg.solve(Ahh, Aha @ flat)).reshape(
                (self.horizontal.size,) + u_active.shape[1:]
            )
        return out

    @cached_property
    def subnetworks(self) -> tuple[np.ndarray, ...]:
        """Active indices grouped into independent sub-networks.

        Found as the connected components of the model's coupling graph (the
        structural pattern of ``J`` after eliminating horizontal chains), so
        no parity rule is assumed. Each entry is an array of positions into
        ``active`` (not flat indices).
        """
        G = self.pattern
        if self.horizontal.size:
            # Elimination couples everything linked through a horizontal chain.
            h = self.horizontal
            G = G + G[:, h] @ G[h, :]
        G = G[self.active][:, self.active]
        n, labels = connected_components(G, directed=False)
        return tuple(np.flatnonzero(labels == c) for c in range(n))


def transport(fp: FixedPoint, closure: Closure = "conservative") -> Transport:
    """Build the linear transport operator of a fixed point on its window.

    Parameters
    ----------
    fp : FixedPoint
        An admissible fixed point.
    closure : {"conservative", "truncate"}
        Window closure of the Jacobian; ``"conservative"`` (default) keeps
        force balance exact, ``sum f_m n_n J[(n, m), :] = 0``.

    Raises
    ------
    ValueError
        If the fixed point is not admissible.
    """
    if not fp.admissible:
        raise ValueError(f"{fp.label} is not admissible: {'; '.join(fp.issues)}")
    star, M = fp.star, fp.n_levels
    J = fp.jacobian(closure).toarray()
    cos = np.repeat(star.cos, M)
    sin = np.repeat(star.sin, M)
    f = np.tile(fp.f, star.n_dirs)
    pattern = abs(jacobian(star, np.ones_like(fp.P), closure)).tocsr()
    pattern.data[:] = 1.0
    return Transport(
        fixed_point=fp,
        J=J,
        active=np.flatnonzero(cos != 0),
        horizontal=np.flatnonzero(cos == 0),
        cos=cos,
        sin=sin,
        f=f,
        pattern=pattern,
    )
