"""Slow modes of the transport operator: small-``k`` spectrum, peak directions, diffusion.

Perturbations ``u ~ exp(i k x + lambda z)`` of a fixed point obey
``M(k) v = lambda v`` (:mod:`fixedpoints.linear`). Force balance makes ``M(0)``
singular; the eigenvalues that vanish at ``k = 0`` (as many as the zero
eigenvalues of ``M(0)``, counted with algebraic multiplicity) are the *slow
modes*. Because ``M(-k) = conj M(k)``, each slow branch behaves as::

    lambda(k) = -i c k - D k^2 + O(k^3)      (hyperbolic: Re lambda ~ k^2)
    lambda(k) = -i c k - b |k| + O(k^2)      (elliptic:   Re lambda ~ |k|)

A hyperbolic mode fed from the top carries a peak along ``x = c z`` whose
variance grows as ``2 D z``; an elliptic one gives a single peak whose width
grows linearly with depth. ``D`` and ``b`` are defined with the same sign
convention, ``Re lambda = -D k^2`` or ``-b |k|``: positive means the mode
decays with depth ``z``.

**Which boundary controls a slow mode.** ``z`` plays the role of time and every
characteristic ``x = c z`` is traversed downward whatever the sign of ``c``,
so ``c`` says left or right, never top or bottom. The side follows from
counting: the top prescribes the ``n_down`` downward components of a
sub-network, so its half-space problem (``u`` bounded as ``z -> inf``) is
well posed with exactly ``n_down`` modes. The fast modes (``Re lambda`` of
order one at ``k = 0``) have an unambiguous sign; if ``n_fast`` of them
decay, the top controls ``n_top = n_down - n_fast`` slow modes, taken among
the decaying ones (``D > 0`` or ``b > 0``) first, then by ``Re lambda`` at
``k_max``; the others are controlled from the bottom. A top-controlled mode
with ``D > 0`` (``b > 0``) or a bottom-controlled one with ``D < 0``
(``b < 0``) is well posed. A mismatch, which happens exactly when the number
of decaying slow modes differs from ``n_top``, is *ill-posed*
(anti-diffusive from the side that controls it). For the 6-fold ``a < 1``
both fast modes decay, ``n_top = 0`` and both slow modes (``D < 0``) are
controlled from the bottom.

**Fitting.** Eigenvalues are computed on a geometric ladder of ``k`` and every
slow branch is tracked from the smallest ``k`` upward by eigenvalue proximity
and eigenvector overlap. A point enters a branch's fit only if it is
*resolved*, ``|Re lambda| >= 10 e0`` with ``e0`` the size the zero eigenvalues
of ``M(0)`` actually have in floating point (strong-end truncation, Jordan
rounding), and *asymptotic*, ``|lambda| <= 0.1 min |lambda_fast|``. The power
``Re lambda ~ k^p`` is the slope of ``log |Re lambda|`` against ``log k``
(``p < 3/2``: elliptic, else hyperbolic); then, by least squares over the
``n`` fitted points, with ``min(4, n - 1)`` terms of the series

    Re lambda = e_r - D k^2 + a_4 k^4 + a_6 k^6,   Im lambda = e_i - c k + a_3 k^3 + a_5 k^5
    Re lambda = e_r - b k + a_2 k^2 + a_3 k^3,     Im lambda = e_i - c k + a_2 k^2 + a_3 k^3

(hyperbolic, then elliptic), whose constants absorb the floating-point offset
``e0`` of the zero eigenvalues.

**Perturbation theory.** Where the zero eigenvalue of a sub-network is
semisimple, ``c`` and ``D`` follow also from degenerate perturbation theory
on ``ker M(0)``, with no ladder and no fit
(:func:`response.modes.perturbation.perturbative_modes`, where the formulas
are); every mode reports them as ``c_pt``, ``D_pt``.

**Convergence in the window.** Both ends of the window of levels are
truncations, and each is checked: the modes are recomputed on the window
extended by ``extend`` weak levels (default 11) and by ``strong`` strong levels (1), and
``c``, ``D``/``b``, the kind and the number of zero modes must agree with
the reference to ``rtol`` (absolute for ``c``) at each end, otherwise the
mode is not converged and ``SlowMode.unconverged`` names the end. The
default ``window="converge"`` extends whichever end changes the modes until
neither does (:mod:`response.modes.policy`; the rule is in
docs/tolerances.rst, "Window policy").

**Where each step lives.** :mod:`response.modes.records` (the results),
:mod:`response.modes.branches` (eigen-solves and tracking on the ladder),
:mod:`response.modes.fits` (fits, kind, range of validity),
:mod:`response.modes.perturbation`, :mod:`response.modes.windows` (one window,
the comparison of windows, load amplitudes), :mod:`response.modes.policy`
(which windows are compared) and :mod:`response.modes.ladder` (the default
ladder and its scaling by the spectral gap of ``M(0)``).
"""

