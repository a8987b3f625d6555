"""The wavenumber stage: per-wavenumber slab solves and the stress amplitudes ``sigma_hat(k, z)``.

For each wavenumber ``k`` the problem ``du/dz = M(k) u``, ``u_down(0) = g
phi_hat(k)``, ``u_up(d) = g_bottom phi_hat(k)`` is solved one independent
sub-network at a time, and the stress amplitudes
``sigma_hat_ab(k, z) = sum_{n,m} f_m n_a n_b u[n,m](k, z)`` are formed (6-fold
horizontal chains rebuilt first; docs/numerics.rst, "The slab solver"). The
operator is anything with the members of :class:`SlabOperator`: its stacks of
``M(k)``, its effective stress weights, its sub-networks
(:class:`fixedpoints.linear.Block`) and its mirror map. A fixed point's
:class:`fixedpoints.linear.Transport` is one, the elastic slab's
:class:`response.kernels.elastic.ElasticOperator` another. ``depth = np.inf`` is a
half-plane: bounded solutions, the top rows matched on the decaying modes.

The same mode-matching solution as :func:`response.bvp.slab.solve_slab` is
computed for a whole stack of ``k`` at once, because for the small matrices of
these models a loop over ``k`` is dominated by Python and per-call LAPACK
overhead, and for the large ones repeats work that symmetry makes unnecessary:

1. ``M_b(k)`` for every sub-network ``b`` and every ``k`` of a chunk, with the
   effective stress weights ``w_eff(k)`` (:meth:`Transport.matrices`,
   :meth:`Transport.weights`).
2. One stacked :func:`numpy.linalg.eig` per chunk. Mirror symmetry is used
   only where it holds (checked entry by entry on ``J``, ``cos``, ``sin``,
   :attr:`Transport.mirror`):

   * a sub-network that the mirror maps onto another one (the 4N-fold parity
     sub-networks of a symmetric fixed point) reuses that one's
     decomposition, ``M_B(k) = Pi conj(M_A(k)) Pi^T`` gives
     ``lambda_B = conj(lambda_A)``, ``V_B = Pi conj(V_A)``;
   * a sub-network that the mirror maps onto itself (the 6-fold symmetric
     point) is similar to a real matrix, ``U^H M(k) U`` with ``U`` built from
     the mirror pairs, and gets a real eigen-decomposition.

3. Per ``k`` the eigenvector-matrix condition is estimated from the stacked
   inverse (1-norm, then the exact 2-norm where the estimate is not
   conclusive); ``k`` with ``cond(V) > max_basis_condition`` (e.g. the Jordan
   blocks at ``k = 0``) and ``k`` whose matching system is ill-conditioned are
   handed to :func:`response.bvp.slab.solve_slab` per sub-network (Schur/expm
   path, pseudo-inverse, its own warnings).
4. The DISORT-scaled matching system is solved by a stacked inverse, the
   stress amplitudes, ``u``, and the boundary and modal ODE residuals (the same
   definitions as ``solve_slab``; the ODE residual is normalised by a
   power-iteration estimate of ``||M(k)||_2``) are formed by stacked products.

The straightforward loop over ``k`` (one :func:`response.bvp.slab.solve_slab`
call per ``k`` and sub-network) is the test oracle of this module
(``tests/oracle.py``).
"""

from __future__ import annotations

import warnings
from concurrent.futures import ThreadPoolExecutor
from contextlib import nullcontext
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from scipy.linalg import lapack
from threadpoolctl import threadpool_limits
from tqdm.auto import tqdm

from fixedpoints.linear import Block, MirrorInfo
from fixedpoints.reprs import ShortRepr
from fixedpoints.validate import boolean, choice, depths, integer, positive, real_array
from response.util.workers import n_workers

from .loads import FOOTPRINT_CUT, Load
from .slab import SlabWarning, solve_slab

__all__ = ["SlabOperator", "WavenumberSolution", "solve_wavenumbers"]

_EPS = np.finfo(float).eps
_TINY = np.finfo(float).tiny

#: Target size (complex entries) of one stacked (chunk, n, n) array.
_CHUNK_ENTRIES = 1 << 20


