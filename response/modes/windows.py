"""Slow modes of one window of strength levels, and their comparison with extended windows.

One window is analysed per sub-network (:func:`analyse`:
:func:`fixedpoints.neutral.zero_modes` for the zero modes,
:func:`response.modes.branches.track_branches`,
:func:`response.modes.fits.fit_branch`, the controlling side by counting;
a sub-network that the mirror maps onto another one, the 4N-fold parity
pair, takes the other's zero modes and conjugate branches,
:meth:`response.modes.branches.Branches.mirrored`);
its modes are compared with those of windows extended at the weak and the
strong end (:func:`compare_windows`), and the load amplitudes of the
reference window are solved from the half-space problem. The result is a
:class:`response.modes.records.SlowModes` (see the notes of
:mod:`response.modes.slow`); which windows are compared is the policy of
:mod:`response.modes.policy`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from fixedpoints.fixedpoint import FixedPoint
from fixedpoints.linear import Transport, transport
from fixedpoints.neutral import zero_modes
from response.bvp.loads import make_load

from .branches import Branches, choose_solver, subnetwork_matrix, track_branches
from .fits import MIN_POINTS, BranchFit, branch_kind, fit_branch, validity_range
from .perturbation import perturbative_modes
from .records import SlowMode, SlowModes

__all__ = ["END_NAMES", "Window", "analyse", "compare_windows", "spread"]

_EPS = np.finfo(float).eps

#: The ends of a window at which it is extended for a comparison.
END_NAMES = ("weak", "strong")

#: Slow eigenvalues must be this many zero-eigenvalue floors apart where the amplitudes
#: are evaluated.
_AMPLITUDE_SEPARATION = 1e3


@dataclass(frozen=True)
class Window:
    """Every slow branch of one window, per sub-network."""

    T: Transport
    counts: tuple[tuple[int, int], ...]
    floors: tuple[float, ...]
    branches: tuple[Branches, ...]
    fits: tuple[tuple[BranchFit, ...], ...]
    sides: tuple[tuple[str, ...], ...]


def analyse(fp: FixedPoint, ks: np.ndarray, rank_rtol: float, solver: str) -> Window:
    """Zero modes, tracked branches, fits and controlling sides of every sub-network of ``fp``.

    A sub-network ``b`` that the mirror maps onto ``a``
    (``M_b(k) = Pi conj(M_a(k)) Pi^T``, :attr:`fixedpoints.linear.Transport.mirror`)
    is not decomposed again: it takes the zero-mode counts and the floor ``e0``
    of ``a`` and its branches conjugated (:meth:`Branches.mirrored`); only its
    fits and sides are computed, from those branches.

    Raises
    ------
    response.modes.branches.SeparationError
        Where the slow eigenvalues of a sub-network are not separated from
        the fast ones at the smallest ``k``.
    """
    T = transport(fp)
    zm = zero_modes(T, rtol=rank_rtol)
    mirror = T.mirror
    counts, floors, branches, fits, sides = [], [], [], [], []
    for b, (sub, nb, norm) in enumerate(zip(T.subnetworks, zm.kernel_dims, zm.norms, strict=True)):
        geo, alg = nb[0], nb[-1]
        a = mirror.source[b]
        if a == b:
            w_A0 = np.linalg.eigvals(zm.A0[np.ix_(sub, sub)])
            w0 = np.sort(np.abs(w_A0))
            e0 = max(float(w0[alg - 1]) if alg else 0.0, _EPS * norm)
            br = track_branches(T, sub, ks, alg, choose_solver(T, sub, solver), w_A0)
        else:  # the mirror image of sub-network a: the same spectrum of M(0), conjugate M(k)
            e0, br = floors[a], branches[a].mirrored(mirror.perm[b])
        fs = tuple(fit_branch(ks, br.lam[:, j], br.fast_min, e0) for j in range(alg))
        n_down = int(np.sum(T.cos[T.active][sub] > 0))
        n_top = min(max(n_down - br.n_fast_decaying, 0), alg)
        # Decaying modes first, then by Re lambda at k_max.
        order = sorted(range(alg), key=lambda j: (not fs[j].rate > 0, br.lam[0, j].real))
        side = np.full(alg, "bottom", dtype=object)
        side[order[:n_top]] = "top"
        counts.append((geo, alg))
        floors.append(e0)
        branches.append(br)
        fits.append(fs)
        sides.append(tuple(side))
    return Window(T, tuple(counts), tuple(floors), tuple(branches), tuple(fits), tuple(sides))


def _matching_sub(own: Transport, other: Transport, sub: np.ndarray) -> int:
    """Index of the sub-network of ``other`` holding the chain ``sub[0]`` of ``own``."""
    fp, fq = own.fixed_point, other.fixed_point
    flat = own.active[sub[0]]
    n, level = divmod(int(flat), fp.n_levels)
    flat_other = n * fq.n_levels + int(fp.m[level] - fq.m[0])
    pos = int(np.flatnonzero(other.active == flat_other)[0])
    return next(i for i, s in enumerate(other.subnetworks) if pos in s)


def _match_branches(a: np.ndarray, b: np.ndarray) -> dict[int, int]:
    """Pair branches of two windows by their relative distance along the ladder."""
    from scipy.optimize import linear_sum_assignment

    cost = np.mean(
        np.abs(a[:, :, None] - b[:, None, :]) / (np.abs(a[:, :, None]) + np.abs(b[:, None, :])),
        axis=0,
    )
    rows, cols = linear_sum_assignment(cost)
    return dict(zip(rows.tolist(), cols.tolist(), strict=True))


def spread(values: Sequence[float], absolute: bool) -> float:
    """Spread ``max - min`` of ``values`` (relative to the largest ``|value|`` unless
    ``absolute``): 0 when all are NaN, inf when only some are."""
    v = np.asarray(values, dtype=float)
    if np.all(np.isnan(v)):
        return 0.0
    if np.any(np.isnan(v)):
        return np.inf
    scale = 1.0 if absolute else float(np.max(np.abs(v)))
    width = float(np.max(v) - np.min(v))
    return width / scale if scale > 0 else (0.0 if width == 0 else np.inf)


def _fit_change(fits: Sequence[BranchFit]) -> float:
    """Largest spread of ``c`` (absolute), ``D`` and ``b`` (relative) over ``fits``."""
    return max(
        spread([f.c for f in fits], absolute=True),
        spread([f.D for f in fits], absolute=False),
        spread([f.b for f in fits], absolute=False),
    )


def _amplitudes(win: Window, g: np.ndarray, ks: np.ndarray) -> list[tuple[float, np.ndarray]]:
    """``sigma_zz`` contribution of every slow branch at small ``k`` (half-space problem).

    On each sub-network ``u(z) = sum_j a_j v_j e^{lambda_j z}`` over the
    top-controlled modes (slow ones on the top side and the decaying fast
    ones) with ``u_down(0) = g``; slow mode ``j`` contributes
    ``a_j sum_i f_i cos^2 theta_i rebuild(v_j)_i``. ``Re sigma`` is even in
    ``k`` and ``Im sigma`` odd, so the smallest ``k`` is best, as long as the
    slow eigenvalues are apart by ``10^3 e0`` (else their eigenvectors are
    mixed by the zero-eigenvalue floor): that smallest ``k`` is used, or
    ``k_max`` where none qualifies (then near-Jordan pairs may carry large,
    cancelling amplitudes; their sum is still meaningful). A mirror-image
    sub-network of the sparse path takes its partner's full decomposition,
    conjugated and permuted (the same ``k``: its separations are the same).

    Returns
    -------
    list of (k, sigma) per sub-network
    """
    from scipy.optimize import linear_sum_assignment

    T = win.T
    weight = T.stress_weights[0]
    g_full = np.zeros(T.size)
    g_full[T.down] = g
    is_down = T.cos[T.active] > 0
    mirror = T.mirror
    full: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
    out = []
    for b, (sub, br, side, e0) in enumerate(
        zip(T.subnetworks, win.branches, win.sides, win.floors, strict=True)
    ):
        sep = np.abs(br.lam[:, :, None] - br.lam[:, None, :])
        sep[:, np.arange(sep.shape[1]), np.arange(sep.shape[1])] = np.inf
        ok = np.flatnonzero(np.min(sep, axis=(1, 2), initial=np.inf) >= _AMPLITUDE_SEPARATION * e0)
        i = int(ok[-1]) if ok.size else 0
        w, V, slow = br.decompositions[i]
        if br.solver == "sparse" and mirror.source[b] != b:
            # The mirror image of a sub-network decomposed below (the same k: the
            # separations are the moduli of conjugate differences).
            w_a, V_a, slow = full[mirror.source[b]]
            w, V = np.conj(w_a), np.conj(V_a[mirror.perm[b]])
        elif br.solver == "sparse":  # the half-space problem needs every decaying mode
            w, V = np.linalg.eig(subnetwork_matrix(T, ks[i], sub))
            V = V / np.linalg.norm(V, axis=0)
            slow = linear_sum_assignment(np.abs(br.lam[i][:, None] - w[None, :]))[1]
        full.append((w, V, slow))
        fast = np.setdiff1d(np.arange(sub.size), slow)
        top = np.concatenate([slow[np.asarray(side) == "top"], fast[w[fast].real < 0]])
        d = is_down[sub]
        a = np.linalg.lstsq(V[np.ix_(d, top)], g_full[sub][d].astype(complex), rcond=None)[0]
        sig = np.zeros(slow.size, dtype=complex)
        for j, s in enumerate(slow):
            hit = np.flatnonzero(top == s)
            if hit.size:
                u = np.zeros(T.size, dtype=complex)
                u[sub] = V[:, s]
                sig[j] = a[hit[0]] * np.sum(weight * T.rebuild(ks[i], u))
        out.append((float(ks[i]), sig))
    return out


def compare_windows(
    wins: Sequence[Window],
    ends: Sequence[str],
    ks: np.ndarray,
    load: str | np.ndarray,
    rtol: float,
    *,
    amplitudes: bool = True,
    unchecked: Sequence[str] = (),
    fixed: Sequence[str] = (),
) -> SlowModes:
    """The slow modes of the reference window ``wins[0]``, each compared with ``wins[1:]``.

    ``ends[i]`` (``"weak"``, ``"strong"`` or ``"both"``) says at which end
    ``wins[i + 1]`` extends the reference (a ``"both"`` window counts at
    each end). At each end, a mode *agrees* when on every window
    of that end a branch is matched to it (its sub-network having the same
    number of zero modes), every fit is resolved, the kinds are equal and
    the spreads of ``c`` (absolute), ``D`` and ``b`` (relative) are at most
    ``rtol``; ``SlowMode.changes`` holds the largest such spread at each end
    (inf for a missing match or another kind, NaN where no window of the
    comparison resolves the mode: no evidence either way, so that a window
    search is not sent deeper by a mode that the ladder does not resolve on
    any window). The windows are compared fit with fit: perturbation theory,
    which replaces an unresolved fit of the reference, stands in for the
    reported values only. A mode is converged when it is
    resolved and agrees at both ends; an end named in ``unchecked``, or
    compared on no window although the model has more than one level, is
    listed in ``SlowMode.unconverged`` whatever the others say.
    ``SlowMode.D_drift`` (``b_drift``) is the change of ``D`` (``b``) per
    added level between the reference and its first weak extension (NaN
    unless both fits are resolved).

    An end named in ``fixed`` is no truncation but part of the model (the
    weak end set by a cutoff, :mod:`fixedpoints.cutoff`): it is compared on
    no window, its change is 0 and it is never listed in ``unconverged``.

    ``amplitudes=False`` leaves every ``sigma_zz`` 0 (a comparison that is not
    returned to the user does not need the half-space problem, which costs a
    full eigen-decomposition per sub-network).
    """
    from scipy.optimize import linear_sum_assignment

    fps = [w.T.fixed_point for w in wins]
    fixed_point = fps[0]
    own = wins[0]
    T = own.T
    ld = make_load(T, load, w0=0.0)
    if amplitudes:
        sigma = _amplitudes(own, ld.g, ks)
    else:
        sigma = [(float(ks[-1]), np.zeros(alg, dtype=complex)) for _, alg in own.counts]
    M0, M1, M2 = T.expansion()
    windows = tuple((int(fp.m[0]), int(fp.m[-1])) for fp in fps)
    lo = windows[0][0]
    weak = [i for i, e in enumerate(ends, start=1) if e in ("weak", "both")]
    step = lo - windows[weak[0]][0] if weak else 0
    truncated = bool(fixed_point.star.level_shift)
    missing = BranchFit(np.nan, np.nan, np.nan, np.nan, 0)

    modes = []
    for s, sub in enumerate(T.subnetworks):
        geo, alg = own.counts[s]
        c_pt = D_pt = np.full(alg, np.nan)
        if geo == alg and alg:
            ix = np.ix_(sub, sub)
            c_pt, D_pt = perturbative_modes(M0[ix], M1[ix], M2[ix], alg)
            _, pt_of = linear_sum_assignment(
                np.abs(np.array([f.c for f in own.fits[s]])[:, None] - c_pt[None, :])
            )
            c_pt, D_pt = c_pt[pt_of], D_pt[pt_of]
        per_window = []
        for win in wins[1:]:
            t = _matching_sub(T, win.T, sub)
            same = win.counts[t][1] == alg
            pairs = _match_branches(own.branches[s].lam, win.branches[t].lam) if same else {}
            per_window.append((t, pairs))
        for j, raw in enumerate(own.fits[s]):
            fit = raw
            if fit.n_fit < MIN_POINTS and np.isfinite(D_pt[j]):
                # No point resolved: the fit is rounding noise, perturbation theory is not.
                fit = BranchFit(2.0, float(c_pt[j]), float(D_pt[j]), np.nan, fit.n_fit)
            # Windows are compared fit with fit (perturbation theory stands in for the
            # reference only): like is compared with like.
            fits, kinds = [raw], [branch_kind(own.sides[s][j], raw)]
            for win, (t, pairs) in zip(wins[1:], per_window, strict=True):
                if j in pairs:
                    f = win.fits[t][pairs[j]]
                    fits.append(f)
                    kinds.append(branch_kind(win.sides[t][pairs[j]], f))
                else:
                    fits.append(missing)
                    kinds.append("")
            change, unconverged = [], []
            for end in END_NAMES:
                if end in fixed:
                    change.append(0.0)
                    continue
                at = [i for i, e in enumerate(ends, start=1) if e in (end, "both")]
                group = [fits[i] for i in [0, *at]]
                same_kind = len({kinds[i] for i in [0, *at]}) == 1
                if not same_kind:
                    change.append(np.inf)
                elif all(f.n_fit < MIN_POINTS for f in group):
                    change.append(np.nan)  # no window resolves it: no evidence either way
                else:
                    change.append(_fit_change(group))
                if (
                    end in unchecked
                    or (truncated and not at)
                    or not change[-1] <= rtol
                    or any(f.n_fit < MIN_POINTS for f in group[1:])
                ):
                    unconverged.append(end)
            drift = [np.nan, np.nan]
            if weak and min(raw.n_fit, fits[weak[0]].n_fit) >= MIN_POINTS:
                f_w = fits[weak[0]]
                drift = [(f_w.D - raw.D) / step, (f_w.b - raw.b) / step]
            resolved = fit.n_fit >= MIN_POINTS
            modes.append(
                SlowMode(
                    subnetwork=s,
                    side=own.sides[s][j],
                    kind=branch_kind(own.sides[s][j], fit),
                    power=fit.power,
                    c=fit.c,
                    D=fit.D,
                    b=fit.b,
                    c_pt=float(c_pt[j]),
                    D_pt=float(D_pt[j]),
                    sigma_zz=complex(sigma[s][1][j]),
                    sigma_k=sigma[s][0],
                    k=tuple(ks.tolist()),
                    eigenvalues=tuple(own.branches[s].lam[:, j].tolist()),
                    n_fit=fit.n_fit,
                    resolved=resolved,
                    windows=windows,
                    c_windows=tuple(f.c for f in fits),
                    D_windows=tuple(f.D for f in fits),
                    b_windows=tuple(f.b for f in fits),
                    kind_windows=tuple(kinds),
                    converged=resolved and not unconverged,
                    k_valid=validity_range(
                        ks,
                        own.branches[s].lam[:, j],
                        fit.c,
                        fit.rate,
                        fit.power,
                        floor=own.floors[s],
                    ),
                    unconverged=tuple(unconverged),
                    changes=(float(change[0]), float(change[1])),
                    D_drift=float(drift[0]),
                    b_drift=float(drift[1]),
                )
            )
    modes.sort(key=lambda m: (m.subnetwork, m.side != "top", m.c))
    return SlowModes(
        fixed_point=fixed_point,
        modes=tuple(modes),
        zero_modes=tuple(a for _, a in own.counts),
        semisimple=tuple(g == a for g, a in own.counts),
        zero_floor=own.floors,
        windows=windows,
        injected_force=float(ld.injected_force[1]),
        solvers=tuple(b.solver for b in own.branches),
        window_ends=("reference", *ends),
    )