from __future__ import annotations

import dataclasses
import warnings
from collections.abc import Sequence
from typing import Literal

import numpy as np
from threadpoolctl import threadpool_limits

from fixedpoints.cutoff import cutoff_level
from fixedpoints.fixedpoint import FixedPoint
from fixedpoints.linear import transport
from fixedpoints.neutral import DEFAULT_RTOL
from fixedpoints.validate import choice, instance, integer, positive, real_array, tolerance
from response.kernels.memory import check_operator

from .branches import subnetwork_matrix
from .fits import MIN_POINTS
from .ladder import K_MAX, K_MIN
from .policy import (
    DEFAULT_EXTEND,
    MAX_SLOW_LEVELS,
    START_TOL,
    Search,
    converged_window,
    given_windows,
)
from .records import SlowModes, SlowModeWarning

__all__ = ["MAX_SLOW_ORDER", "check_slow_order", "slow_modes", "spectrum"]

#: Largest order of a sub-network of ``M(k)`` (:func:`response.kernels.memory.subnetwork_order`)
#: on the largest window :func:`slow_modes` would decompose. Measured on the shared
#: 2-core machine: the 40-fold ``j = 1`` slow modes (order 1280 on 64 levels) took 40 s
#: at load 1.5; on ``window="given"`` the 40- and 48-fold isotropic ones (orders 1200
#: and 1440) took 152 s and 325 s at load 8-10, the dense decompositions growing as
#: the cube. ``slow_modes(isotropic(200, 10.0))`` (order 25600) ran for minutes, with
#: hours to go.
MAX_SLOW_ORDER = 1536


def spectrum(fixed_point: FixedPoint, k: float | Sequence[float] | np.ndarray) -> np.ndarray:
    """Eigenvalues of ``M(k)``, sorted by real then imaginary part.

    Parameters
    ----------
    fixed_point : FixedPoint
        An admissible fixed point.
    k : float or array_like
        Wavenumber(s).

    Returns
    -------
    ndarray, complex
        Shape ``(n,)`` for a scalar ``k``, ``(len(k), n)`` otherwise.
    """
    instance(fixed_point, "fixed_point", FixedPoint)
    ks = real_array(k, "k", ndim=None).ravel()
    T = transport(fixed_point)
    out = np.empty((ks.size, T.size), dtype=complex)
    for i, kk in enumerate(ks):
        lam = np.concatenate(
            [np.linalg.eigvals(subnetwork_matrix(T, kk, s)) for s in T.subnetworks]
        )
        out[i] = lam[np.lexsort((lam.imag, lam.real))]
    return out[0] if np.ndim(k) == 0 else out


