"""The discrete Boltzmann equation of a DFCN model and its Jacobian.

On a window of strength levels ``m_lo .. m_hi`` the right-hand side is
(Socolar 2003, Eq. 2.6, splitting step ``s``, level shift ``l``)::

    F[n,m] = - P[n,m] + P[n+s,m+l] + P[n-s,m+l]
             + P[n+s,m-l] P[n-s,m-l]
             - P[n,m] (P[n-2s,m] + P[n+2s,m])

with directions taken modulo ``n_dirs``. It is the sum over two processes,

* splitting  ``(n, m) -> (n+s, m-l) + (n-s, m-l)`` at rate ``P[n,m]``,
* fusion     ``(n+s, m) + (n-s, m) -> (n, m+l)`` at rate ``P[n+s,m] P[n-s,m]``,

each of which conserves the force vector ``f_m n_n`` because
``n_{n+s} + n_{n-s} = 2 cos(alpha) n_n = xi n_n``. Arrays ``P`` have shape
``(n_dirs, n_levels)`` and are flattened in C order (direction-major) for the
Jacobian.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
import scipy.sparse as sp

from .star import Star
from .validate import choice, instance, real_array

__all__ = ["rhs", "jacobian", "Closure"]

Closure = Literal["truncate", "conservative"]

_TINY = np.finfo(float).tiny


def _background(P: np.ndarray, edge: np.ndarray | None, name: str) -> np.ndarray:
    if edge is None:
        return np.zeros(P.shape[0])
    edge = real_array(edge, name, ndim=None)
    if edge.shape != (P.shape[0],):
        raise ValueError(f"{name} must have shape ({P.shape[0]},), got {edge.shape}")
    return edge


def _check_P(star: Star, P: np.ndarray) -> np.ndarray:
    instance(star, "star", Star)
    P = real_array(P, "P", ndim=None)
    if P.ndim != 2 or P.shape[0] != star.n_dirs or P.shape[1] < 1:
        raise ValueError(f"P must have shape ({star.n_dirs}, n_levels >= 1), got {P.shape}")
    if star.level_shift == 0 and P.shape[1] != 1:
        raise ValueError(f"the 6-fold model has a single level: P must be ({star.n_dirs}, 1)")
    return P


def rhs(
    star: Star,
    P: np.ndarray,
    below: np.ndarray | None = None,
    above: np.ndarray | None = None,
    closure: Closure = "truncate",
) -> np.ndarray:
    """Right-hand side ``F[n, m](P)`` of the discrete Boltzmann equation.

    Parameters
    ----------
    star : Star
        The model's star of directions.
    P : ndarray, shape (n_dirs, n_levels)
        Chain densities on the window ``m_lo .. m_hi``.
    below, above : ndarray, shape (n_dirs,), optional
        Background densities at ``m_lo - 1`` and ``m_hi + 1`` (default zero);
        ignored by the 6-fold model, which has no strength ladder.
    closure : {"truncate", "conservative"}
        ``"truncate"`` (default): the window sits in the fixed background
        ``below``/``above``; what is produced outside it is lost. With
        ``"conservative"`` (``below`` and ``above`` must be None) the window is
        closed as in :func:`jacobian`: a splitting product that would fall on
        ``m_lo - 1`` enters ``m_lo + 1`` with weight ``xi^-2``, a fusion
        product that would fall on ``m_hi + 1`` enters ``m_hi - 1`` with weight
        ``xi^2``. Then ``sum_{n,m} f_m n_n F[n, m] = 0`` for every ``P``
        (exact force balance on the window) and :func:`jacobian` with the same
        closure is the exact derivative. Needs at least two levels.

    Returns
    -------
    ndarray, shape (n_dirs, n_levels)
        ``F[n, m]`` as in the module docstring.
    """
    if closure not in ("truncate", "conservative"):
        raise ValueError(f"closure must be 'truncate' or 'conservative', got {closure!r}")
    P = _check_P(star, P)
    s, ell = star.s, star.level_shift
    if closure == "conservative" and ell:
        if below is not None or above is not None:
            raise ValueError("the conservative closure takes no background: pass below=above=None")
        if P.shape[1] < 2:
            raise ValueError("the conservative closure needs a window of at least 2 levels")
    if ell:
        Pp = np.column_stack([_background(P, below, "below"), P, _background(P, above, "above")])
        higher, lower = Pp[:, 2:], Pp[:, :-2]
    else:
        higher = lower = P

    def shift(A: np.ndarray, d: int) -> np.ndarray:
        """``shift(A, d)[n] = A[n + d]`` with directions modulo ``n_dirs``."""
        return np.roll(A, -d, axis=0)

    F = (
        -P
        + shift(higher, s)
        + shift(higher, -s)
        + shift(lower, s) * shift(lower, -s)
        - P * (shift(P, -2 * s) + shift(P, 2 * s))
    )
    if closure == "conservative" and ell:
        # Splitting of level m_lo: products (n +- s, m_lo - 1) -> (n +- s, m_lo + 1) / xi^2.
        F[:, 1] += (shift(P[:, 0], s) + shift(P[:, 0], -s)) / star.xi**2
        # Fusion into m_hi + 1 -> m_hi - 1 with weight xi^2.
        F[:, -2] += star.xi**2 * shift(P[:, -1], s) * shift(P[:, -1], -s)
    return F


def jacobian(star: Star, P: np.ndarray, closure: Closure = "truncate") -> sp.csr_matrix:
    """Analytic Jacobian ``dF/dP`` on a window of levels, as a sparse matrix.

    Parameters
    ----------
    star : Star
        The model's star of directions.
    P : ndarray, shape (n_dirs, n_levels)
        Densities at which to linearise (flattened direction-major).
    closure : {"truncate", "conservative"}
        ``"truncate"``: the exact Jacobian of :func:`rhs` with fixed
        background (perturbations outside the window vanish, products that
        fall outside are lost). ``"conservative"``: products that would fall
        outside the window are put two levels inside it with their force
        preserved: a splitting product at ``m_lo - 1`` enters ``m_lo + 1`` with
        weight ``xi^-2``, a fusion product at ``m_hi + 1`` enters ``m_hi - 1``
        with weight ``xi^2``. Then ``sum f_m n_n J[(n,m), :] = 0`` exactly, and
        since the level moves by two the parity of ``n + m`` is kept, so the
        independent sub-networks of the model stay independent. Needs at least
        two levels.

    Returns
    -------
    scipy.sparse.csr_matrix, shape (n_dirs * n_levels,) * 2
        ``J[(n, m), (n', m')] = dF[n, m] / dP[n', m']``. Entries whose
        magnitude would be subnormal are set to zero.

    Notes
    -----
    ``J = sum_processes (products - reactants) (d rate / dP)^T``: every column
    block below is one process with its stoichiometry, so force balance holds
    column by column.
    """
    choice(closure, "closure", ("truncate", "conservative"))
    P = _check_P(star, P)
    nd, M = P.shape
    s, ell, xi = star.s, star.level_shift, star.xi
    if closure == "conservative" and ell and M < 2:
        raise ValueError("the conservative closure needs a window of at least 2 levels")
    i, lev = np.meshgrid(np.arange(nd), np.arange(M), indexing="ij")
    i, lev = i.ravel(), lev.ravel()

    def idx(n: np.ndarray, m: np.ndarray) -> np.ndarray:
        return (n % nd) * M + m

    rows, cols, vals = [], [], []

    def product(n: np.ndarray, m: np.ndarray, col: np.ndarray, coeff: np.ndarray) -> None:
        """Add ``coeff`` at product ``(n, m)`` in column ``col``, closing the window."""
        inside = (m >= 0) & (m < M)
        rows.append(idx(n[inside], m[inside]))
        cols.append(col[inside])
        vals.append(coeff[inside])
        if closure == "conservative" and ell:
            below, above = m < 0, m >= M
            for out, edge, weight in ((below, 1, xi**-2), (above, M - 2, xi**2)):
                rows.append(idx(n[out], np.full(out.sum(), edge)))
                cols.append(col[out])
                vals.append(weight * coeff[out])

    # Splitting of (i, lev): rate P[i, lev], d rate / dP[i, lev] = 1.
    col = idx(i, lev)
    one = np.ones(col.size)
    rows.append(col)
    cols.append(col)
    vals.append(-one)
    product(i + s, lev - ell, col, one)
    product(i - s, lev - ell, col, one)

    # Fusion of a = (i + s, lev) and b = (i - s, lev) into (i, lev + ell).
    a, b = idx(i + s, lev), idx(i - s, lev)
    Pa, Pb = P.ravel()[a], P.ravel()[b]
    for col, coeff in ((a, Pb), (b, Pa)):
        rows.extend([a, b])
        cols.extend([col, col])
        vals.extend([-coeff, -coeff])
        product(i, lev + ell, col, coeff)

    data = np.concatenate(vals)
    data[np.abs(data) < _TINY] = 0.0
    J = sp.coo_matrix(
        (data, (np.concatenate(rows), np.concatenate(cols))), shape=(nd * M, nd * M)
    ).tocsr()
    J.eliminate_zeros()
    return J
