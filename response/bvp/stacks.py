"""Stacked linear algebra for the wavenumber solver: one call for a whole (nc, n, n) stack.

Eigen-decompositions (:func:`eig_stack`, through a real form where the mirror
gives one), solves and condition numbers (:class:`Factors`), norm estimates
(:func:`norm2_estimate`, :func:`cond_2`, :func:`sq_norms`) of every matrix of a
stack at once, so that a chunk of wavenumbers costs one LAPACK call per step
instead of one per wavenumber (:mod:`response.bvp.wavenumbers`).
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import lapack

__all__ = ["Factors", "cond_2", "eig_stack", "norm2_estimate", "sq_norms"]


def norm2_estimate(M: np.ndarray, iterations: int = 3) -> np.ndarray:
    """Lower bound of ``||M||_2`` per matrix of the stack by power iteration on ``M^H M``."""
    nc, n, _ = M.shape
    x = np.ones((nc, n, 1), dtype=complex) / np.sqrt(n)
    # Start from the largest column, a good first guess for non-normal ladders.
    cols = np.linalg.norm(M, axis=1)
    x[np.arange(nc), np.argmax(cols, axis=1), 0] += 1.0
    x /= np.linalg.norm(x, axis=1, keepdims=True)
    est = np.zeros(nc)
    if iterations == 0:
        return cols.max(axis=1)
    MH = np.conj(np.swapaxes(M, 1, 2))
    for _ in range(iterations):
        y = M @ x
        est = np.linalg.norm(y[..., 0], axis=1)
        x = MH @ y
        nx = np.linalg.norm(x[..., 0], axis=1)
        x /= np.where(nx > 0, nx, 1.0)[:, None, None]
    return np.maximum(est, cols.max(axis=1))


def cond_2(A: np.ndarray) -> np.ndarray:
    s = np.linalg.svd(A, compute_uv=False)
    with np.errstate(divide="ignore"):
        return np.where(s[:, -1] > 0, s[:, 0] / s[:, -1], np.inf)


#: From this size on, stacks are LU-factorised matrix by matrix (LAPACK getrf/gecon,
#: a third of an inverse); smaller ones are inverted as a stack (no per-call overhead).
_LU_MIN = 24


class Factors:
    """Solves with each matrix of a stack, and which ones have ``cond_2 > limit``.

    The 1- and infinity-norm conditions (exact from the inverse below
    ``_LU_MIN``, else LAPACK's estimates from the LU factors) bound
    ``cond_2 <= sqrt(cond_1 cond_inf)``; only matrices where that bound exceeds
    ``limit`` get the exact 2-norm condition (an SVD). ``inv_norm1`` is
    ``||A^-1||_1`` (exact or estimated).
    """

    def __init__(self, A: np.ndarray, limit: float) -> None:
        nc, n = A.shape[0], A.shape[-1]
        self.n = n
        absA = np.abs(A)
        norm1, norminf = absA.sum(axis=1).max(axis=1), absA.sum(axis=2).max(axis=1)
        self.inv = None
        self.lu: list = []
        inv_norm1, inv_norminf = np.full(nc, np.inf), np.full(nc, np.inf)
        finite = np.all(np.isfinite(A), axis=(1, 2))
        with np.errstate(all="ignore"):
            if n < _LU_MIN:
                self.inv = np.full_like(A, np.nan)
                try:
                    self.inv[finite] = np.linalg.inv(A[finite])
                except np.linalg.LinAlgError:
                    for i in np.flatnonzero(finite):
                        try:
                            self.inv[i] = np.linalg.inv(A[i])
                        except np.linalg.LinAlgError:
                            pass
                absinv = np.abs(self.inv)
                inv_norm1, inv_norminf = (
                    absinv.sum(axis=1).max(axis=1),
                    absinv.sum(axis=2).max(axis=1),
                )
            else:
                getrf, gecon = (
                    (lapack.zgetrf, lapack.zgecon)
                    if np.iscomplexobj(A)
                    else (lapack.dgetrf, lapack.dgecon)
                )
                for i in range(nc):
                    if not finite[i]:
                        self.lu.append(None)
                        continue
                    lu, piv, info = getrf(A[i])
                    if info != 0:
                        self.lu.append(None)
                        continue
                    self.lu.append((lu, piv))
                    r1, _ = gecon(lu, norm1[i], norm="1")
                    ri, _ = gecon(lu, norminf[i], norm="I")
                    if r1 > 0 and ri > 0:
                        inv_norm1[i] = 1.0 / (r1 * norm1[i])
                        inv_norminf[i] = 1.0 / (ri * norminf[i])
        # ||B||_2 <= sqrt(||B||_1 ||B||_inf) for A and A^-1.
        c2_bound = np.sqrt(norm1 * inv_norm1 * norminf * inv_norminf)
        c2_bound = np.where(np.isfinite(c2_bound), c2_bound, np.inf)
        bad = c2_bound > limit
        if np.any(bad):
            idx = np.flatnonzero(bad & finite)
            c2 = cond_2(A[idx]) if idx.size else np.zeros(0)
            bad[idx] = ~(c2 <= limit)
        self.bad = bad
        self.inv_norm1 = np.where(np.isfinite(inv_norm1), inv_norm1, np.inf)
        self._inv_norm2 = None

    @property
    def inv_norm2(self) -> np.ndarray:
        """``||A^-1||_2`` per matrix (LU path), estimated on first use."""
        if self._inv_norm2 is None:
            self._inv_norm2 = self._power_inv_norm2()
        return self._inv_norm2

    def _power_inv_norm2(self, iterations: int = 6) -> np.ndarray:
        """``||A^-1||_2`` per matrix by power iteration on ``A^-H A^-1`` (from below)."""
        getrs = lapack.zgetrs
        out = np.full(len(self.lu), np.inf)
        for i, f in enumerate(self.lu):
            if f is None:
                continue
            x = np.ones((self.n, 1), dtype=complex) / np.sqrt(self.n)
            est = 0.0
            for _ in range(iterations):
                y, _ = getrs(f[0], f[1], x)
                est = float(np.sqrt(np.vdot(y, y).real))
                x, _ = getrs(f[0], f[1], y, trans=2)
                nx = float(np.sqrt(np.vdot(x, x).real))
                if not nx > 0:
                    break
                x /= nx
            out[i] = est
        return out

    def solve(self, G: np.ndarray) -> np.ndarray:
        """``A_i^-1 G_i`` for a (nc, n) right-hand side (NaN where singular)."""
        if self.inv is not None:
            return (self.inv @ G[:, :, None])[..., 0]
        out = np.full(G.shape, np.nan, dtype=complex)
        getrs = lapack.zgetrs
        for i, f in enumerate(self.lu):
            if f is not None:
                x, _ = getrs(f[0], f[1], G[i].astype(complex))
                out[i] = x
        return out

    def mirrored(self, perm: np.ndarray) -> Factors:
        """Factors of ``Pi conj(A)`` (rows permuted by ``perm``), for the residual bound only."""
        out = object.__new__(Factors)
        out.n, out.bad, out.inv_norm1, out.lu = self.n, self.bad, self.inv_norm1, []
        out._inv_norm2 = None if self.inv is not None else self.inv_norm2
        out.inv = None if self.inv is None else np.conj(self.inv[:, :, perm])
        return out

    def right_inverse_product(self, R: np.ndarray) -> np.ndarray | None:
        """``R_i A_i^-1`` where the inverse is at hand (small matrices), else None."""
        return None if self.inv is None else R @ self.inv


def eig_stack(M: np.ndarray, real_basis: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """Eigen-decomposition of a stack; through the real form ``U^H M U`` when given ``U``."""
    if real_basis is None:
        return np.linalg.eig(M)
    U = real_basis
    R = (U.conj().T[None] @ M @ U[None]).real
    lam, W = np.linalg.eig(R)
    return lam.astype(complex), U[None] @ W


def sq_norms(a: np.ndarray) -> np.ndarray:
    """Squared Frobenius norms of a complex (nc, r, c) stack over its last two axes."""
    v = a.reshape(a.shape[0], -1)
    return np.einsum("ij,ij->i", v.real, v.real) + np.einsum("ij,ij->i", v.imag, v.imag)