class SlabOperator(Protocol):
    """What :func:`solve_wavenumbers` needs of an operator ``du/dz = M(k) u``.

    :class:`fixedpoints.linear.Transport` (force chains) and
    :class:`response.kernels.elastic.ElasticOperator` (plane elasticity) provide it.

    Attributes
    ----------
    blocks : tuple of fixedpoints.linear.Block
        Independent sub-networks: positions ``pos`` into ``u``, the local rows
        ``top`` prescribed at ``z = 0`` (values ``load.g[g_index]``) and
        ``bottom`` prescribed at ``z = d`` (values ``g_bottom[up_index]``;
        unused for ``depth = inf``).
    mirror : fixedpoints.linear.MirrorInfo
        How the mirror maps the sub-networks (``MirrorInfo.none`` for none).
    up : ndarray of int
        The bottom-prescribed components (``g_bottom`` is ordered as these).
    """

    @property
    def blocks(self) -> tuple[Block, ...]: ...

    @property
    def mirror(self) -> MirrorInfo: ...

    @property
    def up(self) -> np.ndarray: ...

    def hh_solve(self, k) -> np.ndarray | None:
        """Algebraic rows eliminated at every ``k`` (passed back as ``X``), or None."""
        ...

    def matrices(self, k, pos: np.ndarray | None = None, X: np.ndarray | None = None) -> np.ndarray:
        """``M(k)[pos][:, pos]`` for every ``k`` (scalar or 1-D), shape (nk, n, n), complex."""
        ...

    def weights(self, k, X: np.ndarray | None = None) -> np.ndarray:
        """Output weights ``w(k)``, shape (nk, r, n), ``r >= 3``: ``w(k) u`` is
        ``(sigma_zz, sigma_xz, sigma_xx)`` followed by any further linear
        functionals of ``u`` (returned in :attr:`WavenumberSolution.extra`)."""
        ...


@dataclass(frozen=True, repr=False)
class WavenumberSolution(ShortRepr):
    """Stress amplitudes ``sigma_hat_ab(k, z)`` and per-``k`` residuals.

    Attributes
    ----------
    k : ndarray, shape (nk,)
        Wavenumbers (units of ``1/lambda``).
    sigma_zz, sigma_xz, sigma_xx : ndarray, shape (nk, nz), complex
        Stress amplitudes per unit footprint.
    residual_bc, residual_ode : ndarray, shape (nk,)
        Largest slab residuals over the sub-networks at each ``k``. Where the
        eigen-decomposition path was used, ``residual_ode`` is the
        backward-error bound ``||(M V - V Lambda) V^-1||_F / ||M||_2`` of the
        modal solution (an upper bound of :func:`response.bvp.slab.solve_slab`'s
        modal residual; where it exceeds ``rtol`` the exact modal residual is
        reported).
    methods : ndarray of str, shape (nk,)
        ``"eig"``, ``"schur"`` (see :func:`response.bvp.slab.solve_slab`) or
        ``"skipped"`` where the footprint is negligible.
    stats : dict
        Work done: ``n_k`` (wavenumbers solved), ``n_eig`` and ``eig`` (number of
        eigen-decompositions by size and kind), ``fallback`` (wavenumbers
        solved by :func:`response.bvp.slab.solve_slab`), ``workers``,
        ``mirror_reused``, ``real_form``.
    extra : ndarray, shape (r - 3, nk, nz), complex, or None
        The operator's output rows after the three stresses (e.g. the elastic
        displacements); None when its weights have three rows.
    """

    k: np.ndarray
    sigma_zz: np.ndarray
    sigma_xz: np.ndarray
    sigma_xx: np.ndarray
    residual_bc: np.ndarray
    residual_ode: np.ndarray
    methods: np.ndarray
    stats: dict = field(default_factory=dict, compare=False)
    extra: np.ndarray | None = None


def _norm2_estimate(M: np.ndarray, iterations: int = 3) -> np.ndarray:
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


def _cond_2(A: np.ndarray) -> np.ndarray:
    s = np.linalg.svd(A, compute_uv=False)
    with np.errstate(divide="ignore"):
        return np.where(s[:, -1] > 0, s[:, 0] / s[:, -1], np.inf)


#: From this size on, stacks are LU-factorised matrix by matrix (LAPACK getrf/gecon,
#: a third of an inverse); smaller ones are inverted as a stack (no per-call overhead).
_LU_MIN = 24


class _Factors:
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
            c2 = _cond_2(A[idx]) if idx.size else np.zeros(0)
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

    def mirrored(self, perm: np.ndarray) -> _Factors:
        """Factors of ``Pi conj(A)`` (rows permuted by ``perm``), for the residual bound only."""
        out = object.__new__(_Factors)
        out.n, out.bad, out.inv_norm1, out.lu = self.n, self.bad, self.inv_norm1, []
        out._inv_norm2 = None if self.inv is not None else self.inv_norm2
        out.inv = None if self.inv is None else np.conj(self.inv[:, :, perm])
        return out

    def right_inverse_product(self, R: np.ndarray) -> np.ndarray | None:
        """``R_i A_i^-1`` where the inverse is at hand (small matrices), else None."""
        return None if self.inv is None else R @ self.inv


