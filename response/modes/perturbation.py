"""Degenerate perturbation theory of the slow modes on ``ker M(0)`` (semisimple zero eigenvalue).

Where the zero eigenvalue of a sub-network is semisimple,
``M(k) = M0 + k M1 + k^2 M2 + ...`` is expanded on the kernel of ``M0``
(right basis ``R``, left basis ``L``, ``L^H R = I``): the eigenvalues
``mu_j`` of ``L^H M1 R`` give ``c_j = i mu_j``, and with the eigenvectors
``r_j = R y_j``, ``l_j = L w_j`` of that matrix and the group inverse ``M0^#``::

    -D_j = l_j^H M2 r_j - l_j^H M1 M0^# M1 r_j.

No ``k`` ladder and no fit: :func:`response.modes.slow.slow_modes` reports these
values as ``c_pt``, ``D_pt`` next to the fitted ones.
"""

from __future__ import annotations

import numpy as np

__all__ = ["perturbative_modes"]

_EPS = np.finfo(float).eps

#: First-order eigenvalues closer than this fraction of their scale leave ``D`` undefined.
_DEGENERATE = 1e-6


def _null(A: np.ndarray, dim: int) -> np.ndarray:
    """Orthonormal basis of the ``dim`` smallest right singular vectors of ``A``."""
    _, _, Vh = np.linalg.svd(A)
    return Vh[A.shape[0] - dim :].conj().T


def perturbative_modes(
    M0: np.ndarray, M1: np.ndarray, M2: np.ndarray, dim: int
) -> tuple[np.ndarray, np.ndarray]:
    """``(c, D)`` of the ``dim`` slow modes of one sub-network by degenerate perturbation theory.

    Parameters
    ----------
    M0, M1, M2 : ndarray
        The terms of ``M(k) = M0 + k M1 + k^2 M2 + ...`` on one sub-network
        (:meth:`fixedpoints.linear.Transport.expansion`, restricted with
        ``np.ix_(sub, sub)``).
    dim : int
        ``dim ker M0``, equal to the algebraic multiplicity of its zero
        eigenvalue (the semisimple case; a Jordan block gives meaningless values).

    Returns
    -------
    c, D : ndarray
        Shape ``(dim,)``, in the order of the eigenvalues of ``L^H M1 R``:
        ``lambda_j(k) = -i c_j k - D_j k^2 + O(k^3)``. ``D_j`` is NaN where
        ``mu_j`` is closer than ``1e-6`` of the largest ``|mu|`` to another
        one (degenerate first order).

    Examples
    --------
    The 6-fold closed forms (:mod:`response.modes.closedforms`), ``c = 1/sqrt3``
    and ``D = 4 a^2 / (sqrt3 (a^4 - 1))``:

    >>> import numpy as np
    >>> import fixedpoints as fx
    >>> from fixedpoints.linear import transport
    >>> T = transport(fx.sixfold(2.0))
    >>> c, D = perturbative_modes(*T.expansion(), 2)
    >>> np.round(np.sort(c), 6).tolist(), np.round(D, 6).tolist()
    ([-0.57735, 0.57735], [0.61584, 0.61584])
    """
    R = _null(M0, dim)
    L = _null(M0.conj().T, dim)
    L = L @ np.linalg.inv(R.conj().T @ L)  # L^H R = I
    mu, Y = np.linalg.eig(L.conj().T @ M1 @ R)
    W = np.linalg.inv(Y).conj().T
    c = (1j * mu).real
    D = np.full(dim, np.nan)
    scale = np.max(np.abs(mu)) if dim else 0.0
    gaps = np.abs(mu[:, None] - mu[None, :])
    np.fill_diagonal(gaps, np.inf)
    P0 = R @ L.conj().T
    for j in range(dim):
        if not np.all(gaps[j] > _DEGENERATE * max(scale, _EPS)):
            continue
        right, left = R @ Y[:, j], L @ W[:, j]
        x = M1 @ right
        x = np.linalg.solve(M0 + P0, x) - P0 @ x  # M0^# M1 r
        D[j] = -(left.conj() @ M2 @ right - left.conj() @ M1 @ x).real
    return c, D
