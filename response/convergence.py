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
from fixedpoints.linear import transport

from .kernel import Kernel
from .loads import make_load
from .values import optional
from .wavenumbers import solve_wavenumbers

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
        ``|T_ext - T_own|`` of the transmitted fraction.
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
        Threads (see :func:`response.wavenumbers.solve_wavenumbers`).

    Returns
    -------
    WindowCheck
    """
    if extended_fixed_point is None:
        return WindowCheck(0.0, 0.0, note="6-fold: a single level, no truncation")
    K, ext = kernel, extended_fixed_point
    T = transport(ext)
    ld = make_load(T, K.load.kind, w0=K.load.w0, level=K.load.level, angle=K.load.angle)
    solved = np.flatnonzero(K.spectrum.methods != "skipped")
    picks = np.unique(np.geomspace(1, max(solved.size - 1, 1), n_sample).astype(int))
    idx = np.unique(np.concatenate([[0], solved[picks]]))
    spec = solve_wavenumbers(T, ld, K.k[idx], K.z, K.depth, rtol=rtol, workers=workers)
    own_scale = K.spectrum.sigma_zz[0].real.mean()
    ext_scale = spec.sigma_zz[0].real.mean()
    own = K.spectrum.sigma_zz[idx] / own_scale
    new = spec.sigma_zz / ext_scale
    t_ext = float(ext_scale / ld.injected_force[1])
    return WindowCheck(
        window_error=float(np.max(np.abs(own - new)) / np.max(np.abs(own))),
        transmitted_error=abs(t_ext - K.transmitted),
        transmitted_extended=t_ext,
        extended_window=(int(ext.m[0]), int(ext.m[-1])),
        k_sample=tuple(K.k[idx].tolist()),
    )
