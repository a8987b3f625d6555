"""The window of strength levels of the nonlinear slab: both ends chosen, both ends checked.

The weak end ``m_lo`` lies where the strengths ``f_m = xi^m`` have fallen
below ``window_tol`` of the strongest loaded level's (the densities there
tend to a constant, so the stress a level carries falls like ``f_m``). The
strong end cannot be read off the plates: fusion of two chains at level
``m`` makes one at ``m + 1``, so the levels above the loaded ones fill up,
and how far depends on the state the slab selects (the 8-fold BC2 slab,
loaded at ``m = 1``, carries 3.7e-2 of the largest level stress at ``m = 5``
and 3.8e-4 at ``m = 6``). :func:`grow_strong_end` starts three levels above
the strongest loaded one and adds levels, solving again from the previous
solution, until the top level carries less than ``window_tol`` of the
largest level stress ``f_m sum_n P[n, m]``. :func:`check_ends` then extends
each end (two weak levels, one strong level) and reports how much
``sigma_zz`` and the bulk parameters change.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from fixedpoints.star import Star
from fixedpoints.validate import integer

from .nearest import fit_fixed_points

__all__ = [
    "MAX_GROWTH",
    "STRONG_EXTENSION",
    "WEAK_EXTENSION",
    "Solve",
    "StrongEnd",
    "check_ends",
    "grow_strong_end",
    "initial_window",
    "level_share",
    "widen",
    "window_message",
]

#: Levels the window check adds at the weak end.
WEAK_EXTENSION = 2

#: Levels the window check adds at the strong end.
STRONG_EXTENSION = 1

#: Most levels the strong end may grow above ``m* + 3`` (``m*``: the strongest loaded
#: level). Densities of a converged slab fall like ``p^(-2^m)`` there (the BC2 slab's
#: top-level share goes 3.7e-2, 3.8e-4, 4.7e-8, 2.6e-16 from m = 5 to 8), so a few
#: levels suffice; more means the levels do not empty.
MAX_GROWTH = 12

#: The bulk parameters compared between windows (those the slab reports).
BULK_KEYS = ("a", "theta0", "p", "x0")


class Solve(Protocol):
    """Newton's solution of the slab on the window ``m`` from the starting guess ``guess``
    (from a homogeneous state, by continuation, when ``guess`` is None or Newton fails).

    Returns the densities on the slab's mesh, shape ``(n_z, n_dirs, len(m))``, and
    whether the solve converged.
    """

    def __call__(self, m: np.ndarray, guess: np.ndarray | None) -> tuple[np.ndarray, bool]: ...


def _pair(levels: object) -> tuple[object, object]:
    if isinstance(levels, str | bytes) or not isinstance(levels, tuple | list | np.ndarray):
        raise TypeError(
            f"levels must be a pair (m_lo, m_hi) of integers, got {type(levels).__name__} "
            f"{levels!r}"
        )
    if len(levels) != 2:
        raise ValueError(f"levels must be a pair (m_lo, m_hi), got {levels!r}")
    return levels[0], levels[1]


def initial_window(
    star: Star, top: Mapping | np.ndarray, levels: object, window_tol: float
) -> np.ndarray:
    """The window to solve on first: ``levels`` when given, else from the plates.

    Default (4N-fold, ``top`` a mapping): from the strongest loaded level
    ``m*``, ``m_lo`` the level where ``xi^(m_lo - m*) < window_tol`` (or the
    weakest loaded level, if lower) and ``m_hi = m* + 3``, the start of
    :func:`grow_strong_end`. The 6-fold model has the single level ``m = 0``.

    Raises
    ------
    TypeError
        If ``levels`` is not a pair of integers, or ``top``'s keys are not ``(n, m)`` pairs.
    ValueError
        If ``levels`` spans fewer than 4 levels, is not ``(0, 0)`` for the 6-fold model,
        or ``top`` is an array and ``levels`` is not given.
    """
    if not star.level_shift:
        if levels is not None and tuple(integer(v, "levels (6-fold)") for v in _pair(levels)) != (
            0,
            0,
        ):
            raise ValueError(
                f"the 6-fold model has the single level m = 0, got levels = {levels!r}"
            )
        return np.array([0])
    if levels is not None:
        lo, hi = _pair(levels)
        m_lo, m_hi = integer(lo, "levels[0] (m_lo)"), integer(hi, "levels[1] (m_hi)")
        if m_hi < m_lo + 3:
            raise ValueError(
                f"levels must span at least 4 levels (m_hi >= m_lo + 3), got {levels!r}"
            )
        return np.arange(m_lo, m_hi + 1)
    if not isinstance(top, Mapping):
        raise ValueError(
            "an array top needs levels=(m_lo, m_hi) to say which levels its columns are"
        )
    loaded = [integer(k[1], "top level m") for k in top if isinstance(k, tuple) and len(k) == 2]
    if not loaded:
        raise TypeError("top keys must be (n, m) pairs for the 4N-fold model")
    m_star = max(loaded)
    m_lo = min(min(loaded), m_star - math.ceil(math.log(1 / window_tol) / math.log(star.xi)))
    return np.arange(m_lo, m_star + 4)


def level_share(star: Star, m: np.ndarray, P: np.ndarray) -> np.ndarray:
    """Each level's largest stress ``max_z f_m sum_n P[z, n, m]``, relative to the largest."""
    stress = star.levels(m)[None, :] * P.sum(axis=1)
    peak = stress.max(axis=0)
    top = float(peak.max())
    return peak / top if top > 0 else peak


