"""Convergence of a kernel in the window of strength levels, at both ends.

:func:`window_check` recomputes ``sigma_hat_zz(k, z)`` of a kernel on a sample
of its solved wavenumbers with the fixed point on an extended window (weak
levels added, docs/numerics.rst "Known numerical facts"; or strong ones) and
reports how far the normalised amplitudes and the transmitted fraction move.
:func:`window_changes` measures that change at each end of the kernel's
window, and (``search=True``) moves the strong end by the window policy of
:func:`fixedpoints.window.search_window` until it is within ``tol``
(docs/tolerances.rst, "Window policy"), all on the same sample.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fixedpoints.fixedpoint import FixedPoint
from fixedpoints.linear import Transport, transport
from fixedpoints.validate import boolean, instance, integer, tolerance
from fixedpoints.window import search_window
from response.bvp.loads import Load, make_load
from response.bvp.wavenumbers import WavenumberSolution, solve_wavenumbers
from response.util.values import optional
from response.util.workers import n_workers

from .result import Kernel

__all__ = ["WindowChanges", "WindowCheck", "window_changes", "window_check"]


@dataclass(frozen=True)
class WindowCheck:
    """How much a kernel moves when the window is extended.

    Attributes
    ----------
    window_error : float
        ``max |s_own - s_ext| / max |s_own|`` over the sample, each of the two
        ``sigma_hat_zz`` normalised by its ``k = 0`` mean over depth.
    transmitted_error : float
        ``|T_ext - T_own|`` of the transmitted fraction (NaN when the load
        injects no vertical force, so that no fraction exists).
    extended_window : tuple of int or None
        ``(m_lo, m_hi)`` of the extended window (None: nothing to extend).
    k_sample : tuple of float
        Wavenumbers compared (``k = 0`` and up to ``n_sample`` solved ones).
    transmitted_extended : float or None
        ``T_ext`` (None when nothing was recomputed).
    note : str or None
        Why nothing was recomputed.
    """

    window_error: float
    transmitted_error: float
    transmitted_extended: float | None = optional()
    extended_window: tuple[int, int] | None = None
    k_sample: tuple[float, ...] = ()
    note: str | None = optional()


def window_check(
    kernel: Kernel,
    extended_fixed_point: FixedPoint | None,
    *,
    n_sample: int = 8,
    rtol: float = 1e-8,
    workers: int | None = None,
) -> WindowCheck:
    """Compare ``kernel`` with the same slab on ``extended_fixed_point``'s window.

    Parameters
    ----------
    kernel : Kernel
        The kernel (its load, depths and solved wavenumbers are reused).
    extended_fixed_point : FixedPoint or None
        The same fixed point on a wider window; None for a fixed point with a
        single level (the 6-fold star), which has no truncation.
    n_sample : int
        Geometrically spaced solved wavenumbers compared besides ``k = 0``.
    rtol : float
        Residual tolerance of the slab solutions.
    workers : int, optional
        Threads (see :func:`response.bvp.wavenumbers.solve_wavenumbers`).

    Returns
    -------
    WindowCheck

    Raises
    ------
    TypeError, ValueError
        For a ``kernel`` that is no :class:`~response.Kernel`, an
        ``extended_fixed_point`` of another family or whose window does not
        contain the kernel's, or bad ``n_sample``, ``rtol``, ``workers``.
    """
    if not all(hasattr(kernel, a) for a in ("spectrum", "fixed_point", "load", "normalised")):
        raise TypeError(f"kernel must be a response.Kernel, got {type(kernel).__name__}")
    n_sample = integer(n_sample, "n_sample", lo=1)
    rtol = tolerance(rtol, "rtol")
    workers = n_workers(workers)
    if extended_fixed_point is None:
        if kernel.fixed_point.star.level_shift:
            raise ValueError(
                "extended_fixed_point may be None only for the 6-fold model (a single level); "
                f"{kernel.fixed_point.label} needs the same fixed point on a wider window"
            )
        return WindowCheck(0.0, 0.0, note="6-fold: a single level, no truncation")
    K, ext = kernel, instance(extended_fixed_point, "extended_fixed_point", FixedPoint)
    own = K.fixed_point
    if (ext.label, ext.star) != (own.label, own.star) or not (
        ext.m[0] <= own.m[0] and ext.m[-1] >= own.m[-1]
    ):
        raise ValueError(
            f"extended_fixed_point must be {own.label} on a window containing m = "
            f"{own.m[0]}..{own.m[-1]}, got {ext.label} on m = {ext.m[0]}..{ext.m[-1]}"
        )
    idx = _sample(K, n_sample)
    s_own = _normalised(K, K.spectrum.sigma_zz[idx])
    spec, ld = _solve(K, ext, idx, rtol, workers)
    t_ext = (
        float(spec.sigma_zz[0].real.mean() / ld.injected_force[1])
        if np.isfinite(K.transmitted)
        else np.nan
    )
    return WindowCheck(
        window_error=_change(s_own, _normalised(K, spec.sigma_zz)),
        transmitted_error=abs(t_ext - K.transmitted),
        transmitted_extended=t_ext,
        extended_window=(int(ext.m[0]), int(ext.m[-1])),
        k_sample=tuple(K.k[idx].tolist()),
    )


@dataclass(frozen=True)
class WindowChanges:
    """How much a kernel moves at each end of its window (see :func:`window_changes`).

    Attributes
    ----------
    window : (int, int)
        ``(m_lo, m_hi)`` the changes are measured for: the kernel's own, or
        the one the search chose.
    weak : float
        ``max |s - s_ext| / max |s|`` over the sample (``s`` the normalised
        ``sigma_hat_zz``) when ``weak_levels`` weak levels are added to
        ``window`` (the measure of :func:`window_check`); 0 for the 6-fold
        model.
    strong : float
        The bound ``max_z (1/pi) integral_0^inf |s - s_ext| dk / max_x |sigma_zz|``
        on the change of the profiles (triangle inequality on
        ``sigma(x) = (1/pi) integral_0^inf Re(s(k) e^{ikx}) dk``; trapezoid rule
        on the sample, ``max_x |sigma_zz|`` the kernel's own peak at each
        depth) when ``strong_levels`` strong levels are added; 0 for the
        6-fold model.
    weak_levels, strong_levels : int
        Levels added at each end for the comparison.
    k_sample : tuple of float
        The wavenumbers compared (``k = 0`` and up to ``n_sample`` solved ones).
    note : str
        Why the search stopped short of ``tol`` (empty otherwise).
    """

    window: tuple[int, int]
    weak: float
    strong: float
    weak_levels: int = 0
    strong_levels: int = 0
    k_sample: tuple[float, ...] = ()
    note: str = ""


def window_changes(
    kernel: Kernel,
    tol: float,
    *,
    weak_levels: int,
    strong_levels: int = 1,
    search: bool = False,
    max_levels: int = 64,
    n_sample: int = 8,
    rtol: float = 1e-8,
    workers: int | None = None,
    weak_fixed: bool = False,
) -> WindowChanges:
    """The change of ``kernel`` at both ends of its window, or the window that meets ``tol``.

    The kernel's normalised ``sigma_hat_zz`` on a sample of its solved
    wavenumbers (as :func:`window_check`) is compared with the same slab on
    the window extended by ``weak_levels`` weak levels and by
    ``strong_levels`` strong ones. The two ends are measured differently
    because their changes are shaped differently: the weak-end change sits
    at the smallest ``k``, where the largest change of ``sigma_hat_zz``
    matches that of the profiles (the 8-fold ``j = 1`` member at ``p = 10``,
    ``m_lo = -6``, depth 10: ``1.9e-3`` against ``1.7e-3``); the strong-end
    change spreads over a band of ``k`` and adds up in ``x`` (``p = 30``,
    ``m_hi = 2``, depth 100: largest change ``2.7e-4``, profiles ``3.8e-4``),
    so it is bounded by its integral over ``k`` instead (``4.8e-4`` on the
    sample, ``4.5e-4`` on every solved ``k``).

    With ``search``, the strong end is moved by
    :func:`fixedpoints.window.search_window` (one level at a time, while
    its change exceeds ``tol``), every window solved on the same sample
    only; the weak end is measured on the window found, not moved: moving it
    takes two more sample solves on windows 10 and 20 levels deeper before
    anything is known (for the 12-fold ``j = 1`` kernel of
    ``benchmarks/api_defaults.py``, 2.9 times its run time), and a weak end
    that fails ``tol`` is, where measured, a family that does not converge
    in the window (that kernel: a change of ``4.0e-2``, then ``9.4e-3`` 10
    levels deeper, which would need more than 64 levels); ``note`` says when
    the strong end stopped at ``max_levels``.

    Parameters
    ----------
    kernel : Kernel
        The kernel, on the window the search starts from.
    tol : float
        Largest acceptable change, in ``(0, 1)``.
    weak_levels, strong_levels : int, keyword-only
        Levels added at each end per comparison (``>= 1``).
    search : bool, keyword-only
        Move the strong end until its change is within ``tol`` (default:
        only measure both).
    max_levels : int, keyword-only
        Most levels of a window the search adopts.
    n_sample, rtol, workers : keyword-only
        As in :func:`window_check`.
    weak_fixed : bool, keyword-only
        The weak end is the model's own (a weak-chain cutoff,
        :mod:`fixedpoints.cutoff`), no truncation: it is not compared and
        ``weak`` is 0.

    Returns
    -------
    WindowChanges
    """
    if not all(hasattr(kernel, a) for a in ("spectrum", "fixed_point", "load", "normalised")):
        raise TypeError(f"kernel must be a response.Kernel, got {type(kernel).__name__}")
    K, fp = kernel, kernel.fixed_point
    tol = tolerance(tol)
    weak_levels = integer(weak_levels, "weak_levels", lo=1)
    strong_levels = integer(strong_levels, "strong_levels", lo=1)
    n_sample = integer(n_sample, "n_sample", lo=1)
    rtol = tolerance(rtol, "rtol")
    workers = n_workers(workers)
    weak_fixed = boolean(weak_fixed, "weak_fixed")
    if not fp.star.level_shift:
        return WindowChanges((0, 0), 0.0, 0.0)
    lo0, hi0 = int(fp.m[0]), int(fp.m[-1])
    idx = _sample(K, n_sample)
    cache = {(lo0, hi0): _normalised(K, K.spectrum.sigma_zz[idx])}

    def sampled(lo: int, hi: int) -> np.ndarray:
        if (lo, hi) not in cache:
            spec, _ = _solve(K, fp.with_window(lo, hi), idx, rtol, workers)
            cache[lo, hi] = _normalised(K, spec.sigma_zz)
        return cache[lo, hi]

    k, peak = K.k[idx], np.max(np.abs(K.sigma_zz), axis=1)

    def change(end: str, lo: int, hi: int) -> float:
        if end == "weak":
            if weak_fixed:
                return 0.0
            return _change(sampled(lo, hi), sampled(lo - weak_levels, hi))
        diff = np.abs(sampled(lo, hi) - sampled(lo, hi + strong_levels))
        return float(np.max(np.trapezoid(diff, k, axis=0) / np.pi / peak))

    lo, hi, note = lo0, hi0, ""
    if search:
        found = search_window(
            change,
            lo0,
            hi0,
            tol=tol,
            weak_step=weak_levels,
            strong_step=strong_levels,
            max_levels=max(max_levels, hi0 - lo0 + 1),
            move=("strong",),
        )
        lo, hi, note = found.m_lo, found.m_hi, found.note
    return WindowChanges(
        window=(lo, hi),
        weak=change("weak", lo, hi),
        strong=change("strong", lo, hi),
        weak_levels=weak_levels,
        strong_levels=strong_levels,
        k_sample=tuple(K.k[idx].tolist()),
        note=note,
    )


def _sample(K: Kernel, n_sample: int) -> np.ndarray:
    """``k = 0`` and up to ``n_sample`` geometrically spaced solved wavenumbers of ``K``."""
    solved = np.flatnonzero(K.spectrum.methods != "skipped")
    picks = np.unique(np.geomspace(1, max(solved.size - 1, 1), n_sample).astype(int))
    return np.unique(np.concatenate([[0], solved[picks]]))


def _solve(
    K: Kernel, fp: FixedPoint, idx: np.ndarray, rtol: float, workers: int
) -> tuple[WavenumberSolution, Load]:
    """The slab of ``K`` on ``fp``'s window, solved at the wavenumbers ``K.k[idx]``, and its
    load (``K``'s on the wider operator)."""
    T = transport(fp)
    ld = _same_load(K.load, transport(K.fixed_point), T)
    return solve_wavenumbers(T, ld, K.k[idx], K.z, K.depth, rtol=rtol, workers=workers), ld


def _normalised(K: Kernel, sigma_zz: np.ndarray) -> np.ndarray:
    """``sigma_hat_zz`` divided by its ``k = 0`` mean over depth (when ``K`` is normalised)."""
    return sigma_zz / (sigma_zz[0].real.mean() if K.normalised else 1.0)


def _change(ref: np.ndarray, other: np.ndarray) -> float:
    """``max |ref - other| / max |ref|``."""
    return float(np.max(np.abs(ref - other)) / np.max(np.abs(ref)))


def _same_load(load: Load, own: Transport, T: Transport) -> Load:
    """``load`` on the extended operator ``T``: the same chains, levels and footprint."""
    if load.kind != "custom":
        return make_load(T, load.kind, w0=load.w0, level=load.level, angle=load.angle)
    fp, ext = own.fixed_point, T.fixed_point
    full = np.zeros(fp.star.n_dirs * fp.n_levels)
    full[own.active[own.down]] = load.g
    wide = np.zeros((ext.star.n_dirs, ext.n_levels))
    shift = int(fp.m[0] - ext.m[0])
    wide[:, shift : shift + fp.n_levels] = full.reshape(fp.star.n_dirs, fp.n_levels)
    return make_load(T, wide, w0=load.w0)
