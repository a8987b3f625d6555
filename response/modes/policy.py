"""Which windows of strength levels the slow modes are computed on, and checked against.

Both ends of a window are truncations: the weak end ``m_lo`` drops levels
whose stress ``f_m max_n P`` is small, the strong end ``m_hi`` levels whose
densities are small (docs/tolerances.rst, "Window policy"). Either can
change the slow modes: cutting the strong end of the 8-fold ``j = 1``
member at ``p = 30`` at ``m_hi = 2`` instead of 3 leaves 4 zero modes of
``M(0)`` instead of 6, and the weak end of the 12-fold ``j = 1`` member
moves ``D`` at every depth tried. So every window is checked at both ends,
by comparing its modes (:func:`response.modes.windows.compare_windows`)
with those of the window extended by ``extend`` weak levels and by
``strong`` strong levels:

* :func:`given_windows` (``slow_modes(window="given")``): the fixed point's
  own window against each extension asked for;
* :func:`converged_window` (``window="converge"``, the default): from the
  window that ``tol = 1e-4`` picks, the search of
  :func:`fixedpoints.window.search_window`: compare first with the window
  extended at both ends at once (where that changes nothing, neither end
  does: one analysis instead of two, so that the check of the strong end
  costs one level more of the one analysis the weak end needed alone);
  otherwise extend the strong end while its extension changes the modes
  (cheap: one level at a time), then the weak end while its extension does
  (``extend`` levels at a time), and again until neither does. A window
  whose slow eigenvalues are not separated from the fast ones
  (:class:`response.modes.branches.SeparationError`)
  counts as changed by any extension that separates them. The search stops
  at ``max_levels`` levels, or as soon as the changes at the weak end stop
  shrinking fast enough to fall below ``rtol`` within ``max_levels``: the
  modes are then flagged, with the drift measured, rather than equated with
  any one window.

With a weak-chain cutoff (``slow_modes(cutoff=f_min)``, :mod:`fixedpoints.cutoff`)
the weak end is part of the model, not a truncation: it is set by the cutoff,
never moved or compared, and both policies check (and ``converged_window``
moves) the strong end only.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from fixedpoints.cutoff import with_cutoff
from fixedpoints.fixedpoint import FixedPoint
from fixedpoints.window import search_window

from .branches import SeparationError
from .records import SlowModes
from .windows import END_NAMES, Window, analyse, compare_windows

__all__ = [
    "DEFAULT_EXTEND",
    "MAX_SLOW_LEVELS",
    "START_TOL",
    "Search",
    "converged_window",
    "given_windows",
]

#: Starting window of ``slow_modes(window="converge")``: the one this stress tolerance picks.
START_TOL = 1e-4

#: Most levels of a reference window of ``slow_modes(window="converge")``.
MAX_SLOW_LEVELS = 64

#: Default weak step of ``slow_modes``: odd, so that every comparison changes the parity of
#: ``m_lo``. The 12-fold families with ``|zeta_j| = 1`` (``j = 2, 4, 8, 10``) depend on it:
#: for ``j = 4`` at ``p = 1.2`` the windows ``m_lo = -36, -46, -56`` agree to ``1.3e-3`` in
#: ``c`` (``c = 0.086, 0.169``) and ``-53, -63`` among themselves (``c = 0.121, 0.135``),
#: so that steps of 10 called the mode converged on either parity; steps of 11 see the
#: change (0.07 per step, not shrinking) and flag it. Members that do not depend on the
#: parity give the same modes (8-fold ``j = 1`` at ``p = 10``, the 12-fold isotropic point,
#: the 16-fold ``j = 1`` member at ``K = 0.5``: the same ``c`` to 1e-5).
DEFAULT_EXTEND = 11


@dataclass(frozen=True)
class Search:
    """The slow modes a window policy settled on, and why it stopped where it did.

    Attributes
    ----------
    modes : SlowModes
        On the reference window, compared with its extensions.
    note : str
        Why an end is not converged beyond what the modes show (the search
        stopped at ``max_levels``, the weak-end changes do not shrink, an
        extension could not be analysed); empty otherwise.
    """

    modes: SlowModes
    note: str = ""


def given_windows(
    fixed_point: FixedPoint,
    ks: np.ndarray,
    load: str | np.ndarray,
    extend: Sequence[int],
    strong: Sequence[int],
    rtol: float,
    rank_rtol: float,
    solver: str,
    cutoff: float | None = None,
) -> Search:
    """``slow_modes(window="given")``: the own window against each weak and strong extension.

    An extension whose slow eigenvalues are not separated leaves its end
    unchecked (named in ``note``); a failing own window raises. With a
    ``cutoff`` the own window starts at the cutoff's level and is compared at
    the strong end only.
    """
    fixed = ("weak",) if cutoff is not None else ()
    if fixed:
        fixed_point = with_cutoff(fixed_point, cutoff, int(fixed_point.m[-1]))
    own = analyse(fixed_point, ks, rank_rtol, solver)
    wins, ends, unchecked, notes = [own], [], [], []
    if fixed_point.star.level_shift:
        lo, hi = int(fixed_point.m[0]), int(fixed_point.m[-1])
        for end, steps in zip(END_NAMES, (extend, strong), strict=True):
            if end in fixed:
                continue
            for e in steps:  # each >= 1: checked by slow_modes
                ext = _extended(fixed_point, lo, hi, end, int(e))
                try:
                    wins.append(analyse(ext, ks, rank_rtol, solver))
                    ends.append(end)
                except SeparationError as exc:
                    unchecked.append(end)
                    notes.append(f"m = {ext.m[0]}..{ext.m[-1]} could not be analysed: {exc}")
    S = compare_windows(wins, ends, ks, load, rtol, unchecked=unchecked, fixed=fixed)
    return Search(S, "; ".join(notes))


def converged_window(
    fixed_point: FixedPoint,
    ks: np.ndarray,
    load: str | np.ndarray,
    extend: int,
    strong: int,
    rtol: float,
    rank_rtol: float,
    max_levels: int,
    solver: str,
    cutoff: float | None = None,
) -> Search:
    """``slow_modes(window="converge")``: extend each end while its extension changes the modes.

    The search is :func:`fixedpoints.window.search_window` with the change
    at an end the largest ``SlowMode.changes`` there (``rtol`` its
    tolerance; modes that no window resolves on the ladder are left out,
    they stay flagged as unresolved): inf where only the extension separates the slow
    eigenvalues, NaN where the extension does not (the end is then left
    unchecked). Where neither extension of a failing window separates them,
    both ends are moved. With a ``cutoff`` the weak end is the cutoff's
    level: the search moves the strong end only (``move=("strong",)``) and
    the weak end is neither moved nor compared.

    Raises
    ------
    ValueError
        If ``max_levels`` is below the size of the starting window (nothing
        could be compared within it).
    SeparationError
        If no window up to ``max_levels`` separates the slow eigenvalues.
    """
    start = fixed_point.windowed(START_TOL)
    fixed = ("weak",) if cutoff is not None else ()
    if fixed:
        start = with_cutoff(fixed_point, cutoff, int(start.m[-1]))
    if start.n_levels > max_levels:
        raise ValueError(
            f"max_levels must be at least the {start.n_levels} levels of the starting window "
            f"m = {start.m[0]}..{start.m[-1]} (the one tol = {START_TOL:g} picks"
            + (f", from the cutoff {cutoff:g} up" if fixed else "")
            + f"), got max_levels = {max_levels}"
        )
    cache: dict[tuple[int, int], Window | SeparationError] = {}

    def window(lo: int, hi: int) -> Window | SeparationError:
        if (lo, hi) not in cache:
            try:
                cache[lo, hi] = analyse(fixed_point.with_window(lo, hi), ks, rank_rtol, solver)
            except SeparationError as exc:
                cache[lo, hi] = exc
        return cache[lo, hi]

    def change(end: str, lo: int, hi: int) -> float:
        if end in fixed:
            return 0.0  # the model's own end: nothing to compare
        ref, ext = window(lo, hi), window(*_ends(lo, hi, end, extend, strong))
        if isinstance(ref, SeparationError) or isinstance(ext, SeparationError):
            return np.inf if isinstance(ext, Window) else np.nan
        S = compare_windows([ref, ext], [end], ks, load, rtol, amplitudes=False)
        told = [max(m.changes) if end == "both" else m.changes[END_NAMES.index(end)] for m in S]
        told = [c for c in told if not np.isnan(c)]  # modes no window resolves tell nothing
        return max(told) if told else (np.nan if len(S) else 0.0)

    lo, hi = int(start.m[0]), int(start.m[-1])
    while True:
        found = search_window(
            change,
            lo,
            hi,
            tol=rtol,
            weak_step=extend,
            strong_step=strong,
            max_levels=max_levels,
            move=("strong",) if fixed else ("weak", "strong"),
            combined=not fixed,
        )
        lo, hi = found.m_lo, found.m_hi
        ref = window(lo, hi)
        if isinstance(ref, Window):
            break
        if found.note or fixed or hi - lo + 1 + extend + strong > max_levels:
            raise SeparationError(
                f"{fixed_point.label}: no window up to max_levels = {max_levels} levels "
                + ("with the cutoff's weak end " if fixed else "")
                + f"separates the slow eigenvalues (last m = {lo}..{hi}): {ref}"
            )
        lo, hi = lo - extend, hi + strong  # no extension separates them: widen both
    wins, ends, unchecked, notes = [ref], [], [], [found.note] if found.note else []
    for end in ("both",) if np.isfinite(found.both) else END_NAMES:
        if end in fixed:
            continue
        ext = window(*_ends(lo, hi, end, extend, strong))
        if isinstance(ext, SeparationError):
            unchecked.append(end)
            notes.append(f"the {end} extension could not be analysed: {ext}")
        else:
            wins.append(ext)
            ends.append(end)
    S = compare_windows(wins, ends, ks, load, rtol, unchecked=unchecked, fixed=fixed)
    return Search(S, "; ".join(notes))


def _ends(lo: int, hi: int, end: str, extend: int, strong: int) -> tuple[int, int]:
    """The window ``lo..hi`` extended at ``end`` (``"weak"``, ``"strong"``, ``"both"``)."""
    return (
        lo - (extend if end in ("weak", "both") else 0),
        hi + (strong if end in ("strong", "both") else 0),
    )


def _extended(fp: FixedPoint, lo: int, hi: int, end: str, levels: int) -> FixedPoint:
    """``fp`` on ``lo..hi`` with ``levels`` more levels at ``end``."""
    return fp.with_window(*_ends(lo, hi, end, levels, levels))
