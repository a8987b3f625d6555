"""The slow branches of one sub-network on a ``k`` ladder: eigen-solves near zero and tracking.

At every ``k`` of the ladder ``M(k)`` is decomposed, fully (dense) or for
the eigenpairs nearest 0 only (sparse shift-invert Arnoldi, 4N-fold models),
and the ``n0`` slow branches ``lambda(k) -> 0`` are followed from the
smallest ``k`` upward by eigenvalue proximity and eigenvector overlap
(:func:`track_branches`); :func:`choose_solver` picks the path per sub-network.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fixedpoints.linear import Transport

__all__ = [
    "SPARSE_MIN_SIZE",
    "Branches",
    "SeparationError",
    "choose_solver",
    "eig_nearest_zero",
    "subnetwork_matrix",
    "track_branches",
]

_EPS = np.finfo(float).eps

#: ``solver="auto"`` uses the sparse shift-invert path on sub-networks of at least this
#: order: below about 80 the dense decomposition is faster, from about 100 the sparse
#: path (dense/sparse 0.46 at order 44, 0.9 at 72-76, 1.1-1.8 at 104-108, 2.9 at 144;
#: ``python benchmarks/directions.py --crossover``).
SPARSE_MIN_SIZE = 100

#: Eigenvalues beyond the slow ones that the sparse path computes at each ``k``: the
#: nearest fast ones give ``fast_min`` and room for the branch assignment.
_SPARSE_EXTRA = 6

#: Further eigenpairs computed and dropped: the outermost Ritz pairs of the subspace
#: converge slowest, so they only guard the ``nev`` that are used.
_SPARSE_GUARD = 4

#: Largest relative residual ``||M v - lambda v|| / ||M||_1`` accepted from the sparse
#: solver for the slow pairs and the nearest fast one (which sets ``fast_min``).
_SPARSE_RESIDUAL = 1e-9

#: Largest residual relative to ``|lambda|`` accepted for the further fast pairs, which
#: only serve as candidates of the branch assignment.
_SPARSE_EXTRA_RESIDUAL = 1e-4

#: At the smallest ``k`` the largest slow modulus must be below this fraction of the
#: smallest fast one.
_SEPARATION = 0.5


class SeparationError(ValueError):
    """At the smallest ``k`` the slow eigenvalues are not separated from the fast ones.

    Raised by :func:`track_branches`. A window cut too short at either end
    can turn a zero mode of ``M(0)`` into a fast mode of tiny modulus (the
    8-fold ``j = 3`` member at ``p = 1.5``: on ``m = -25..5`` two zero modes
    per sub-network and a fast eigenvalue of modulus ``3.6e-7``, on
    ``m = -25..6`` three zero modes and a gap of ``4.3e-3``), and
    ``window="converge"`` then extends the window
    (:mod:`response.modes.policy`).
    """


def subnetwork_matrix(T: Transport, k: float, sub: np.ndarray) -> np.ndarray:
    """``M(k)`` restricted to the sub-network ``sub`` (dense)."""
    return T.matrix(k)[np.ix_(sub, sub)]


def choose_solver(T: Transport, sub: np.ndarray, solver: str) -> str:
    """``"dense"`` or ``"sparse"`` for one sub-network (``"auto"``: sparse from
    :data:`SPARSE_MIN_SIZE` on, where the model has no horizontal chains)."""
    if solver == "auto":
        return "sparse" if not T.horizontal.size and sub.size >= SPARSE_MIN_SIZE else "dense"
    if solver == "sparse" and T.horizontal.size:
        raise ValueError("solver='sparse' needs a model without horizontal chains (4N-fold)")
    return solver


@dataclass(frozen=True)
class Branches:
    """Tracked slow branches of one sub-network on the ladder.

    Attributes
    ----------
    lam : ndarray, complex
        Shape ``(n_k, n0)``: every slow branch along the ladder.
    fast_min : ndarray
        Shape ``(n_k,)``: the smallest fast modulus at each ``k`` (inf if none).
    n_fast_decaying : int
        Fast modes with ``Re lambda < 0``.
    decompositions : tuple of (ndarray, ndarray, ndarray)
        Per ``k``: the eigenvalues computed (all: dense, those nearest 0:
        sparse), their unit eigenvectors, the positions of the slow branches
        among them.
    solver : {"dense", "sparse"}
        How the ladder was decomposed.
    """

    lam: np.ndarray  # (n_k, n0)
    fast_min: np.ndarray  # (n_k,) smallest fast modulus (inf if none)
    n_fast_decaying: int
    decompositions: tuple[tuple[np.ndarray, np.ndarray, np.ndarray], ...]
    solver: str

    def mirrored(self, perm: np.ndarray) -> Branches:
        """The branches of the mirror image of this sub-network.

        With ``M_b[i, j] = conj(M_a[perm[i], perm[j]])`` at every real ``k``
        (:class:`fixedpoints.linear.MirrorInfo`), ``M_a v = lambda v`` gives
        ``M_b conj(v[perm]) = conj(lambda) conj(v[perm])``: every eigenvalue
        is conjugated, every eigenvector conjugated and permuted, the moduli
        (``fast_min``), the signs of ``Re lambda`` (``n_fast_decaying``) and
        the branch assignment are the same.
        """
        return Branches(
            lam=np.conj(self.lam),
            fast_min=self.fast_min.copy(),
            n_fast_decaying=self.n_fast_decaying,
            decompositions=tuple(
                (np.conj(w), np.conj(V[perm]), slow) for w, V, slow in self.decompositions
            ),
            solver=self.solver,
        )


def eig_nearest_zero(
    T: Transport, k: float, sub: np.ndarray, nev: int, n0: int
) -> tuple[np.ndarray, np.ndarray] | None:
    """The ``nev`` eigenpairs of ``M(k)`` on ``sub`` nearest 0 (shift-invert Arnoldi).

    ``scipy.sparse.linalg.eigs`` with ``sigma = 0`` iterates with ``M(k)^-1``
    (one sparse LU of ``M(k)``, nonsingular for ``k != 0``), whose largest
    eigenvalues ``1/lambda`` are the slow ones. Its Ritz vectors are refined
    by two steps of subspace inverse iteration with the same LU followed by
    a Rayleigh-Ritz projection on ``M(k)`` itself (ARPACK's tolerance is
    relative to ``1/lambda``, which leaves residuals of ``1e-9 ||M||`` at
    ``k = 1e-6``; after the refinement they are about ``1e-11``). The ``n0``
    slow pairs and the nearest fast one are checked by their residual
    ``||M v - lambda v|| <= 1e-9 ||M||_1``; the further fast pairs, outermost
    in the subspace and so slowest to converge, serve only as candidates of
    the branch assignment and are checked by ``||M v - lambda v|| <= 1e-4
    |lambda|`` (the 40-fold ``j = 1`` member at ``K = 0.5`` and ``k = 5e-11``
    leaves ``3e-9 ||M||_1``, ``4e-6 |lambda|``, on the outermost one and
    ``1e-16 ||M||_1`` on the slow ones). None when a check fails (near a
    Jordan block ``M(k)^-1`` is too large for the LU solves to resolve the
    subspace: the 8-fold isotropic point at ``k = 1e-6`` gives ``1e-6``) or
    ARPACK does not converge (the 12-fold ``j = 2`` member at ``p = 30`` on
    its ``tol = 1e-13`` window ``m = -58..3`` extended by 10 or 11 weak
    levels: 8 of 14 Ritz vectors after 3781 iterations, which raised), and
    the caller decomposes that ``M(k)`` densely.
    """
    M = T.sparse_matrix(k, sub)
    from scipy.sparse.linalg import ArpackNoConvergence, LinearOperator, eigs, splu

    lu = splu(M)
    op = LinearOperator(M.shape, matvec=lu.solve, dtype=complex)
    v0 = np.ones(sub.size, dtype=complex)
    guard = min(nev + _SPARSE_GUARD, sub.size - 2)
    try:
        _, V = eigs(M, k=guard, sigma=0.0, which="LM", v0=v0, tol=0.0, OPinv=op)
    except ArpackNoConvergence:
        return None
    for _ in range(2):
        Q = np.linalg.qr(lu.solve(V))[0]
        w, Y = np.linalg.eig(Q.conj().T @ (M @ Q))
        V = Q @ Y
    keep = np.argsort(np.abs(w))[:nev]
    w, V = w[keep], V[:, keep]
    V = V / np.linalg.norm(V, axis=0)
    norm = float(abs(M).sum(axis=0).max())
    res = np.linalg.norm(M @ V - V * w, axis=0)
    first = min(n0 + 1, nev)
    if not (
        np.all(res[:first] <= _SPARSE_RESIDUAL * norm)
        and np.all(res[first:] <= _SPARSE_EXTRA_RESIDUAL * np.abs(w[first:]))
    ):
        return None
    return w, V


def track_branches(
    T: Transport, sub: np.ndarray, ks: np.ndarray, n0: int, solver: str, w_A0: np.ndarray
) -> Branches:
    """Eigen-decompose on the ladder and follow the ``n0`` slow branches from the smallest ``k``.

    ``solver="dense"`` decomposes ``M(k)`` fully at every ``k``;
    ``solver="sparse"`` computes only the ``n0 + 6`` eigenpairs nearest 0
    (:func:`eig_nearest_zero`; a dense decomposition at any ``k`` where
    their residuals are too large), and counts the decaying fast modes from
    ``w_A0``, every eigenvalue of the real ``M(0)`` on ``sub`` (the fast
    spectrum moves by ``O(k_min)`` between ``k = 0`` and ``k_min``).

    At the smallest ``k`` the slow branches are the ``n0`` eigenvalues of
    smallest modulus; at each larger ``k`` every branch is matched (Hungarian
    assignment) to the eigenvalue minimising
    ``|lambda - r lambda_prev| / (r |lambda_prev|) + 1 - |v_prev^H v|``,
    ``r = k / k_prev``.

    Raises
    ------
    SeparationError
        A ``ValueError``: if at the smallest ``k`` the slow eigenvalues are not
        separated from the fast ones (``max |slow| >= 0.5 min |fast|``).
    """
    from scipy.optimize import linear_sum_assignment

    nk, n = ks.size, sub.size
    lam = np.empty((nk, n0), dtype=complex)
    fast_min = np.full(nk, np.inf)
    n_fast_decaying = 0
    decompositions: list = [None] * nk
    sparse = solver == "sparse"
    nev = min(n0 + _SPARSE_EXTRA, n - 2)
    for i in range(nk - 1, -1, -1):
        pairs = eig_nearest_zero(T, float(ks[i]), sub, nev, n0) if sparse else None
        if pairs is not None:
            w, V = pairs
        else:
            w, V = np.linalg.eig(subnetwork_matrix(T, ks[i], sub))
            V = V / np.linalg.norm(V, axis=0)
        if i == nk - 1:
            order = np.argsort(np.abs(w))
            slow, fast = order[:n0], order[n0:]
            if fast.size and np.max(np.abs(w[slow]), initial=0) >= _SEPARATION * np.min(
                np.abs(w[fast])
            ):
                raise SeparationError(
                    f"at k = {ks[i]:.3g} the {n0} slow eigenvalues are not separated from the "
                    "fast ones; lower k_min"
                )
            if sparse:
                fast_all = np.argsort(np.abs(w_A0))[n0:]
                n_fast_decaying = int(np.sum(w_A0[fast_all].real < 0))
            else:
                n_fast_decaying = int(np.sum(w[fast].real < 0))
        else:
            r = ks[i] / ks[i + 1]
            pred = r * lam[i + 1]
            dist = np.abs(w[None, :] - pred[:, None]) / (np.abs(pred)[:, None] + _EPS)
            _, V_prev, slow_prev = decompositions[i + 1]
            overlap = np.abs(V_prev[:, slow_prev].conj().T @ V)
            _, slow = linear_sum_assignment(dist + 1.0 - overlap)
            fast = np.setdiff1d(np.arange(w.size), slow)
        lam[i] = w[slow]
        decompositions[i] = (w, V, slow)
        if fast.size:
            fast_min[i] = np.min(np.abs(w[fast]))
    return Branches(lam, fast_min, n_fast_decaying, tuple(decompositions), solver)