def widen(P: np.ndarray, m: np.ndarray, m_new: np.ndarray) -> np.ndarray:
    """A starting guess on the window ``m_new`` (containing ``m``) from densities on ``m``.

    Levels above ``m`` start empty (fusion fills them). With ``k`` new weak
    levels the weak end is shifted down: the profiles of the levels near a
    window's weak end are set by the distance from it (the truncation), so the
    widened window's level ``L`` takes ``P`` at level ``L + k`` up to a switch
    level, above which each level keeps its own densities; the switch is where
    the two choices differ least, ``min_j max |P[:, :, j] - P[:, :, j - k]|``.
    Measured, 8-fold BC1 slab at ``d = 100`` on ``m = -22..8`` with two weak levels
    added: the shifted levels lie 2e-4 to 2e-3 from the widened solution against
    0.8 to 0.02 for the same level's densities (the switch falls at ``m = -14``), the
    guess's residual is 7e-3 instead of 1.3 (the weakest level copied), and Newton
    takes one factorisation instead of two.
    """
    k = int(m[0] - m_new[0])
    out = np.zeros(P.shape[:2] + (m_new.size,))
    if k == 0:
        out[:, :, : m.size] = P
        return out
    jump = [float(np.max(np.abs(P[:, :, j] - P[:, :, j - k]))) for j in range(k, m.size)]
    switch = k + int(np.argmin(jump))
    out[:, :, :switch] = P[:, :, :switch]
    out[:, :, switch : k + m.size] = P[:, :, switch - k :]
    return out


@dataclass(frozen=True)
class StrongEnd:
    """The window :func:`grow_strong_end` reached and what it took.

    Attributes
    ----------
    m : ndarray of int
        The window.
    P : ndarray
        Newton's densities on it.
    share : float
        The top level's share of the largest level stress (:func:`level_share`).
    solves : int
        Solves beyond the first.
    message : str
        Why the growth stopped short of ``share <= window_tol`` (``""`` when it did not).
    """

    m: np.ndarray
    P: np.ndarray
    share: float
    solves: int
    message: str


def grow_strong_end(
    star: Star,
    m: np.ndarray,
    P: np.ndarray,
    solve: Solve,
    window_tol: float,
    too_big: Callable[[np.ndarray], str],
) -> StrongEnd:
    """Add strong levels until the top one carries less than ``window_tol`` of the stress.

    Two levels at a time while the top level's share exceeds
    ``sqrt(window_tol)``, solving afresh, then one at a time, starting from
    the previous solution (:func:`widen`).

    Parameters
    ----------
    star : Star
        The model (4N-fold).
    m, P : ndarray
        The window solved on first and Newton's densities on it.
    solve : Solve
        Newton on another window from a guess.
    window_tol : float
        The share the top level must fall below.
    too_big : callable
        ``too_big(m_new)`` is a message when the window ``m_new`` would exceed the
        size limit (:func:`fixedpoints.nonlinear.mesh.size_problem`), else ``""``.
    """
    m_first_hi = int(m[-1])
    solves = 0
    while True:
        share = float(level_share(star, m, P)[-1])
        if share <= window_tol:
            return StrongEnd(m, P, share, solves, "")
        add = 2 if share > math.sqrt(window_tol) else 1
        m_new = np.arange(m[0], m[-1] + add + 1)
        why = ""
        if m_new[-1] > m_first_hi + MAX_GROWTH:
            why = f"the strong end would pass m = {m_first_hi + MAX_GROWTH} (MAX_GROWTH)"
        why = why or too_big(m_new)
        if not why:
            # A top level carrying more than sqrt(window_tol) leaves the state far from
            # the wider window's (BC2 at d = 100: sigma_zz 24.74 on m_hi = 4, 26.62 on 7),
            # and Newton from it fails (57 iterations, then no descent): solve afresh.
            P_new, ok = solve(m_new, widen(P, m, m_new) if add == 1 else None)
            solves += 1
            if ok:
                m, P = m_new, P_new
                continue
            why = f"Newton did not converge on m = {m_new[0]}..{m_new[-1]}"
        return StrongEnd(
            m,
            P,
            share,
            solves,
            f"the top level m = {m[-1]} carries {share:.2g} of the largest level stress, "
            f"above window_tol = {window_tol:g}, and the window was not grown: {why}",
        )


