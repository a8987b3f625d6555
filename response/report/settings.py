"""Numerical and physical settings of a report, and the default and quick presets.

Grids from the tolerance ``tol`` (relative, on ``sigma_zz``). By default
(``grids="per-depth"``) every depth gets its own wavenumber grid, refined
until its k-truncation and periodic-images estimates are below ``tol``
(:class:`response.kernels.grids.PerDepthGrid`), with the x-spacing at most
``dx_max``. With ``grids="uniform"`` one grid serves all depths
(:class:`response.kernels.grids.UniformGrid`): the footprint
``phi_hat(k) = exp(-k^2 w0^2 / 2)`` falls below ``tol`` at
``k_tol = sqrt(2 ln(1/tol)) / w0``, so ``dx = min(pi / k_tol, dx_max)`` keeps
the aliasing error below ``tol``; the period is
``period_factor * max(1, |c|) * max(z_max, 2 w0, 2)`` (``n_x`` rounded up to
a power of two), ``c`` the fastest converged top-controlled hyperbolic
direction within the steepest downward chain. It is doubled (at most
``max_doublings`` times, default 0, never for elliptic kernels) while the
periodic-images estimate exceeds ``tol``. The per-depth grids converge where
the uniform one does not (the 8-fold isotropic kernel carries a third of its
force beyond 375 lambda at every depth from z = 5 on, and needs a period of
8192 lambda) and solve fewer wavenumbers in all.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np

__all__ = ["Settings", "default_settings", "quick_settings"]


@dataclass(frozen=True)
class Settings:
    """Numerical and physical settings of a report (lengths in units of ``lambda``).

    Attributes
    ----------
    p : float
        Default ``p`` of the 4N-fold families.
    tol : float
        Target relative accuracy of ``sigma_zz``: the fixed-point window
        (``tol=`` of the constructors), the aliasing bound that fixes ``dx``,
        the periodic-images bound and the convergence flags.
    depth : float
        Slab thickness ``d``.
    depths : tuple of float
        Depths of the profile and collapse plots (each ``<= depth``).
    n_z : int
        Depths of the uniform part of the heat-map grid (``d/n_z .. d``).
    n_fit : int
        Geometrically spaced depths added for the log-log peak fits.
    z_min : float
        Shallowest depth reported.
    load : str
        ``"needle"``, ``"tilted"`` or ``"proportional"``.
    w0 : float
        Gaussian footprint width (standard deviation).
    angle : float
        Tilt of a tilted load (radians).
    level : int or None
        Strength level ``m`` of a needle/tilted load (default: most stress).
    cutoff : float or None
        The weak-chain cutoff ``f_min`` (units of ``f0``) of the 4N-fold
        families (:mod:`fixedpoints.cutoff`): their windows keep the levels
        ``f_m = xi^m >= f_min`` up to the strong end ``tol`` picks, and the
        weak end is part of the model, not a truncation (passed as ``cutoff=``
        to :func:`response.slow_modes` and :func:`response.kernel`). None
        (default): the weak end is chosen from ``tol``. The 6-fold families,
        which have a single level, ignore it.
    dx_max : float
        Largest x-spacing (so shallow profiles are drawn smoothly).
    workers : int or None
        Threads for the wavenumber solves and FFTs (None: one per usable
        CPU, at most 8; see :func:`response.kernel`).
    grids : {"per-depth", "uniform"}
        One adaptively refined wavenumber grid per depth (default), or one
        grid for all depths (see the module notes).
    period_factor : float
        Uniform grids: period at least ``period_factor * max(1, |c|) * depth``.
    max_doublings : int
        Uniform grids: period doublings allowed while the images estimate
        exceeds ``tol``.
    extend : int
        Weak levels added for the convergence-in-the-window checks of the
        slow modes and the neutral counts. The kernel's is
        :func:`response.kernel`'s own, at both ends (``WINDOW_EXTEND = 10``
        weak levels, ``WINDOW_STRONG = 1`` strong one; docs/tolerances.rst,
        "Window policy").
    slow_rtol : float
        Agreement between windows required of slow modes (``c`` absolute,
        ``D``/``b`` relative).
    fit_from : float
        Peak fits use depths ``z >= fit_from * depth``.
    rel_prominence : float
        Smallest peak prominence, relative to the profile maximum.
    quick : bool
        Reduced sizes (for tests).
    dpi : int
        Resolution of the figures.
    """

    p: float = 10.0
    tol: float = 1e-4
    depth: float = 100.0
    depths: tuple[float, ...] = (5.0, 10.0, 20.0, 50.0, 100.0)
    n_z: int = 30
    n_fit: int = 12
    z_min: float = 1.0
    load: str = "needle"
    w0: float = 1.0
    angle: float = 0.0
    level: int | None = None
    cutoff: float | None = None
    dx_max: float = 0.75
    grids: str = "per-depth"
    workers: int | None = None
    period_factor: float = 4.0
    max_doublings: int = 0
    extend: int = 10
    slow_rtol: float = 1e-3
    fit_from: float = 0.1
    rel_prominence: float = 1e-2
    quick: bool = False
    dpi: int = 110

    def z_grid(self) -> np.ndarray:
        """Reporting depths: uniform ``d/n_z .. d``, geometric ``z_min .. d``, and ``depths``."""
        d = float(self.depth)
        lo = min(self.z_min, d)
        z = np.concatenate(
            [
                np.linspace(d / self.n_z, d, self.n_z),
                np.geomspace(lo, d, self.n_fit),
                np.asarray(self.depths, dtype=float),
            ]
        )
        z = np.unique(np.round(z, 9))
        return z[(z > 0) & (z <= d)]

    def dx(self) -> float:
        """x-spacing: the aliasing bound ``pi w0 / sqrt(2 ln(1/tol))``, at most ``dx_max``."""
        bound = math.pi * self.w0 / math.sqrt(2.0 * math.log(1.0 / self.tol)) if self.w0 else np.inf
        return float(min(bound, self.dx_max, self.z_grid()[0] / 2 if not self.w0 else np.inf))

    def to_dict(self) -> dict[str, Any]:
        """Plain values, with the grid's ``z_grid`` and ``dx``; ``cutoff`` only where set."""
        out = asdict(self)
        if self.cutoff is None:  # no cutoff: the settings of the runs before it, unchanged
            del out["cutoff"]
        out["depths"] = list(self.depths)
        out["z_grid"] = self.z_grid().tolist()
        out["dx"] = self.dx()
        return out


def default_settings(**changes: Any) -> Settings:
    """The default report's settings, with ``changes`` applied."""
    return replace(Settings(), **changes)


def quick_settings(**changes: Any) -> Settings:
    """Reduced sizes for tests: depth 8, tol 1e-2, coarse grids, small windows."""
    base = Settings(
        tol=1e-2,
        depth=8.0,
        depths=(2.0, 4.0, 8.0),
        n_z=6,
        n_fit=6,
        z_min=1.0,
        period_factor=4.0,
        max_doublings=0,
        extend=2,
        fit_from=0.1,
        quick=True,
        dpi=50,
    )
    return replace(base, **changes)
