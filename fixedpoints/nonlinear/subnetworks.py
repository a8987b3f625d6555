"""Closed sub-networks of the slab's chains and the reflection ``x -> -x`` between them.

The slab equations couple only the chains of a connected component of the
Jacobian's graph (a closed sub-network: the 8-fold model's two), so each is
solved alone; a sub-network whose problem is the mirror image of a solved
one's takes that solution reflected (:func:`fixedpoints.nonlinear_slab`).
"""

from __future__ import annotations

import numpy as np
from scipy.sparse.csgraph import connected_components

from fixedpoints.boltzmann import jacobian, rhs
from fixedpoints.star import Star


def _components(star: Star, M: int) -> list[np.ndarray]:
    """Closed sub-networks: connected components of the Jacobian's graph at a generic ``P``."""
    P = np.random.default_rng(1).uniform(0.5, 1.5, (star.n_dirs, M))
    closure = "conservative" if star.level_shift and M >= 2 else "truncate"
    J = jacobian(star, P, closure)
    n, labels = connected_components(abs(J) + abs(J).T, directed=False)
    return [np.flatnonzero(labels == c) for c in range(n)]


def _x_mirror(star: Star, M: int) -> np.ndarray | None:
    """The reflection ``x -> -x`` on the chains, if it maps the slab equations onto themselves.

    ``q[n * M + m] = n' * M + m`` with ``theta_n' = -theta_n``, so that ``P[q]``
    is the reflected state; returned when ``F(P[q]) = F(P)[q]`` at a generic
    ``P`` (to rounding), which with ``cos theta_n' = cos theta_n`` makes the
    reflection of a solution a solution of the reflected plate conditions.
    """
    turn = np.exp(1j * star.theta)
    p = np.array([int(np.argmin(np.abs(turn - np.conj(t)))) for t in turn])
    if not np.allclose(turn[p], np.conj(turn), rtol=0, atol=1e-12):
        return None
    q = (p[:, None] * M + np.arange(M)[None, :]).ravel()
    P = np.random.default_rng(3).uniform(0.5, 1.5, (star.n_dirs, M))
    closure = "conservative" if star.level_shift and M >= 2 else "truncate"
    F = rhs(star, P, closure=closure).ravel()
    F_mirror = rhs(star, P.ravel()[q].reshape(P.shape), closure=closure).ravel()
    return q if np.allclose(F_mirror, F[q], rtol=1e-13, atol=1e-13 * np.abs(F).max()) else None


def _mirror_source(
    q: np.ndarray | None, chains: np.ndarray, solved: list[np.ndarray], plates: tuple
) -> np.ndarray | None:
    """Chains whose densities, reflected, are those on ``chains``: ``P[:, chains] = P[:, src]``.

    ``src = q[chains]`` when it is a sub-network already in ``solved`` and both
    plates' densities on ``chains`` are the reflection of those on ``src``: the
    sub-network's problem is then the mirror image of a solved one, and so is
    its solution. Else None.
    """
    if q is None:
        return None
    src = q[chains]
    if not any(np.array_equal(np.sort(src), done) for done in solved):
        return None
    if not all(np.array_equal(P.ravel()[chains], P.ravel()[src]) for P in plates[:2]):
        return None
    return src
