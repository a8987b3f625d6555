"""Convergence of a kernel in the window of strength levels.

:func:`window_check` recomputes ``sigma_hat_zz(k, z)`` of a kernel on a sample
of its solved wavenumbers with the fixed point on an extended window (weak
levels added, docs/numerics.rst "Known numerical facts") and reports how far the
normalised amplitudes and the transmitted fraction move.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fixedpoints.fixedpoint import FixedPoint
from fixedpoints.linear import Transport, transport
from fixedpoints.validate import instance, integer, tolerance
from response.bvp.loads import Load, make_load
from response.bvp.wavenumbers import solve_wavenumbers
from response.util.values import optional
from response.util.workers import n_workers

from .result import Kernel

__all__ = ["WindowCheck", "window_check"]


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
    T = transport(ext)
    ld = _same_load(K.load, transport(own), T)
    solved = np.flatnonzero(K.spectrum.methods != "skipped")
    picks = np.unique(np.geomspace(1, max(solved.size - 1, 1), n_sample).astype(int))
    idx = np.unique(np.concatenate([[0], solved[picks]]))
    spec = solve_wavenumbers(T, ld, K.k[idx], K.z, K.depth, rtol=rtol, workers=workers)
    own_scale = K.spectrum.sigma_zz[0].real.mean() if K.normalised else 1.0
    ext_scale = spec.sigma_zz[0].real.mean() if K.normalised else 1.0
    s_own = K.spectrum.sigma_zz[idx] / own_scale
    s_new = spec.sigma_zz / ext_scale
    t_ext = (
        float(spec.sigma_zz[0].real.mean() / ld.injected_force[1])
        if np.isfinite(K.transmitted)
        else np.nan
    )
    return WindowCheck(
        window_error=float(np.max(np.abs(s_own - s_new)) / np.max(np.abs(s_own))),
        transmitted_error=abs(t_ext - K.transmitted),
        transmitted_extended=t_ext,
        extended_window=(int(ext.m[0]), int(ext.m[-1])),
        k_sample=tuple(K.k[idx].tolist()),
    )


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