def slow_modes(
    fixed_point: FixedPoint,
    *,
    window: Literal["converge", "given"] = "converge",
    load: str | np.ndarray = "needle",
    extend: int | Sequence[int] = DEFAULT_EXTEND,
    strong: int | Sequence[int] = 1,
    k_max: float = K_MAX,
    k_min: float = K_MIN,
    n_k: int = 14,
    rtol: float = 1e-3,
    rank_rtol: float = DEFAULT_RTOL,
    max_levels: int = MAX_SLOW_LEVELS,
    solver: Literal["auto", "dense", "sparse"] = "auto",
    cutoff: float | None = None,
) -> SlowModes:
    """Every slow mode of a fixed point: ``c``, ``D`` or ``b``, kind, side and load amplitude.

    Parameters
    ----------
    fixed_point : FixedPoint
        An admissible fixed point.
    window : {"converge", "given"}, keyword-only
        ``"converge"`` (default): the window is chosen by the convergence of
        the slow modes themselves at both ends (docs/tolerances.rst, "Window
        policy"). It starts from the window that ``tol = 1e-4`` picks from
        the closed form (:meth:`fixedpoints.FixedPoint.windowed`); where the
        window with ``extend`` more weak and ``strong`` more strong levels
        changes no mode (its kind, ``c``, ``D`` or ``b`` beyond ``rtol``, or
        the number of zero modes), that is the result; otherwise, while the
        window with ``strong`` more strong levels changes some mode, that
        window becomes the reference; then, while the window with ``extend``
        more weak levels does, that one; until neither changes the modes.
        The search stops at ``max_levels`` levels, or when the changes at
        the weak end do not shrink fast enough to reach ``rtol`` within
        ``max_levels``; the modes that still differ are then
        flagged (``converged=False``, ``unconverged``, ``D_drift``) with a
        :class:`SlowModeWarning`. ``"given"``: the fixed point's own window
        is the reference, compared with ``fp.with_window(m_lo - e, m_hi)``
        for each ``e`` of ``extend`` and ``fp.with_window(m_lo, m_hi + s)``
        for each ``s`` of ``strong``; an end compared with no window is not
        converged. The 6-fold model (single level) is trivially converged
        either way.
    load : str or ndarray, keyword-only
        Top load ``u_down(0) = g`` passed to :func:`response.bvp.loads.make_load`
        (point footprint): ``"needle"`` (default; equal injection, 1/2 each,
        into the directions ``1`` and ``n_dirs`` at the level carrying most
        stress ``f_m sum_n P[n, m]``) or a vector over ``Transport.down``.
    extend : int or sequence of int, keyword-only
        Weak levels added for the comparison (an int ``>= 1`` for
        ``window="converge"``, its step). The default, 11, is odd so that
        each extension changes the parity of ``m_lo``, on which some members
        depend (:data:`response.modes.policy.DEFAULT_EXTEND`).
    strong : int or sequence of int, keyword-only
        Strong levels added for the comparison (default 1; an int ``>= 1``
        for ``window="converge"``, its step). Strong densities fall like
        ``p^(-2^m)``, so one level is what the strong end needs checked.
    k_max, k_min, n_k : keyword-only
        Geometric ladder of ``n_k`` wavenumbers from ``k_max`` down to ``k_min``
        (:mod:`response.modes.ladder`: where the spectral gap of ``M(0)`` is
        below 0.05, ``**k_ladder(spectral_gap(fixed_point))`` scales it down).
    rtol : float, keyword-only
        Agreement between windows required for ``converged`` (relative for
        ``D`` and ``b``, absolute for ``c``).
    rank_rtol : float, keyword-only
        Rank tolerance of :func:`fixedpoints.neutral.neutral_manifold`, which
        counts the zero modes from the growth of ``dim ker M(0)^r``.
    max_levels : int, keyword-only
        Most levels of a reference window when ``window="converge"``; at
        least the size of the starting window.
    solver : {"auto", "dense", "sparse"}, keyword-only
        How the eigenvalues on the ``k`` ladder are computed: ``"dense"``, a
        full decomposition of ``M(k)`` per sub-network and ``k``;
        ``"sparse"``, shift-invert Arnoldi (``scipy.sparse.linalg.eigs``,
        ``sigma = 0``) on the sparse ``M(k)`` for the ``n0 + 6`` eigenvalues
        nearest 0 (4N-fold models only), with one dense decomposition per
        sub-network left for the fast-mode count and the load amplitudes;
        ``"auto"`` (default), sparse on sub-networks of order
        :data:`response.modes.branches.SPARSE_MIN_SIZE` or more. The two agree
        to the accuracy of the eigenvalues (``tests/test_spectrum.py``). The zero-mode count comes
        from the ranks of powers of ``M(0)`` either way.
    cutoff : float, optional, keyword-only
        The weak-chain cutoff ``f_min`` (units of ``f0``; :mod:`fixedpoints.cutoff`):
        the model keeps the levels ``f_m = xi^m >= f_min``, closed conservatively
        below, so that the weak end is part of the model, not a truncation: it
        is neither moved nor compared (``extend`` is not used), and the window
        policy moves (``"converge"``) or checks (``"given"``) the strong end
        only. ``0 < cutoff <= xi^(m_hi - 1)`` with ``m_hi`` the strong end of the
        starting window (``"converge"``) or of the fixed point's own (``"given"``);
        refused for the 6-fold model. Default None: the weak end is a truncation
        chosen by ``window``. Recorded as :attr:`SlowModes.cutoff`.

    Returns
    -------
    SlowModes
        On the reference window (``SlowModes.fixed_point``), with every window
        compared in ``windows`` (what each is: ``window_ends``).

    Raises
    ------
    ValueError
        For a non-admissible fixed point, a bad ladder, a ``max_levels``
        below the starting window, or slow eigenvalues not separated from the
        fast ones at ``k_min`` (on the given window; ``window="converge"``:
        on every window up to ``max_levels``); and, before anything is
        computed, for a sub-network of ``M(k)`` beyond :data:`MAX_SLOW_ORDER`
        on the largest window the call would decompose (``max_levels`` levels
        for ``window="converge"``, the own levels plus the largest ``extend``
        or ``strong`` step for ``"given"``).

    Warns
    -----
    SlowModeWarning
        For modes not resolved on the ladder, and for modes not converged
        at an end of the window (which end, how much they change, ``D``'s
        drift per weak level, and why the search stopped).

    Examples
    --------
    >>> import fixedpoints as fx
    >>> from response import slow_modes
    >>> S = slow_modes(fx.sixfold(2.0))
    >>> S.classification, [round(m.c, 6) for m in S.top]
    ('hyperbolic', [-0.57735, 0.57735])
    """
    instance(fixed_point, "fixed_point", FixedPoint)
    solver = choice(solver, "solver", ("auto", "dense", "sparse"))
    if not fixed_point.admissible:
        raise ValueError(
            f"fixed_point {fixed_point.label} is not admissible: {'; '.join(fixed_point.issues)}"
        )
    choice(window, "window", ("converge", "given"))
    k_max, k_min = positive(k_max, "k_max"), positive(k_min, "k_min")
    if not k_min < k_max:
        raise ValueError(f"need k_min < k_max, got k_min = {k_min:g}, k_max = {k_max:g}")
    n_k = integer(n_k, "n_k", lo=MIN_POINTS)
    rtol, rank_rtol = tolerance(rtol, "rtol"), tolerance(rank_rtol, "rank_rtol")
    max_levels = integer(max_levels, "max_levels", lo=2)
    extend, strong = _steps(extend, "extend", window), _steps(strong, "strong", window)
    _check_size(fixed_point, window, extend, strong, max_levels)
    if cutoff is not None:  # a bad cutoff is refused before anything is computed
        top = fixed_point if window == "given" else fixed_point.windowed(START_TOL)
        cutoff_level(fixed_point, cutoff, int(top.m[-1]))
        cutoff = float(cutoff)
    ks = np.geomspace(k_max, k_min, n_k)
    # Small dense eigen-problems: one BLAS thread is faster (and far faster on a
    # loaded machine) than a threaded BLAS.
    with threadpool_limits(limits=1, user_api="blas"):
        if window == "given" or not fixed_point.star.level_shift:
            steps = (np.atleast_1d(extend), np.atleast_1d(strong))
            found = given_windows(fixed_point, ks, load, *steps, rtol, rank_rtol, solver, cutoff)
        else:
            found = converged_window(
                fixed_point, ks, load, extend, strong, rtol, rank_rtol, max_levels, solver, cutoff
            )
    _warn_unresolved(found.modes)
    _warn_unconverged(found)
    return dataclasses.replace(found.modes, cutoff=cutoff)


