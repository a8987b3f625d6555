"""Convergence of a kernel in the window of strength levels, at both ends.

:func:`window_changes` recomputes ``sigma_hat_zz(k, z)`` of a kernel on a
sample of its solved wavenumbers with the fixed point on the window extended
at each end (weak levels added, docs/numerics.rst "Known numerical facts";
and strong ones), reports how far the normalised amplitudes and the
transmitted fraction move, and (``search=True``) moves the strong end by the
window policy of :func:`fixedpoints.window.search_window` until it is within
``tol`` (docs/tolerances.rst, "Window policy"), all on the same sample. It is
the one window check of a kernel: :func:`response.kernel` runs it by default
(``check_window=True``), the report through :func:`response.kernel`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fixedpoints.fixedpoint import FixedPoint
from fixedpoints.linear import Transport, transport
from fixedpoints.validate import boolean, integer, tolerance
from fixedpoints.window import search_window
from response.bvp.loads import Load, make_load
from response.bvp.wavenumbers import WavenumberSolution, solve_wavenumbers
from response.util.workers import n_workers

from .result import Kernel

__all__ = ["WindowChanges", "window_changes"]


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
        ``window``; 0 for the 6-fold model and a fixed weak end
        (``weak_fixed``).
    strong : float
        The bound ``max_z (1/pi) integral_0^inf |s - s_ext| dk / max_x |sigma_zz|``
        on the change of the profiles (triangle inequality on
        ``sigma(x) = (1/pi) integral_0^inf Re(s(k) e^{ikx}) dk``; trapezoid rule
        on the sample, ``max_x |sigma_zz|`` the kernel's own peak at each
        depth) when ``strong_levels`` strong levels are added; 0 for the
        6-fold model.
    transmitted_weak, transmitted_strong : float
        ``|T_ext - T|`` of the transmitted fraction ``T`` (``k = 0``:
        ``mean_z sigma_hat_zz(0, z)`` over the injected vertical force) when
        the weak, the strong levels are added (NaN when the load injects no
        vertical force, so that no fraction exists; 0 where ``weak``,
        ``strong`` is 0 by construction).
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
    transmitted_weak: float = 0.0
    transmitted_strong: float = 0.0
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
    wavenumbers (``k = 0`` and ``n_sample`` geometrically spaced ones), each
    divided by its ``k = 0`` mean over depth, is compared with the same slab on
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
    n_sample : int, keyword-only
        Geometrically spaced solved wavenumbers compared besides ``k = 0``.
    rtol : float, keyword-only
        Residual tolerance of the slab solutions.
    workers : int, keyword-only
        Threads (see :func:`response.bvp.wavenumbers.solve_wavenumbers`).
    weak_fixed : bool, keyword-only
        The weak end is the model's own (a weak-chain cutoff,
        :mod:`fixedpoints.cutoff`), no truncation: it is not compared and
        ``weak`` is 0.

    Returns
    -------
    WindowChanges

    Raises
    ------
    TypeError, ValueError
        For a ``kernel`` that is no :class:`~response.Kernel`, or bad ``tol``,
        ``weak_levels``, ``strong_levels``, ``search``, ``max_levels``,
        ``n_sample``, ``rtol``, ``workers``, ``weak_fixed``.
    """
    if not all(hasattr(kernel, a) for a in ("spectrum", "fixed_point", "load", "normalised")):
        raise TypeError(f"kernel must be a response.Kernel, got {type(kernel).__name__}")
    K, fp = kernel, kernel.fixed_point
    tol = tolerance(tol)
    weak_levels = integer(weak_levels, "weak_levels", lo=1)
    strong_levels = integer(strong_levels, "strong_levels", lo=1)
    search = boolean(search, "search")
    max_levels = integer(max_levels, "max_levels", lo=1)
    n_sample = integer(n_sample, "n_sample", lo=1)
    rtol = tolerance(rtol, "rtol")
    workers = n_workers(workers)
    weak_fixed = boolean(weak_fixed, "weak_fixed")
    if not fp.star.level_shift:
        return WindowChanges((0, 0), 0.0, 0.0)
    lo0, hi0 = int(fp.m[0]), int(fp.m[-1])
    idx = _sample(K, n_sample)
    has_fraction = bool(np.isfinite(K.transmitted))
    cache = {(lo0, hi0): (_normalised(K, K.spectrum.sigma_zz[idx]), K.transmitted)}

    def solved(lo: int, hi: int) -> tuple[np.ndarray, float]:
        """The normalised sample and the transmitted fraction on the window ``lo..hi``."""
        if (lo, hi) not in cache:
            spec, ld = _solve(K, fp.with_window(lo, hi), idx, rtol, workers)
            t = spec.sigma_zz[0].real.mean() / ld.injected_force[1] if has_fraction else np.nan
            cache[lo, hi] = (_normalised(K, spec.sigma_zz), float(t))
        return cache[lo, hi]

    def sampled(lo: int, hi: int) -> np.ndarray:
        return solved(lo, hi)[0]

    def extended(end: str, lo: int, hi: int) -> tuple[int, int]:
        return (lo - weak_levels, hi) if end == "weak" else (lo, hi + strong_levels)

    k, peak = K.k[idx], np.max(np.abs(K.sigma_zz), axis=1)

    def change(end: str, lo: int, hi: int) -> float:
        if end == "weak":
            if weak_fixed:
                return 0.0
            return _change(sampled(lo, hi), sampled(*extended(end, lo, hi)))
        diff = np.abs(sampled(lo, hi) - sampled(*extended(end, lo, hi)))
        return float(np.max(np.trapezoid(diff, k, axis=0) / np.pi / peak))

    def transmitted_change(end: str, lo: int, hi: int) -> float:
        if end == "weak" and weak_fixed:
            return 0.0
        return abs(solved(*extended(end, lo, hi))[1] - solved(lo, hi)[1])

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
        transmitted_weak=transmitted_change("weak", lo, hi),
        transmitted_strong=transmitted_change("strong", lo, hi),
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
