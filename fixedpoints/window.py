"""Choosing the window of strength levels ``m_lo .. m_hi`` that a fixed point needs.

The strong end is where densities become negligible (they fall like
``p^(-q0 2^m)``); the weak end is where the stress carried by a level,
``f_m max_n P[n, m]``, falls below the tolerance (``f_m = xi^m -> 0`` as
``m -> -inf``). Everything is done in logarithms, so no density underflows or
overflows while the window is searched (:func:`choose_window`).

What a computation on the window needs is another matter: a closed-form
cut at a relative density or stress says nothing of how much the slow
modes or a kernel move when a level is added. :func:`search_window` is the
one rule the analyses use for that (docs/tolerances.rst, "Window policy"):
extend each end while extending it changes the result, and stop with a
reason when that is not converging.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .validate import boolean, choice, integer, positive, tolerance

__all__ = [
    "choose_window",
    "search_window",
    "WindowSearch",
    "MAX_LEVELS",
    "LOG_DIVERGED",
    "STRONG_TOL",
]

#: Hard cap on the number of levels searched on either side of the peak.
MAX_LEVELS = 400

#: The strong end is kept to at least this relative tolerance: strong levels are
#: few (densities fall like p^(-2^m)) but the linear response is sensitive to
#: them (an 8-fold j = 1 kernel at depth 100 moved by 2e-2 when the level
#: m = 3, carrying 1e-4 of the stress, was cut). Going much further is harmful:
#: levels whose densities are ~1e-11 or less make M(k) nearly defective (a
#: splitting chain feeds its mirror partner, which decays at the same rate when
#: fusion is negligible), so every k needs the slow Schur path of the slab solver.
STRONG_TOL = 1e-6

#: Weak-end cut for families whose densities diverge as m -> -inf: stop once
#: some density exceeds exp(LOG_DIVERGED) (far from overflow).
LOG_DIVERGED = 200.0


def choose_window(
    log_density: Callable[[int], np.ndarray], log_xi: float, tol: float
) -> tuple[int, int]:
    """Smallest window ``[m_lo, m_hi]`` outside which the fixed point is negligible.

    Parameters
    ----------
    log_density : callable
        ``log_density(m)`` returns ``log P[n, m]`` for every direction ``n`` at
        the integer levels ``m`` (an array), shape ``(n_dirs, len(m))`` (may
        contain ``-inf``).
    log_xi : float
        ``log xi > 0``, so ``log f_m = m log xi``.
    tol : float
        Relative tolerance in ``(0, 1)``.

    Returns
    -------
    (m_lo, m_hi) : tuple of int
        ``m_hi`` is the last level where ``max_n P >= t * max P`` or
        ``max_n f_m P >= t * max_m (f_m max_n P)``, with
        ``t = min(tol, STRONG_TOL)``; ``m_lo`` the last level
        going down where the level stress is still ``>= tol`` times its maximum.
        A family whose densities diverge at the weak end is cut where some
        density exceeds ``e^200`` (the family reports that it diverges).

    Raises
    ------
    TypeError
        If ``log_density`` is not callable or ``log_xi``, ``tol`` are not numbers.
    ValueError
        If ``log_xi <= 0``, ``tol`` is outside ``(0, 1)``, ``log_density`` returns
        the wrong shape, or no level has a finite, representable density.
    """
    if not callable(log_density):
        raise TypeError(f"log_density must be callable, got {type(log_density).__name__}")
    log_xi = positive(log_xi, "log_xi")
    tol = tolerance(tol)
    log_tol = np.log(tol)
    log_strong = np.log(min(tol, STRONG_TOL))
    ms = np.arange(-MAX_LEVELS, MAX_LEVELS + 1)
    with np.errstate(over="ignore", invalid="ignore"):
        values = np.asarray(log_density(ms), dtype=float)
        if values.ndim != 2 or values.shape[1] != ms.size:
            raise ValueError(
                f"log_density(m) must return shape (n_dirs, len(m)) = (n, {ms.size}), "
                f"got {values.shape}"
            )
        logP = np.max(values, axis=0)
        logS = logP + ms * log_xi
    finite = np.isfinite(logS) & (logP < LOG_DIVERGED)
    if not finite.any():
        raise ValueError("no level of this fixed point has a finite, representable density")
    top = int(np.argmax(np.where(finite, logS, -np.inf)))
    logS_max = logS[top]
    logP_max = np.max(np.where(finite, logP, -np.inf))

    keep_hi = finite & ((logP >= logP_max + log_strong) | (logS >= logS_max + log_strong))
    hi = top
    while hi + 1 < ms.size and keep_hi[hi + 1]:
        hi += 1
    lo = top
    while lo - 1 >= 0 and finite[lo - 1] and logS[lo - 1] >= logS_max + log_tol:
        lo -= 1
    return int(ms[lo]), int(ms[hi])


@dataclass(frozen=True)
class WindowSearch:
    """Where :func:`search_window` stopped, and the changes measured there.

    Attributes
    ----------
    m_lo, m_hi : int
        The last reference window.
    weak, strong : float
        How much the result moves when that window is extended at the weak
        (strong) end; NaN where that could not be told. Where the search
        stopped on the change of both ends at once (``both``), each is that
        change.
    tol : float
        The tolerance the search was run with.
    note : str
        Why the search stopped short of ``tol`` (empty otherwise).
    both : float
        The change when both ends are extended at once, where the search
        stopped on it (NaN otherwise).
    """

    m_lo: int
    m_hi: int
    weak: float
    strong: float
    tol: float
    note: str = ""
    both: float = math.nan

    @property
    def converged(self) -> bool:
        """Neither change exceeds ``tol`` (and both were told)."""
        return bool(self.weak <= self.tol and self.strong <= self.tol)


def search_window(
    change: Callable[[str, int, int], float],
    m_lo: int,
    m_hi: int,
    *,
    tol: float,
    weak_step: int,
    strong_step: int = 1,
    max_levels: int,
    move: tuple[str, ...] = ("weak", "strong"),
    combined: bool = False,
) -> WindowSearch:
    """Extend the ends of ``m_lo .. m_hi`` while extending them changes a result.

    ``change(end, lo, hi)`` says how much the result computed on ``lo..hi``
    moves when the window is extended at ``end`` (``"weak"``: to
    ``lo - weak_step``, ``"strong"``: to ``hi + strong_step``, ``"both"``:
    both at once), in the caller's measure; inf when the extension changes
    it qualitatively, NaN when it cannot be told (that end is then left as it
    is). The rule:

    0. with ``combined``, first extend both ends at once: if that changes
       nothing beyond ``tol``, neither end does (a weak and a strong change
       that cancel are not looked for) and the search stops there, one
       comparison instead of two;
    1. while the strong change exceeds ``tol``, move the strong end (strong
       levels are few and cheap: densities fall like ``p^(-2^m)``);
    2. then, if the weak change exceeds ``tol``, move the weak end and go
       back to 0;
    3. stop when neither exceeds ``tol``; or when the next reference would
       hold more than ``max_levels`` levels; or when the weak changes stop
       shrinking fast enough: with the last two, ``d1`` then ``d2``, shrinking
       by ``r = d2 / d1`` per step, ``tol`` is reached after
       ``log(tol / d2) / log r`` more steps, and ``r >= 1`` or more steps
       than ``max_levels`` allows means that the weak end does not converge
       in reach (the 12-fold ``j = 1`` slow modes: ``D`` grows by about the
       same amount per level on every window).

    Parameters
    ----------
    change : callable
        ``change(end, lo, hi) -> float`` (see above); it is called once per
        window and end, so it need not cache.
    m_lo, m_hi : int
        Starting window, ``m_lo <= m_hi``.
    tol : float
        Largest acceptable change, in ``(0, 1)``.
    weak_step, strong_step : int
        Levels added at each end per step (``>= 1``).
    max_levels : int
        Most levels of a reference window (``>= m_hi - m_lo + 1``).
    move : tuple of str
        The ends that may be moved (both by default); an end not named is
        measured on the last window only.
    combined : bool
        Try both ends at once first (step 0).

    Returns
    -------
    WindowSearch
        The last reference window and its two changes (measured there).

    Raises
    ------
    TypeError, ValueError
        For a ``change`` that is not callable, or bad ``tol``, steps or
        ``max_levels``.
    """
    if not callable(change):
        raise TypeError(f"change must be callable, got {type(change).__name__}")
    lo, hi = integer(m_lo, "m_lo"), integer(m_hi, "m_hi")
    tol = tolerance(tol)
    weak_step = integer(weak_step, "weak_step", lo=1)
    strong_step = integer(strong_step, "strong_step", lo=1)
    max_levels = integer(max_levels, "max_levels", lo=hi - lo + 1)
    for end in move:
        choice(end, "move", ("weak", "strong"))
    combined = boolean(combined, "combined")
    weak_changes: list[float] = []
    while True:
        if combined:
            both = change("both", lo, hi)
            if both <= tol:
                return WindowSearch(lo, hi, both, both, tol, both=both)
        strong = change("strong", lo, hi)
        if strong > tol and "strong" in move:
            if hi + strong_step - lo + 1 > max_levels:
                return WindowSearch(lo, hi, change("weak", lo, hi), strong, tol, _cap(max_levels))
            hi += strong_step
            continue
        weak = change("weak", lo, hi)
        if not weak > tol or "weak" not in move:
            return WindowSearch(lo, hi, weak, strong, tol)
        weak_changes.append(weak)
        if hi - lo + 1 + weak_step > max_levels:
            return WindowSearch(lo, hi, weak, strong, tol, _cap(max_levels))
        note = _stalled(weak_changes, hi - lo + 1, weak_step, tol, max_levels)
        if note:
            return WindowSearch(lo, hi, weak, strong, tol, note)
        lo -= weak_step


def _stalled(changes: list[float], n_levels: int, step: int, tol: float, max_levels: int) -> str:
    """Why moving the weak end further is futile (see :func:`search_window`), or ``""``."""
    if len(changes) < 2 or not all(math.isfinite(c) and c > 0 for c in changes[-2:]):
        return ""
    d1, d2 = changes[-2:]
    r = d2 / d1
    if r < 1 and n_levels + math.ceil(math.log(tol / d2) / math.log(r)) * step <= max_levels:
        return ""
    return (
        f"the weak-end change does not shrink fast enough: {d1:.3g} then {d2:.3g} for "
        f"{step} more levels, so no window within max_levels = {max_levels} would agree to "
        f"{tol:g}"
    )


def _cap(max_levels: int) -> str:
    return f"a larger window would exceed max_levels = {max_levels}"