def _steps(value: int | Sequence[int], name: str, window: str) -> int | list[int]:
    """``extend`` or ``strong``: an int ``>= 1``, or (``window="given"``) a sequence of them."""
    if np.ndim(value) == 0:
        return integer(value, name, lo=1)
    if window == "converge":
        raise ValueError(
            f"window='converge' needs one extension step {name} >= 1 (an int), got {value}"
        )
    return [integer(e, name, lo=1) for e in value]


def _warn_unconverged(found: Search) -> None:
    """A :class:`SlowModeWarning` naming, per end, the modes not converged in the window."""
    S = found.modes
    lo, hi = S.windows[0]
    parts = []
    for i, end in enumerate(("weak", "strong")):
        bad = [m for m in S.modes if end in m.unconverged]
        if not bad:
            continue
        others = [w for w, e in zip(S.windows, S.window_ends, strict=True) if e in (end, "both")]
        told = [m.changes[i] for m in bad if not np.isnan(m.changes[i])]
        if not others:
            how = "not compared with any extension"
        elif not told:
            how = "resolved on none of the windows m = "
        else:
            how = f"change up to {max(told):.3g} against m = "
        part = f"at the {end} end (c = {', '.join(f'{m.c:.4g}' for m in bad)}; {how}" + ", ".join(
            f"{a}..{b}" for a, b in others
        )
        drift = [abs(m.D_drift) for m in bad if np.isfinite(m.D_drift)]
        drift += [abs(m.b_drift) for m in bad if np.isfinite(m.b_drift)]
        if end == "weak" and drift:
            part += f"; D or b drifts by up to {max(drift):.3g} per weak level"
        parts.append(part + ")")
    if not parts:
        return
    warnings.warn(
        f"{S.fixed_point.label}: slow modes not converged in the window m = {lo}..{hi} "
        + "; ".join(parts)
        + (f"; {found.note}" if found.note else ""),
        SlowModeWarning,
        stacklevel=3,
    )


