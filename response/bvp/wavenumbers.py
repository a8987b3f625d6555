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
2. One stacked :func:`numpy.linalg.eig` per chunk
   (:func:`response.bvp.stacks.eig_stack`). Mirror symmetry is used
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
   inverse (:class:`response.bvp.stacks.Factors`; 1-norm, then the exact
   2-norm where the estimate is not conclusive); ``k`` with
   ``cond(V) > max_basis_condition`` (e.g. the Jordan blocks at ``k = 0``) and
   ``k`` whose matching system is ill-conditioned are handed to
   :func:`response.bvp.slab.solve_slab` per sub-network (Schur/expm path,
   pseudo-inverse, its own warnings).
4. The DISORT-scaled matching system is solved by a stacked inverse, the
   stress amplitudes, ``u``, and the boundary and modal ODE residuals (the same
   definitions as ``solve_slab``; the ODE residual is normalised by a
   power-iteration estimate of ``||M(k)||_2``) are formed by stacked products
   (:func:`response.bvp.modal.modal_solution`), the amplitudes summed at every
   depth by :func:`response.bvp.depthsums.depth_sum_into`.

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
from threadpoolctl import threadpool_limits

from fixedpoints.linear import Block, MirrorInfo
from fixedpoints.reprs import ShortRepr
from fixedpoints.validate import boolean, choice, depths, integer, positive, real_array
from response.util.workers import n_workers

from .depthsums import depth_sum_into
from .loads import FOOTPRINT_CUT, Load
from .modal import modal_solution
from .slab import SlabWarning, solve_slab
from .stacks import Factors, eig_stack, sq_norms

__all__ = ["SlabOperator", "WavenumberSolution", "solve_wavenumbers"]

_EPS = np.finfo(float).eps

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
                lam, V = eig_stack(M, bases[b])
                key = (spec.pos.size, "real" if bases[b] is not None else "complex")
                eig_counts[key] = eig_counts.get(key, 0) + idx.size
                Vf = Factors(V, max_basis_condition)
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
                r_sq = (np.sqrt(r_sq_a) + np.sqrt(spec.pos.size * sq_norms(D))) ** 2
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
            beta, anchor, rb, ro, bad_m, r_sq = modal_solution(
                M, lam, V, Vf, depth, z, spec, G, Wv, max_condition, residuals, r_sq, rtol
            )
            if src == b:
                decomp[b] = (M, lam, V, Vf, r_sq)
            depth_sum_into(sig, rows, beta, lam, anchor, z, accumulate=b > 0)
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
                from tqdm.auto import tqdm  # slow to import: only for a progress bar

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