def _eig_stack(M: np.ndarray, real_basis: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """Eigen-decomposition of a stack; through the real form ``U^H M U`` when given ``U``."""
    if real_basis is None:
        return np.linalg.eig(M)
    U = real_basis
    R = (U.conj().T[None] @ M @ U[None]).real
    lam, W = np.linalg.eig(R)
    return lam.astype(complex), U[None] @ W


def _uniform_blocks(z: np.ndarray) -> tuple[float, int, int] | None:
    """``(dz, B, m)`` when ``z`` is a uniform grid worth factorising.

    Then ``z_{B m' + r} = z_0 + (B m' + r) dz`` for ``m' < m``, ``r < B``.
    """
    nz = z.size
    if nz < 16:
        return None
    dz = (z[-1] - z[0]) / (nz - 1)
    if not (dz > 0 and np.allclose(np.diff(z), dz, rtol=1e-12, atol=0.0)):
        return None
    B = int(np.ceil(np.sqrt(nz)))
    return dz, B, -(-nz // B)


def _depth_sum(beta: np.ndarray, lam: np.ndarray, anchor: np.ndarray, z: np.ndarray) -> np.ndarray:
    """``out[:, i, t] = sum_j beta[:, i, j] exp(lambda_j (z_t - a_j))``, shape (nc, r, nz)."""
    out = np.empty((beta.shape[1], beta.shape[0], z.size), dtype=complex)
    _depth_sum_into(out, slice(None), beta, lam, anchor, z, accumulate=False)
    return np.moveaxis(out, 0, 1)


def _depth_sum_into(
    out: np.ndarray,
    rows,
    beta: np.ndarray,
    lam: np.ndarray,
    anchor: np.ndarray,
    z: np.ndarray,
    accumulate: bool,
) -> None:
    """``out[i, rows, :] (+)= sum_j beta[:, i, j] exp(lambda_j (z - a_j))`` for each ``i``.

    Written component by component into the (r, nk, nz) result, so that no
    (nc, r, nz) temporary is copied around. On a uniform grid of depths the
    exponentials factor as ``exp(lambda (z_0 + B m dz - a)) exp(lambda r dz)``:
    ``B + m ~ 2 sqrt(nz)`` exponentials per mode instead of ``nz``, and the sum
    over modes is one stacked product ``(beta * base) @ mult``. Growing modes
    take each block's last depth as reference, so both factors have modulus
    <= 1 (no overflow); both are evaluated directly (a few ulps), and only
    contributions below ~1e-300 of the anchored scale, which underflow in
    either form, can differ.
    """
    nc, r, n = beta.shape
    nz = z.size
    blocks = _uniform_blocks(z)
    with np.errstate(under="ignore", over="ignore", invalid="ignore"):
        if blocks is None:
            E = np.exp(lam[:, :, None] * (z[None, None, :] - anchor[:, :, None]))

            def parts(i):
                return (beta[:, i : i + 1, :] @ E)[:, 0]

        else:
            dz, B, m = blocks
            shift = np.where(lam.real > 0, (B - 1) * dz, 0.0)
            zb = z[0] + B * dz * np.arange(m)
            base = np.exp(lam[:, None, :] * (zb[None, :, None] + (shift - anchor)[:, None, :]))
            mult = np.exp(lam[:, :, None] * (dz * np.arange(B)[None, None, :] - shift[:, :, None]))

            def parts(i):
                return ((beta[:, i, None, :] * base) @ mult).reshape(nc, m * B)[:, :nz]

        for i in range(r):
            if accumulate:
                out[i, rows] += parts(i)
            else:
                out[i, rows] = parts(i)


def _modal_solution(
    M: np.ndarray,
    lam: np.ndarray,
    V: np.ndarray,
    Vf: _Factors,
    depth: float,
    z: np.ndarray,
    spec: Block,
    G: np.ndarray,
    Wv: np.ndarray,
    max_condition: float,
    residuals: str,
    r_sq: np.ndarray | None = None,
    rtol: float = 1e-8,
) -> tuple:
    """Eig-path mode matching for a stack: stress, boundary and ODE residuals, bad-matching mask.

    ``u(z) = sum_j V_j c_j exp(lambda_j (z - a_j))`` with ``a_j = d`` for
    ``Re lambda_j > 0`` and 0 otherwise (no exponential exceeds one), and
    ``[V_top E(0); V_bottom E(d)] c = G``; for ``d = inf`` the growing modes
    get ``c_j = 0`` and only the top rows are matched
    (:func:`_half_plane_coefficients`; ``G`` then holds the top values only).
    Returns the output amplitudes of the modes, ``beta = (w_eff V) c`` with
    shape (nc, r, n), so that ``sigma(z) = sum_j beta_j exp(lambda_j (z - a_j))``,
    and the anchors ``a``.

    ODE residual: ``u' - M u = R y(z)`` with ``R = M V - V Lambda``.
    ``residuals="exact"`` evaluates ``||R y||_F / (||M||_2 ||u||_F)`` over all
    depths as :func:`solve_slab` does; ``"bound"`` reports the z-independent
    upper bound ``||R V^-1||_F / ||M||_2`` of that quantity: ``R y = (R V^-1) u``,
    i.e. the computed ``u`` solves ``u' = (M - R V^-1) u`` exactly, so it is the
    relative backward error of the modal solution. For large matrices
    ``||R V^-1||_F <= ||R||_F ||V^-1||_2`` with a power-iteration estimate of
    ``||V^-1||_2`` (from the LU factors); ``r_sq`` may pass a bound of ``||R||_F^2`` per matrix (the
    mirror image of another sub-network's), which saves ``M V``. Where the
    bound exceeds ``rtol`` the exact modal residual is computed and reported.
    Returns ``beta, anchor, res_bc, res_ode, bad, ||R||_F^2``.
    """
    n = V.shape[-1]
    finite = np.isfinite(depth)
    # ||M||_2 is estimated from below (largest column norm refined by power
    # iteration), which can only make the reported residual larger.
    scale = _norm2_estimate(M)
    if finite:
        grow = lam.real > 0
        with np.errstate(under="ignore", over="ignore"):
            e = np.exp(np.where(grow, -lam, lam) * depth)
        Et = np.where(grow, e, 1.0)
        Eb = np.where(grow, 1.0, e)
        Mm = np.concatenate(
            [V[:, spec.top, :] * Et[:, None, :], V[:, spec.bottom, :] * Eb[:, None, :]], 1
        )
        Mf = _Factors(Mm, max_condition)
        bad = Mf.bad.copy()
        c = Mf.solve(G)
        anchor = np.where(grow, depth, 0.0)
    else:
        c, bad, anchor = _half_plane_coefficients(V, lam, scale, spec.top, G, z, max_condition)
    R = None
    if residuals == "exact" or r_sq is None or Vf.inv is not None:
        R = M @ V
        R -= V * lam[:, None, :]
        r_sq = _sq_norms(R)
    beta = (Wv @ V) * c[:, None, :]
    if residuals == "exact":
        out = _depth_sum(np.concatenate([V, R], axis=1) * c[:, None, :], lam, anchor, z)
        res_ode = np.sqrt(_sq_norms(out[:, n:])) / (scale * np.sqrt(_sq_norms(out[:, :n])) + _TINY)
    else:
        RVinv = None if R is None else Vf.right_inverse_product(R)
        if RVinv is not None:
            back = np.sqrt(_sq_norms(RVinv))
        else:
            # ||R V^-1||_F <= ||R||_F ||V^-1||_2 (power-iteration estimate of the latter).
            back = np.sqrt(r_sq) * Vf.inv_norm2
        res_ode = back / (scale + _TINY)
        # Where the bound is not conclusive, the exact modal residual decides.
        sub = np.flatnonzero(~(res_ode <= rtol))
        if sub.size:
            Rs = R[sub] if R is not None else M[sub] @ V[sub] - V[sub] * lam[sub, None, :]
            out = _depth_sum(
                np.concatenate([V[sub], Rs], axis=1) * c[sub, None, :], lam[sub], anchor[sub], z
            )
            res_ode[sub] = np.sqrt(_sq_norms(out[:, n:])) / (
                scale[sub] * np.sqrt(_sq_norms(out[:, :n])) + _TINY
            )
    # Boundary residual, as in solve_slab (identity boundary rows).
    p = spec.top.size
    if finite:
        ends = V @ np.stack([c * Et, c * Eb], axis=2)
        u0, ud = ends[:, :, 0], ends[:, :, 1]
        q = spec.bottom.size
        r_bc = np.sqrt(
            _sq_norms((u0[:, spec.top] - G[:, :p])[:, :, None])
            + _sq_norms((ud[:, spec.bottom] - G[:, p:])[:, :, None])
        )
        norm_bc = np.sqrt(p * _sq_norms(u0[:, :, None])) + np.sqrt(q * _sq_norms(ud[:, :, None]))
    else:
        # Only the top rows; the kept modes are anchored at z = 0, where E = 1.
        u0 = (V @ c[:, :, None])[:, :, 0]
        r_bc = np.sqrt(_sq_norms((u0[:, spec.top] - G)[:, :, None]))
        norm_bc = np.sqrt(p * _sq_norms(u0[:, :, None]))
    res_bc = r_bc / (norm_bc + np.sqrt(_sq_norms(G[:, :, None])) + _TINY)
    bad |= ~np.isfinite(res_ode) | ~np.isfinite(res_bc) | ~np.all(np.isfinite(beta), axis=(1, 2))
    return beta, anchor, res_bc, res_ode, bad, r_sq


def _deepest_evaluated(z: np.ndarray) -> float:
    """The largest depth at which :func:`_depth_sum_into` evaluates exponentials.

    ``max z``, or on a factorised uniform grid the last depth of the last
    (padded) block, ``z_0 + (B m - 1) dz``.
    """
    blocks = _uniform_blocks(z)
    if blocks is None:
        return float(z.max()) if z.size else 0.0
    dz, B, m = blocks
    return float(z[0] + (B * m - 1) * dz)


def _half_plane_coefficients(
    V: np.ndarray,
    lam: np.ndarray,
    scale: np.ndarray,
    top: np.ndarray,
    G: np.ndarray,
    z: np.ndarray,
    max_condition: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mode matching of a half-plane (``d = inf``, no bottom rows) for a stack.

    A bounded ``u`` has no growing modes: as in :func:`response.bvp.slab.solve_slab`,
    modes with ``Re lambda_j <= sqrt(eps) ||M||_2`` are kept (anchored at
    ``z = 0``) and the others get ``c_j = 0``. The top rows on the kept modes,

        V[top, kept] c_kept = G,

    are the matching system: square where ``p = len(top)`` modes are kept;
    elsewhere the wavenumber is marked bad (sent to ``solve_slab``, which
    checks the count itself). The growing modes are anchored at the deepest
    depth the depth sums evaluate (:func:`_deepest_evaluated`), so their
    exponentials stay ``<= 1`` and meet their zero coefficients as ``0 * e``,
    never ``0 * inf``.

    Returns
    -------
    c : ndarray, shape (nc, n)
        Mode coefficients (zero on the growing modes).
    bad : ndarray of bool, shape (nc,)
        Wrong count of kept modes or ``cond_2 > max_condition``.
    anchor : ndarray, shape (nc, n)
        ``a_j`` of ``exp(lambda_j (z - a_j))``.
    """
    nc, n = lam.shape
    p = top.size
    grow = lam.real > np.sqrt(_EPS) * scale[:, None]
    bad = grow.sum(axis=1) != n - p
    # The first p kept modes (all of them where the count is right).
    kept = np.argsort(grow, axis=1, kind="stable")[:, :p]
    Mf = _Factors(np.take_along_axis(V[:, top, :], kept[:, None, :], axis=2), max_condition)
    bad |= Mf.bad
    c = np.zeros((nc, n), dtype=complex)
    np.put_along_axis(c, kept, Mf.solve(G), axis=1)
    c[grow] = 0.0
    anchor = np.where(grow, _deepest_evaluated(z), 0.0)
    return c, bad, anchor


def _sq_norms(a: np.ndarray) -> np.ndarray:
    """Squared Frobenius norms of a complex (nc, r, c) stack over its last two axes."""
    v = a.reshape(a.shape[0], -1)
    return np.einsum("ij,ij->i", v.real, v.real) + np.einsum("ij,ij->i", v.imag, v.imag)


def solve_wavenumbers(
    T: SlabOperator,
    load: Load,
    k: np.ndarray,
    z: np.ndarray,
    depth: float,
    *,
    g_bottom: np.ndarray | None = None,
    rtol: float = 1e-8,
    max_basis_condition: float | None = None,
    max_condition: float = 1e10,
    use_mirror: bool = True,
    residuals: str = "bound",
    chunk: int | None = None,
    workers: int | None = None,
    progress: bool = False,
) -> WavenumberSolution:
    """Solve the slab problem at each wavenumber and form the stress amplitudes.

    Chunks of wavenumbers are independent; they are solved by ``workers``
    threads (default: one per usable CPU, at most 8), with the BLAS held to one
    thread (``threadpoolctl``) however many workers: LAPACK releases the GIL, and for these
    small matrices one chunk per core is faster than multithreaded BLAS
    (measured: complex ``eig`` of 112 x 112, 28 ms on one thread, 16 ms per
    matrix with two worker threads on the 2-core machine; about 30 ms with
    OpenBLAS's own two threads).

    A half-plane, ``depth = np.inf``, has no bottom rows: the solution must
    stay bounded, so the growing modes (``Re lambda > sqrt(eps) ||M||_2``) get
    zero coefficients and the top rows alone determine the decaying ones,
    ``V[top, decaying] c = g phi_hat(k)``. A wavenumber where the number of
    decaying modes is not the number of top rows goes to
    :func:`response.bvp.slab.solve_slab` (which raises if it finds the same).

    Parameters
    ----------
    T : SlabOperator
        The operator: a fixed point's (:func:`fixedpoints.linear.transport`)
        or an elastic slab's (:class:`response.kernels.elastic.ElasticOperator`).
    load : Load
        Top load (its footprint multiplies every ``k``); only ``load.g`` and
        ``load.footprint`` are used.
    k : ndarray
        Wavenumbers.
    z : ndarray
        Depths in ``[0, depth]``.
    depth : float
        Slab thickness ``d > 0``, or ``np.inf`` for a half-plane.
    g_bottom : ndarray, optional
        Values of the upward chains at ``z = d`` (ordered as ``T.up``), with the
        same footprint; default zero (a rigid bottom plate). Must be None for
        ``depth = np.inf``.
    rtol : float
        Residual tolerance: a :class:`response.bvp.slab.SlabWarning` reports the
        wavenumbers whose boundary or ODE residual exceeds it.
    max_basis_condition : float, optional
        Sub-networks whose eigenvector matrix has a larger 2-norm condition
        take the Schur path of :func:`response.bvp.slab.solve_slab`. Default
        ``max(1e6, 1e-3 rtol / eps)``: the eig-path solution carries an error of
        about ``cond(V) eps``; this allows what ``rtol`` tolerates with a safety
        factor of 1e3 (at least ``solve_slab``'s own 1e6, which is what
        ``rtol = 1e-8`` gives), so a loose ``rtol`` does not send
        nearly-defective ladders (12-fold strong levels) to the slow Schur
        path at every ``k``.
    max_condition : float
        Largest condition of the matching system solved on the eig path.
    use_mirror : bool
        Use the mirror symmetry where it holds (it is checked on the
        operator, never assumed).
    residuals : {"bound", "exact"}
        ODE residual as the z-independent backward-error bound (default) or
        evaluated at every depth.
    chunk : int, optional
        Wavenumbers per stacked chunk (default: about 2^20 matrix entries).
    workers : int, optional
        Threads solving chunks in parallel.
    progress : bool
        Show a progress bar over the chunks.

    Returns
    -------
    WavenumberSolution
    """
    choice(residuals, "residuals", ("bound", "exact"))
    rtol = positive(rtol, "rtol")
    use_mirror = boolean(use_mirror, "use_mirror")
    progress = boolean(progress, "progress")
    if chunk is not None:
        chunk = integer(chunk, "chunk", lo=1)
    if max_basis_condition is None:
        # The eig-path solution carries an error of about cond(V) eps; allow
        # what the requested residual level tolerates with a safety factor of
        # 1e3 (at least the reference solver's 1e6, which is what rtol = 1e-8
        # gives), so a loose rtol does not send nearly-defective ladders
        # (12-fold strong levels) to the slow Schur path at every k.
        max_basis_condition = max(1e6, 1e-3 * rtol / _EPS)
    k = real_array(k, "k", nonempty=False)
    if not (isinstance(depth, float | np.floating) and depth == np.inf):
        depth = positive(depth, "depth")  # finite, or np.inf for a half-plane
    depth = float(depth)
    z = depths(z, depth)
    finite = bool(np.isfinite(depth))
    if not finite and g_bottom is not None:
        raise ValueError("g_bottom must be None for depth=np.inf (a half-plane has no bottom)")
    nk, nz = k.size, z.size
    # Output rows: the three stresses and any further rows of the operator's weights.
    n_out = T.weights(k[:1]).shape[1]
    sig = np.zeros((n_out, nk, nz), dtype=complex)
    res_bc, res_ode = np.zeros(nk), np.zeros(nk)
    methods = np.full(nk, "skipped", dtype=object)
    phi = load.footprint(k)
    solve_k = np.flatnonzero(phi >= FOOTPRINT_CUT)
    specs = T.blocks
    nb = len(specs)
    info = T.mirror if use_mirror else MirrorInfo.none(nb)
    bases = [info.real_basis(b) for b in range(nb)]
    gb = np.zeros(T.up.size) if g_bottom is None else np.asarray(g_bottom, dtype=float)
    stats = {
        "n_k": int(solve_k.size),
        "eig": {},  # (size, kind) -> count
        "fallback": 0,
        "mirror_reused": int(sum(info.source[b] != b for b in range(nb))),
        "real_form": int(sum(info.self_mirror)),
    }
    if chunk is None:
        nmax = max(s.pos.size for s in specs)
        chunk = max(1, min(8192, _CHUNK_ENTRIES // (nmax * max(nmax, 8))))
    n_chunks = max(1, -(-solve_k.size // chunk))
    requested = n_workers(workers)
    if requested > 1 and solve_k.size:
        # At least two chunks per worker, so the workers finish together.
        n_chunks = min(solve_k.size, max(n_chunks, 2 * requested))
    chunk = max(1, -(-solve_k.size // n_chunks))
    fallback: set[int] = set()
    schur_blocks: dict[int, set[int]] = {}  # k index -> sub-networks with cond(V) too large

    def one_chunk(start: int) -> tuple[np.ndarray, np.ndarray, dict, dict]:
        """Solve the chunk from ``start``; writes its rows of ``sig``, ``res_*``, ``methods``."""
        idx = solve_k[start : start + chunk]
        kc, ph = k[idx], phi[idx]
        X = T.hh_solve(kc)
        Wall = T.weights(kc, X)
        decomp: dict[int, tuple] = {}
        contiguous = idx.size and idx[-1] - idx[0] + 1 == idx.size
        rows = slice(int(idx[0]), int(idx[-1]) + 1) if contiguous else idx
        rbc_c, rode_c = np.zeros(idx.size), np.zeros(idx.size)
        bad_c = np.zeros(idx.size, dtype=bool)
        eig_counts: dict[tuple[int, str], int] = {}
        schur_c: dict[int, set[int]] = {}
        for b, spec in enumerate(specs):
            M = T.matrices(kc, spec.pos, X)
            src = info.source[b]
            if src == b:
                lam, V = _eig_stack(M, bases[b])
                key = (spec.pos.size, "real" if bases[b] is not None else "complex")
                eig_counts[key] = eig_counts.get(key, 0) + idx.size
                Vf = _Factors(V, max_basis_condition)
                badV = Vf.bad
                r_sq = None
            else:
                M_a, lam_a, V_a, Vf_a, r_sq_a = decomp[src]
                p_ = info.perm[b]
                lam, V = np.conj(lam_a), np.conj(V_a[:, p_, :])
                # V_B = Pi conj(V_A): same condition; V_B^-1 = conj(V_A^-1)[:, perm].
                Vf, badV = Vf_a.mirrored(p_), Vf_a.bad
                # M_B V_B - V_B L_B = Pi conj(R_A) + D V_B, D = M_B - Pi conj(M_A) Pi^T
                # (rounding of the mirror image), so ||R_B|| <= ||R_A|| + sqrt(n) ||D||.
                D = M - np.conj(M_a[:, p_][:, :, p_])
                r_sq = (np.sqrt(r_sq_a) + np.sqrt(spec.pos.size * _sq_norms(D))) ** 2
            if finite:
                G = np.concatenate(
                    [
                        ph[:, None] * load.g[spec.g_index][None, :],
                        ph[:, None] * gb[spec.up_index][None, :],
                    ],
                    axis=1,
                ).astype(complex)
            else:
                G = (ph[:, None] * load.g[spec.g_index][None, :]).astype(complex)
            Wv = Wall[:, :, spec.pos]
            beta, anchor, rb, ro, bad_m, r_sq = _modal_solution(
                M, lam, V, Vf, depth, z, spec, G, Wv, max_condition, residuals, r_sq, rtol
            )
            if src == b:
                decomp[b] = (M, lam, V, Vf, r_sq)
            _depth_sum_into(sig, rows, beta, lam, anchor, z, accumulate=b > 0)
            for j in np.flatnonzero(badV):
                schur_c.setdefault(int(idx[j]), set()).add(b)
            rbc_c = np.maximum(rbc_c, rb)
            rode_c = np.maximum(rode_c, ro)
            bad_c |= badV | bad_m
        ok = ~bad_c
        res_bc[idx[ok]] = rbc_c[ok]
        res_ode[idx[ok]] = rode_c[ok]
        methods[idx[ok]] = "eig"
        return idx, bad_c, eig_counts, schur_c

    starts = list(range(0, solve_k.size, chunk))
    threads = max(1, min(requested, len(starts)))
    stats["workers"] = threads

    def one_fallback(ik: int) -> None:
        """The reference per-k solve (Schur/expm path, pseudo-inverse, its own warnings)."""
        s, rb, ro, used = _fallback_k(
            T, load, k[ik], phi[ik], z, depth, gb, rtol, schur_blocks.get(ik, set())
        )
        sig[:, ik], res_bc[ik], res_ode[ik], methods[ik] = s, rb, ro, used

    with threadpool_limits(limits=1, user_api="blas"):
        with ThreadPoolExecutor(threads) if threads > 1 else nullcontext() as pool:
            run = pool.map if pool is not None else map
            results = run(one_chunk, starts)
            if progress:
                results = tqdm(results, total=len(starts), desc="wavenumber chunks", leave=False)
            for idx, bad_c, eig_counts, schur_c in results:
                fallback.update(int(i) for i in idx[bad_c])
                for key, n in eig_counts.items():
                    stats["eig"][key] = stats["eig"].get(key, 0) + n
                for ik, blocks in schur_c.items():
                    schur_blocks.setdefault(ik, set()).update(blocks)
            list(run(one_fallback, sorted(fallback)))
    for ik in sorted(fallback):
        stats["fallback"] += 1
        for b, spec in enumerate(specs):  # solve_slab's own decomposition
            kind = "Schur, fallback" if b in schur_blocks.get(ik, ()) else "complex, fallback"
            key = (spec.pos.size, kind)
            stats["eig"][key] = stats["eig"].get(key, 0) + 1
    stats["eig"] = {f"{n}x{n} {kind}": c for (n, kind), c in stats["eig"].items()}
    stats["n_eig"] = int(sum(stats["eig"].values()))
    batch_k = methods == "eig"
    over = batch_k & ~((res_bc <= rtol) & (res_ode <= rtol))
    if np.any(over):
        worst = int(np.argmax(np.where(over, np.maximum(res_bc, res_ode), -np.inf)))
        warnings.warn(
            f"residuals exceed rtol={rtol:.1e} at {int(over.sum())} wavenumber(s); worst at "
            f"k = {k[worst]:.6g}: boundary {res_bc[worst]:.3e}, ODE {res_ode[worst]:.3e}",
            SlabWarning,
            stacklevel=2,
        )
    extra = sig[3:] if n_out > 3 else None
    return WavenumberSolution(k, *sig[:3], res_bc, res_ode, methods, stats, extra)


def _fallback_k(
    T: SlabOperator,
    load: Load,
    kk: float,
    ph: float,
    z: np.ndarray,
    depth: float,
    gb: np.ndarray,
    rtol: float,
    schur: set[int] | frozenset[int] = frozenset(),
) -> tuple[np.ndarray, float, float, str]:
    """One wavenumber by :func:`response.bvp.slab.solve_slab` per sub-network.

    Sub-networks in ``schur`` are known to have ``cond(V) > max_basis_condition``:
    they go straight to the Schur path, which is where ``solve_slab``'s "auto"
    would send them after its own eigen-decomposition.
    """
    M = T.matrices(kk)[0]
    W = T.weights(kk)[0]
    sig = np.zeros((W.shape[0], z.size), dtype=complex)
    rb = ro = 0.0
    used = []
    finite = np.isfinite(depth)
    for b, spec in enumerate(T.blocks):
        sol = solve_slab(
            M[np.ix_(spec.pos, spec.pos)],
            depth,
            z,
            top=spec.top,
            g_top=ph * load.g[spec.g_index],
            bottom=spec.bottom if finite else None,
            g_bottom=ph * gb[spec.up_index] if finite else None,
            rtol=rtol,
            method="schur" if b in schur else "auto",
        )
        sig += W[:, spec.pos] @ sol.u.T
        rb, ro = max(rb, sol.residual_bc), max(ro, sol.residual_ode)
        used.append(sol.method)
    return sig, rb, ro, ("schur" if "schur" in used else "eig")