def check_slow_order(
    label: str, n_dirs: int, n_levels: int, level_shift: bool, change: str
) -> None:
    """Refuse slow modes of the model ``label`` whose largest window (``n_levels``) has a
    sub-network of ``M(k)`` beyond :data:`MAX_SLOW_ORDER`, before any operator is built
    (:func:`response.kernels.memory.check_operator`; :func:`response.sweep` checks its
    cases with it up front)."""
    check_operator(
        label,
        n_dirs,
        n_levels,
        level_shift,
        limit=MAX_SLOW_ORDER,
        why="the 40-fold slow modes took 40 s at order 1280, growing as the cube",
        change=change,
    )


def _check_size(
    fixed_point: FixedPoint,
    window: str,
    extend: int | list[int],
    strong: int | list[int],
    max_levels: int,
) -> None:
    """:func:`check_slow_order` on the largest window :func:`slow_modes` would decompose.

    It has ``max_levels`` levels (``window="converge"``, which grows the window up
    to there) or the fixed point's own levels plus the largest ``extend`` or
    ``strong`` step (``"given"``, which extends one end at a time); the 6-fold
    model is never extended.
    """
    if not fixed_point.star.level_shift:
        levels = fixed_point.n_levels
    elif window == "converge":
        levels = max_levels
    else:
        steps = [*np.atleast_1d(extend), *np.atleast_1d(strong)]
        levels = fixed_point.n_levels + max(steps, default=0)
    check_slow_order(
        fixed_point.label,
        fixed_point.star.n_dirs,
        int(levels),
        bool(fixed_point.star.level_shift),
        "choose a smaller model (N), or window='given' on a shorter window (fewer levels) "
        "or a smaller max_levels",
    )


def _warn_unresolved(S: SlowModes) -> None:
    """A :class:`SlowModeWarning` naming the modes no ladder point resolved."""
    bad = [m for m in S.modes if not m.resolved]
    if not bad:
        return
    pt = all(np.isfinite(m.D_pt) for m in bad)
    warnings.warn(
        f"{S.fixed_point.label}: {len(bad)} slow mode(s) (c = "
        f"{', '.join(f'{m.c:.4g}' for m in bad)}) not resolved on the ladder k = "
        f"{bad[0].k[-1]:.3g}..{bad[0].k[0]:.3g}: |Re lambda| stays below 10 times the "
        f"rounding floor of M(0) (e0 = {max(S.zero_floor):.3g}) wherever the branch is "
        "asymptotic; "
        + (
            "kind, c and D are taken from perturbation theory (D_pt)"
            if pt
            else "their kind and D or b are not reliable"
        ),
        SlowModeWarning,
        stacklevel=3,
    )
