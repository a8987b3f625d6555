"""Per-wavenumber slab solutions and the stress amplitudes ``sigma_hat_ab(k, z)``.

For each wavenumber ``k`` the problem ``du/dz = M(k) u``, ``u_down(0) = g
phi_hat(k)``, ``u_up(d) = g_bottom phi_hat(k)`` is solved by
:func:`response.slab.solve_slab`, one independent sub-network at a time, and
the stress amplitudes ``sigma_hat_ab(k, z) = sum_{n,m} f_m n_a n_b u[n,m](k, z)``
are formed (6-fold horizontal chains rebuilt first).

Two implementations give the same amplitudes (to rounding):

* ``method="batch"`` (the default, :mod:`response.batch`): stacked
  eigen-decompositions over chunks of wavenumbers, one decomposition per ``k``
  serving both mirror-image sub-networks of a symmetric fixed point, a real
  eigen-decomposition where a single sub-network is mirror-symmetric, and the
  reference solve for every ``k`` whose eigenvector matrix or matching
  system is ill-conditioned (``k = 0`` Jordan blocks: Schur/expm fallback).
* ``method="reference"``: the straightforward Python loop over ``k`` calling
  :func:`response.slab.solve_slab` per sub-network, kept as the reference.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from tqdm.auto import tqdm

from fixedpoints.linear import Transport

from .batch import _block_specs, solve_batch
from .loads import Load
from .slab import solve_slab

__all__ = ["WavenumberSolution", "solve_wavenumbers"]

#: Footprint amplitudes below this are not solved (their stress is zero to rounding).
_FOOTPRINT_CUT = 1e-17


@dataclass(frozen=True)
class WavenumberSolution:
    """Stress amplitudes ``sigma_hat_ab(k, z)`` and per-``k`` residuals.

    Attributes
    ----------
    k : ndarray, shape (nk,)
        Wavenumbers (units of ``1/lambda``).
    sigma_zz, sigma_xz, sigma_xx : ndarray, shape (nk, nz), complex
        Stress amplitudes per unit footprint.
    residual_bc, residual_ode : ndarray, shape (nk,)
        Largest slab residuals over the sub-networks at each ``k``. On the
        batch path ``residual_ode`` is the backward-error bound
        ``||(M V - V Lambda) V^-1||_F / ||M||_2`` of the modal solution (an
        upper bound of :func:`response.slab.solve_slab`'s modal residual;
        where it exceeds ``rtol`` the exact modal residual is reported).
    methods : ndarray of str, shape (nk,)
        ``"eig"``, ``"schur"`` (see :func:`response.slab.solve_slab`) or
        ``"skipped"`` where the footprint is negligible.
    stats : dict
        Work done: ``n_k`` (wavenumbers solved), ``n_eig`` and ``eig`` (number of
        eigen-decompositions by size and kind), ``fallback`` (wavenumbers
        solved by the reference per-``k`` solver), ``method``.
    """

    k: np.ndarray
    sigma_zz: np.ndarray
    sigma_xz: np.ndarray
    sigma_xx: np.ndarray
    residual_bc: np.ndarray
    residual_ode: np.ndarray
    methods: np.ndarray
    stats: dict = field(default_factory=dict, compare=False)


def solve_wavenumbers(
    T: Transport,
    load: Load,
    k: np.ndarray,
    z: np.ndarray,
    depth: float,
    *,
    g_bottom: np.ndarray | None = None,
    rtol: float = 1e-8,
    progress: bool = False,
    method: Literal["batch", "reference"] = "batch",
    use_mirror: bool = True,
    max_basis_condition: float | None = None,
    workers: int | None = None,
) -> WavenumberSolution:
    """Solve the slab problem at each wavenumber and form the stress amplitudes.

    Parameters
    ----------
    T : Transport
        Operator of the fixed point.
    load : Load
        Top load (its footprint multiplies every ``k``).
    k : ndarray
        Wavenumbers ``>= 0``.
    z : ndarray
        Depths in ``[0, depth]``.
    depth : float
        Slab thickness ``d``.
    g_bottom : ndarray, optional
        Values of the upward chains at ``z = d`` (ordered as ``T.up``), with the
        same footprint; default zero (a rigid bottom plate).
    rtol : float
        Residual tolerance handed to the slab solver.
    progress : bool
        Show a progress bar over the wavenumbers (chunks of them for "batch").
    method : {"batch", "reference"}
        Stacked solver (default) or the per-``k`` reference loop.
    use_mirror : bool
        Let the batch solver use the mirror symmetry where it holds (it is
        checked on the operator, never assumed).
    max_basis_condition : float, optional
        Batch path: sub-networks whose eigenvector matrix has a larger 2-norm
        condition take the Schur path. Default ``max(1e6, 1e-3 rtol / eps)``
        (see :func:`response.batch.solve_batch`): 1e6 at the default ``rtol``,
        which is ``solve_slab``'s limit and gives the reference's routing.
    workers : int, optional
        Batch path: threads solving chunks of wavenumbers in parallel
        (default: one per usable CPU, at most 8; see
        :func:`response.batch.solve_batch`).
    """
    k = np.asarray(k, dtype=float)
    z = np.asarray(z, dtype=float)
    if method not in ("batch", "reference"):
        raise ValueError(f"method must be 'batch' or 'reference', got {method!r}")
    if method == "batch" and np.isfinite(depth):
        res = solve_batch(
            T,
            load,
            k,
            z,
            depth,
            g_bottom=g_bottom,
            rtol=rtol,
            footprint_cut=_FOOTPRINT_CUT,
            use_mirror=use_mirror,
            max_basis_condition=max_basis_condition,
            workers=workers,
            progress=progress,
        )
        stats = dict(res.stats, method="batch")
        return WavenumberSolution(
            k, *res.sigma, res.residual_bc, res.residual_ode, res.methods, stats
        )
    return _solve_reference(T, load, k, z, depth, g_bottom=g_bottom, rtol=rtol, progress=progress)


def _solve_reference(
    T: Transport,
    load: Load,
    k: np.ndarray,
    z: np.ndarray,
    depth: float,
    *,
    g_bottom: np.ndarray | None,
    rtol: float,
    progress: bool,
) -> WavenumberSolution:
    """The straightforward loop: one :func:`solve_slab` call per ``k`` and sub-network."""
    nz, nk = z.size, k.size
    w_zz, w_xz, w_xx = T.f * T.cos**2, T.f * T.sin * T.cos, T.f * T.sin**2
    sig = np.zeros((3, nk, nz), dtype=complex)
    res_bc, res_ode = np.zeros(nk), np.zeros(nk)
    methods = np.full(nk, "skipped", dtype=object)
    phi = load.footprint(k)
    specs = _block_specs(T)
    for ik in tqdm(range(nk), desc="wavenumbers", disable=not progress, leave=False):
        if phi[ik] < _FOOTPRINT_CUT:
            continue
        M = T.matrix(k[ik])
        u = np.zeros((nz, T.size), dtype=complex)
        used = []
        for spec in specs:
            b = spec.pos
            gb = None if g_bottom is None else phi[ik] * g_bottom[spec.up_index]
            sol = solve_slab(
                M[np.ix_(b, b)],
                depth,
                z,
                top=spec.top,
                g_top=phi[ik] * load.g[spec.g_index],
                bottom=spec.bottom,
                g_bottom=gb,
                rtol=rtol,
            )
            u[:, b] = sol.u
            res_bc[ik] = max(res_bc[ik], sol.residual_bc)
            res_ode[ik] = max(res_ode[ik], sol.residual_ode)
            used.append(sol.method)
        methods[ik] = "schur" if "schur" in used else "eig"
        u_full = T.rebuild(k[ik], u.T) if T.horizontal.size else u.T
        sig[0, ik] = w_zz @ u_full
        sig[1, ik] = w_xz @ u_full
        sig[2, ik] = w_xx @ u_full
    n_solved = int(np.sum(methods != "skipped"))
    stats = {
        "method": "reference",
        "n_k": n_solved,
        "eig": {f"{s.pos.size}x{s.pos.size} complex": n_solved for s in specs},
        "n_eig": n_solved * len(specs),
        "fallback": int(np.sum(methods == "schur")),
    }
    return WavenumberSolution(k, sig[0], sig[1], sig[2], res_bc, res_ode, methods, stats)
