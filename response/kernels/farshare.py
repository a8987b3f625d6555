"""The top slow modes' share of the injected force, solved afresh by an ordered Schur basis.

:func:`response.kernels.farfield.far_field` is the response per unit transmitted
force, ``sum_j A_j`` of the slow modes' load amplitudes
(:attr:`response.modes.records.SlowMode.sigma_zz`), which the half-space problem
gives at the one ladder wavenumber ``sigma_k`` from the eigenvectors of ``M(k)``.
Two things can make that sum no far field: eigenvectors of a near-double root
that coalesce (the amplitudes grow and cancel), and a share that is not conserved
as ``k -> 0``. :func:`slow_share` solves the same half-space problem with no
eigenvector: on each sub-network the decaying subspace (``Re lambda < 0``: the
top-controlled slow modes and the decaying fast ones) has the orthonormal Schur
basis ``Z = [Z_1 Z_2]``, ordered so that ``Z_1`` spans the top slow cluster,
``M Z = Z T`` with ``T = [[T_11, T_12], [0, T_22]]``. The load fixes
``Z_down c = g`` (``Z_down`` orthonormal columns restricted to the downward
components: conditioned as the problem is, not as its eigenvectors are). The slow
part of ``u(z) = Z e^{T z} c`` is ``Z_1 e^{T_11 z} d`` with ``d = c_1 - X c_2``,
``T_11 X - X T_22 = -T_12`` (the block diagonalisation, well conditioned while the
slow cluster is apart from the fast modes), so its share of ``sigma_hat_zz`` is

    alpha(k) = w . rebuild(Z_1 d) / t_z,
    beta(k) = w . rebuild(Z_1 (T_11 - lambda_mean) d) / (k t_z),

``alpha`` the sum of the cluster's amplitudes and ``beta`` the coefficient of
``|k| z`` of a double root (:mod:`response.kernels.farfield`), per unit injected
force ``t_z``. Measured (tests/test_farfield.py): it is the eigenvector amplitudes'
sum at their own ``k`` (8-fold ``j = 1``: to 6e-15; the 16-fold isotropic state at the
cutoff 1e-4, whose four amplitudes of size 2e4 cancel to 0.729, to 1e-7), with
``Z_down`` conditioned as 1.5 to 15 on the members measured.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sl
from threadpoolctl import threadpool_limits

from fixedpoints.linear import transport
from fixedpoints.validate import instance, positive
from response.bvp.loads import make_load
from response.modes.records import SlowModes

__all__ = ["SlowShare", "slow_share"]


@dataclass(frozen=True)
class SlowShare:
    """The top slow modes' share of the injected force at one wavenumber (:func:`slow_share`).

    Attributes
    ----------
    k : float
        The wavenumber.
    alpha : float
        ``sum_j A_j / t_z``: the top slow modes' part of ``sigma_hat_zz(k, z -> 0+)``
        once the fast modes are gone, per unit injected vertical force.
    beta : float
        The coefficient of ``|k| z`` in it, ``sum_j A_j (lambda_j - lambda_mean) / (k t_z)``.
    condition : float
        The largest 2-norm condition number of a sub-network's ``Z_down``.
    """

    k: float
    alpha: float
    beta: float
    condition: float


def slow_share(modes: SlowModes, k: float, load: str | np.ndarray = "needle") -> SlowShare:
    """The top slow modes' share of the injected force at ``k``, by an ordered Schur basis.

    Parameters
    ----------
    modes : SlowModes
        The slow modes (their fixed point, its sub-networks' zero-mode counts and
        the top-controlled modes of each).
    k : float
        Wavenumber ``> 0``, small enough that the slow eigenvalues are the
        ``zero_modes`` of each sub-network nearest 0.
    load : str or ndarray
        The top load, as in :func:`response.slow_modes` (point footprint).

    Returns
    -------
    SlowShare

    Raises
    ------
    ValueError
        Where a sub-network's decaying subspace does not have one dimension per
        downward component (the top slow modes and the decaying fast ones must
        be what the top prescribes) or its top slow cluster is not the size of
        its top-controlled modes.

    Notes
    -----
    One complex Schur decomposition per sub-network, on one BLAS thread; a
    sub-network that is the mirror image of another (``Transport.mirror``) takes
    the complex conjugate of its share (``M_b = conj(M_a)`` permuted, and the
    needle load and ``sigma_zz`` are mirror symmetric).
    """
    k = positive(k, "k")
    instance(modes, "modes", SlowModes)
    T = transport(modes.fixed_point)
    g = np.zeros(T.size)
    g[T.down] = make_load(T, load, w0=0.0).g
    down = T.cos[T.active] > 0
    weight = T.stress_weights[0]
    mirror = T.mirror
    parts: list[tuple[complex, complex, float]] = []
    with threadpool_limits(limits=1, user_api="blas"):
        for b, sub in enumerate(T.subnetworks):
            a = mirror.source[b]
            if mirror.symmetric and a != b:
                alpha, beta, cond = parts[a]
                parts.append((np.conj(alpha), np.conj(beta), cond))
                continue
            n_top = sum(1 for m in modes.top if m.subnetwork == b)
            parts.append(_sub_share(T, k, sub, modes.zero_modes[b], n_top, g, down, weight))
    alpha = sum(p[0] for p in parts).real / modes.injected_force
    beta = sum(p[1] for p in parts).real / modes.injected_force
    return SlowShare(k, float(alpha), float(beta), max(p[2] for p in parts))


def _sub_share(
    T, k: float, sub: np.ndarray, n_slow: int, n_top: int, g: np.ndarray, down, weight
) -> tuple[complex, complex, float]:
    """``(alpha t_z, beta t_z, cond Z_down)`` of one sub-network (see :func:`slow_share`)."""
    M = T.matrix(k)[np.ix_(sub, sub)]
    full, Z, n_stable = sl.schur(M, output="complex", sort=lambda lam: lam.real < 0)
    d = down[sub]
    if n_stable != int(d.sum()):
        raise ValueError(
            f"{T.fixed_point.label}: {n_stable} decaying modes at k = {k:g} on a sub-network "
            f"with {int(d.sum())} downward components: the top does not prescribe them"
        )
    size = np.sort(np.abs(np.diag(full)))
    gap = np.sqrt(size[n_slow - 1] * size[n_slow])  # between the slow and the fast moduli
    R, U, n_cluster = sl.schur(
        full[:n_stable, :n_stable], output="complex", sort=lambda lam: abs(lam) < gap
    )
    if n_cluster != n_top:
        raise ValueError(
            f"{T.fixed_point.label}: {n_cluster} decaying slow eigenvalues at k = {k:g} on a "
            f"sub-network with {n_top} top-controlled slow modes"
        )
    Z = Z[:, :n_stable] @ U
    c = np.linalg.solve(Z[d], g[sub][d].astype(complex))
    r11, r12, r22 = R[:n_top, :n_top], R[:n_top, n_top:], R[n_top:, n_top:]
    X = sl.solve_sylvester(r11, -r22, -r12)  # r11 X - X r22 = -r12
    part = c[:n_top] - X @ c[n_top:]
    mean = np.trace(r11) / n_top

    def share(v: np.ndarray) -> complex:
        u = np.zeros(T.size, dtype=complex)
        u[sub] = Z[:, :n_top] @ v
        return complex(np.sum(weight * T.rebuild(k, u)))

    cond = float(np.linalg.cond(Z[d]))
    return share(part), share((r11 - mean * np.eye(n_top)) @ part) / k, cond