def _change(new: float, old: float) -> float:
    if math.isnan(new) and math.isnan(old):
        return 0.0
    return abs(new - old) if math.isfinite(new - old) else math.inf


def check_ends(
    star: Star,
    m: np.ndarray,
    P: np.ndarray,
    solve: Solve,
    node: int,
    bulk: Mapping[str, Any],
    window_tol: float,
) -> dict[str, Any]:
    """Extend each end of the window and compare ``sigma_zz`` and the bulk parameters.

    The weak end gains :data:`WEAK_EXTENSION` levels, the strong end
    :data:`STRONG_EXTENSION`; each solve starts from ``P`` (:func:`widen`). The
    bulk parameters are fitted at the same node ``node`` as ``bulk``.

    Returns
    -------
    dict
        ``window_error_weak_sigma_zz``, ``window_error_strong_sigma_zz`` (relative
        changes), ``window_error_weak_bulk``, ``window_error_strong_bulk`` (absolute
        changes of ``a``, ``theta0``, ``p``, ``x0`` where reported), their maxima
        ``window_error_sigma_zz`` and ``window_error_bulk``, and
        ``window_converged``: every change of ``sigma_zz`` and every parameter
        change relative to ``max(1, |parameter|)`` at most ``window_tol``
        (infinite changes where a solve failed).
    """
    sigma = float(star.stress(m, P[node : node + 1])[0][0])
    keys = [k for k in BULK_KEYS if k in bulk]
    out: dict[str, Any] = {}
    scaled = []
    for end, m_new in (
        ("weak", np.arange(m[0] - WEAK_EXTENSION, m[-1] + 1)),
        ("strong", np.arange(m[0], m[-1] + STRONG_EXTENSION + 1)),
    ):
        P_new, ok = solve(m_new, widen(P, m, m_new))
        if ok:
            at = P_new[node : node + 1]
            fit = fit_fixed_points(star, m_new, at)
            error = abs(float(star.stress(m_new, at)[0][0]) - sigma) / abs(sigma)
            params = {k: _change(float(fit[k][0]), float(bulk[k])) for k in keys}
        else:
            error, params = math.inf, dict.fromkeys(keys, math.inf)
        out[f"window_error_{end}_sigma_zz"] = error
        out[f"window_error_{end}_bulk"] = params
        scaled += [error] + [v / max(1.0, abs(float(bulk[k]))) for k, v in params.items()]
    out["window_error_sigma_zz"] = max(
        out["window_error_weak_sigma_zz"], out["window_error_strong_sigma_zz"]
    )
    out["window_error_bulk"] = {
        k: max(out["window_error_weak_bulk"][k], out["window_error_strong_bulk"][k]) for k in keys
    }
    out["window_converged"] = bool(max(scaled) <= window_tol)
    return out


def window_message(m: np.ndarray, convergence: dict[str, Any], window_tol: float) -> str:
    """What the window check found, for a window that has not converged."""

    def changes(end: str) -> str:
        bulk = convergence[f"window_error_{end}_bulk"]
        return f"sigma_zz by {convergence[f'window_error_{end}_sigma_zz']:.2g}" + "".join(
            f", {k} by {v:.2g}" for k, v in bulk.items()
        )

    return (
        f"the window m = {m[0]}..{m[-1]} has not converged (window_tol = {window_tol:g}): "
        f"{WEAK_EXTENSION} more weak levels change {changes('weak')}; "
        f"{STRONG_EXTENSION} more strong level changes {changes('strong')}"
    )
