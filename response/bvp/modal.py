"""Eig-path mode matching of a stack of wavenumbers: coefficients, amplitudes, residuals.

Given the stacked eigen-decompositions ``M(k) V = V Lambda`` of one
sub-network, :func:`modal_solution` matches the modes to the top and bottom
rows (a finite slab) or keeps only the decaying ones
(:func:`half_plane_coefficients`, a half-plane), and returns the output
amplitudes of the modes with the boundary and ODE residuals, as
:func:`response.bvp.slab.solve_slab` defines them
(docs/numerics.rst, "The slab solver").
"""

from __future__ import annotations

import numpy as np

from fixedpoints.linear import Block

from .depthsums import deepest_evaluated, depth_sum
from .stacks import Factors, norm2_estimate, sq_norms

__all__ = ["half_plane_coefficients", "modal_solution"]

_EPS = np.finfo(float).eps
_TINY = np.finfo(float).tiny


def modal_solution(
    M: np.ndarray,
    lam: np.ndarray,
    V: np.ndarray,
    Vf: Factors,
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
    (:func:`half_plane_coefficients`; ``G`` then holds the top values only).
    Returns the output amplitudes of the modes, ``beta = (w_eff V) c`` with
    shape (nc, r, n), so that ``sigma(z) = sum_j beta_j exp(lambda_j (z - a_j))``,
    and the anchors ``a``.

    ODE residual: ``u' - M u = R y(z)`` with ``R = M V - V Lambda``.
    ``residuals="exact"`` evaluates ``||R y||_F / (||M||_2 ||u||_F)`` over all
    depths as :func:`response.bvp.slab.solve_slab` does; ``"bound"`` reports the z-independent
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
    scale = norm2_estimate(M)
    if finite:
        grow = lam.real > 0
        with np.errstate(under="ignore", over="ignore"):
            e = np.exp(np.where(grow, -lam, lam) * depth)
        Et = np.where(grow, e, 1.0)
        Eb = np.where(grow, 1.0, e)
        Mm = np.concatenate(
            [V[:, spec.top, :] * Et[:, None, :], V[:, spec.bottom, :] * Eb[:, None, :]], 1
        )
        Mf = Factors(Mm, max_condition)
        bad = Mf.bad.copy()
        c = Mf.solve(G)
        anchor = np.where(grow, depth, 0.0)
    else:
        c, bad, anchor = half_plane_coefficients(V, lam, scale, spec.top, G, z, max_condition)
    R = None
    if residuals == "exact" or r_sq is None or Vf.inv is not None:
        R = M @ V
        R -= V * lam[:, None, :]
        r_sq = sq_norms(R)
    beta = (Wv @ V) * c[:, None, :]
    if residuals == "exact":
        out = depth_sum(np.concatenate([V, R], axis=1) * c[:, None, :], lam, anchor, z)
        res_ode = np.sqrt(sq_norms(out[:, n:])) / (scale * np.sqrt(sq_norms(out[:, :n])) + _TINY)
    else:
        RVinv = None if R is None else Vf.right_inverse_product(R)
        if RVinv is not None:
            back = np.sqrt(sq_norms(RVinv))
        else:
            # ||R V^-1||_F <= ||R||_F ||V^-1||_2 (power-iteration estimate of the latter).
            back = np.sqrt(r_sq) * Vf.inv_norm2
        res_ode = back / (scale + _TINY)
        # Where the bound is not conclusive, the exact modal residual decides.
        sub = np.flatnonzero(~(res_ode <= rtol))
        if sub.size:
            Rs = R[sub] if R is not None else M[sub] @ V[sub] - V[sub] * lam[sub, None, :]
            out = depth_sum(
                np.concatenate([V[sub], Rs], axis=1) * c[sub, None, :], lam[sub], anchor[sub], z
            )
            res_ode[sub] = np.sqrt(sq_norms(out[:, n:])) / (
                scale[sub] * np.sqrt(sq_norms(out[:, :n])) + _TINY
            )
    # Boundary residual, as in solve_slab (identity boundary rows).
    p = spec.top.size
    if finite:
        ends = V @ np.stack([c * Et, c * Eb], axis=2)
        u0, ud = ends[:, :, 0], ends[:, :, 1]
        q = spec.bottom.size
        r_bc = np.sqrt(
            sq_norms((u0[:, spec.top] - G[:, :p])[:, :, None])
            + sq_norms((ud[:, spec.bottom] - G[:, p:])[:, :, None])
        )
        norm_bc = np.sqrt(p * sq_norms(u0[:, :, None])) + np.sqrt(q * sq_norms(ud[:, :, None]))
    else:
        # Only the top rows; the kept modes are anchored at z = 0, where E = 1.
        u0 = (V @ c[:, :, None])[:, :, 0]
        r_bc = np.sqrt(sq_norms((u0[:, spec.top] - G)[:, :, None]))
        norm_bc = np.sqrt(p * sq_norms(u0[:, :, None]))
    res_bc = r_bc / (norm_bc + np.sqrt(sq_norms(G[:, :, None])) + _TINY)
    bad |= ~np.isfinite(res_ode) | ~np.isfinite(res_bc) | ~np.all(np.isfinite(beta), axis=(1, 2))
    return beta, anchor, res_bc, res_ode, bad, r_sq


def half_plane_coefficients(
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
    depth the depth sums evaluate (:func:`deepest_evaluated`), so their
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
    Mf = Factors(np.take_along_axis(V[:, top, :], kept[:, None, :], axis=2), max_condition)
    bad |= Mf.bad
    c = np.zeros((nc, n), dtype=complex)
    np.put_along_axis(c, kept, Mf.solve(G), axis=1)
    c[grow] = 0.0
    anchor = np.where(grow, deepest_evaluated(z), 0.0)
    return c, bad, anchor
