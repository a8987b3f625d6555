"""Stress response kernels ``sigma_ab(x, z)`` of a slab to a load on its top surface.

For each wavenumber ``k >= 0`` of a periodic grid of period ``L`` the
linearised transport problem (:mod:`fixedpoints.linear`)::

    du/dz = M(k) u,   u_down(0) = g phi_hat(k),   u_up(d) = g_bottom phi_hat(k),

is solved by :func:`response.slab.solve_slab`, one independent sub-network
at a time. The stress amplitudes are

    sigma_hat_ab(k, z) = sum_{n,m} f_m n_a n_b u[n, m](k, z),

and ``sigma_ab(x, z) = (1/L) sum_k sigma_hat_ab(k, z) e^{i k x}`` follows by an
inverse real FFT (``M(-k) = conj M(k)`` makes the kernel real). Kernels are
normalised per unit transmitted vertical force, ``integral sigma_zz dx = 1``;
the transmitted vertical force ``sigma_hat_zz(0, z)`` is the same at every
depth because the conservative closure keeps force balance exact.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from fixedpoints.fixedpoint import FixedPoint
from fixedpoints.linear import transport

from .fft import irfft
from .grids import DepthGrid, SpectrumCache, assemble, plan_depth_grids
from .loads import Load, make_load
from .wavenumbers import WavenumberSolution, solve_wavenumbers
from .workers import n_workers

__all__ = ["Kernel", "kernel", "KernelWarning"]


class KernelWarning(RuntimeWarning):
    """A kernel failed one of its own accuracy checks."""


@dataclass(frozen=True)
class Kernel:
    """Stress response of a slab to a top load, per unit transmitted vertical force.

    Attributes
    ----------
    fixed_point : FixedPoint
        The background state.
    load : Load
        The top load.
    depth : float
        Slab thickness ``d`` (units of ``lambda``).
    x : ndarray, shape (nx,)
        Horizontal positions, centred on the load (``-L/2 <= x < L/2``).
    z : ndarray, shape (nz,)
        Depths.
    sigma_zz, sigma_xz, sigma_xx : ndarray, shape (nz, nx)
        Stresses normalised so that ``integral sigma_zz dx = 1`` at every depth.
    transmitted : float
        Transmitted over injected vertical force,
        ``integral sigma_zz dx / sum_down f cos^2(theta) g``.
    period : float
        x-period ``L`` of the Fourier grid.
    k : ndarray
        Wavenumbers solved (``k_j = 2 pi j / L``; with ``tol=`` the sorted
        union of the depths' grids).
    errors : dict
        Error estimates: ``"force_balance"`` (relative spread of
        ``integral sigma_zz dx`` over depth), ``"periodic_images"`` (largest
        ``|sigma_zz|`` in the outer eighth of the period at any depth,
        relative to its peak; with ``tol=``: the largest per-depth estimate,
        and ``"k_tail"``, the largest estimated k-truncation error),
        ``"residual_bc"`` and ``"residual_ode"`` (largest slab residuals over
        all wavenumbers). The kernel is real by
        construction: ``M(-k) = conj M(k)`` makes the spectrum Hermitian.
    settings : dict
        Grid and solver settings used.
    spectrum : WavenumberSolution
        The per-wavenumber amplitudes and residuals (with ``tol=``: on the
        union of the depths' grids, every ``k`` solved at every depth).
    grids : list of DepthGrid or None
        Per-depth grids (``tol=``): each depth's bands (period, number of
        wavenumbers) and its ``k_tail`` and ``images`` error estimates.
    """

    fixed_point: FixedPoint
    load: Load
    depth: float
    x: np.ndarray
    z: np.ndarray
    sigma_zz: np.ndarray
    sigma_xz: np.ndarray
    sigma_xx: np.ndarray
    transmitted: float
    period: float
    k: np.ndarray
    errors: dict[str, float]
    settings: dict[str, Any]
    spectrum: WavenumberSolution = field(repr=False)
    grids: list[DepthGrid] | None = field(default=None, repr=False)

    def depth_spectrum(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """``(k, sigma_hat_zz(k, z_i))`` on depth ``i``'s own grid (unnormalised).

        Per-depth grids (``tol=``): the wavenumbers of that depth's bands
        (with one band, a uniform grid of period ``grids[i].period``); a
        uniform kernel: every ``k``.
        """
        if self.grids is None:
            return self.k, self.spectrum.sigma_zz[:, i]
        want = np.unique(np.concatenate([b.k() for b in self.grids[i].bands]))
        j = np.searchsorted(self.k, want * (1 - 1e-12))
        if not np.allclose(self.k[j], want, rtol=1e-12, atol=0):
            raise RuntimeError("depth grid wavenumbers are not in the solved set")
        return self.k[j], self.spectrum.sigma_zz[j, i]

    def plot(self, depths=None, ax=None, *, scaled: bool = False):
        """Profiles ``sigma_zz(x)`` at chosen depths (see :mod:`response.plot`).

        Parameters
        ----------
        depths : sequence of float, optional
            Depths to draw (nearest grid depth); default a few spread over ``z``.
        ax : matplotlib Axes, optional
            Axes to draw into; a new figure is made if omitted.
        scaled : bool
            Plot ``z sigma_zz`` against ``x / z`` (the scaling collapse, with
            the isotropic elastic response overlaid).

        Returns
        -------
        matplotlib Axes
        """
        from . import plot

        draw = plot.collapse if scaled else plot.profiles
        return draw(self, depths=depths, ax=ax, title=self.fixed_point.label)


def _validate_depths(depth: float, z: np.ndarray | None) -> tuple[float, np.ndarray]:
    depth = float(depth)
    if not (np.isfinite(depth) and depth > 0):
        raise ValueError(f"depth must be a finite slab thickness > 0, got {depth}")
    if z is None:
        z = np.linspace(depth / 100, depth, 100)
    z = np.atleast_1d(np.asarray(z, dtype=float))
    if z.ndim != 1 or z.size == 0 or not np.all(np.isfinite(z)):
        raise ValueError("z must be a non-empty 1-D array of finite depths")
    if np.any((z < 0) | (z > depth)):
        raise ValueError(f"z must lie in [0, depth] = [0, {depth}], got [{z.min()}, {z.max()}]")
    return depth, z


def _grid(z: np.ndarray, w0: float, period: float | None, dx: float | None) -> tuple[float, int]:
    """Period ``L`` and number of x points (a power of two) for the requested depths."""
    if period is None:
        period = 16.0 * max(z.max(), 2.0 * w0, 2.0)
    period = float(period)
    if not (np.isfinite(period) and period > 0):
        raise ValueError(f"period must be a finite length > 0, got {period}")
    if dx is None:
        positive = z[z > 0]
        shallow = positive.min() if positive.size else 1.0
        dx = min(w0 if w0 > 0 else shallow, shallow, 1.0) / 4.0
    dx = float(dx)
    if not (np.isfinite(dx) and 0 < dx < period):
        raise ValueError(f"dx must lie in (0, period), got {dx}")
    n_x = int(2 ** np.ceil(np.log2(period / dx)))
    return period, n_x


def _profiles(spec: WavenumberSolution, n_x: int, factor: float, threads: int) -> np.ndarray:
    """``sigma_zz, sigma_xz, sigma_xx`` (3, nz, n_x) on ``x_j = (j - n_x/2) L / n_x``.

    ``sigma(x_j) = factor sum_k c_k sigma_hat_k e^{i k x_j}`` by one inverse real
    FFT along the last axis; the centring shift by ``n_x/2`` points is the
    factor ``e^{i pi j} = (-1)^j`` on the spectrum (``n_x`` is even).
    """
    n_k = spec.k.size
    sign = np.where(np.arange(n_k) % 2, -factor, factor)
    stacked = np.empty((3, spec.sigma_zz.shape[1], n_k), dtype=complex)
    for i, s in enumerate((spec.sigma_zz, spec.sigma_xz, spec.sigma_xx)):
        np.multiply(s.T, sign[None, :], out=stacked[i])
    return irfft(stacked, n_x, axis=-1, threads=threads)


def kernel(
    fixed_point: FixedPoint,
    depth: float,
    z: np.ndarray | None = None,
    load: str | np.ndarray = "needle",
    *,
    w0: float = 1.0,
    level: int | None = None,
    angle: float = 0.0,
    g_bottom: np.ndarray | None = None,
    period: float | None = None,
    dx: float | None = None,
    tol: float | None = None,
    image_tol: float = 1e-4,
    max_doublings: int = 3,
    rtol: float = 1e-8,
    progress: bool = False,
    workers: int | None = None,
) -> Kernel:
    """Stress response kernel of a slab ``0 <= z <= depth`` to a top load.

    Parameters
    ----------
    fixed_point : FixedPoint
        An admissible fixed point (its window of levels is used as given).
    depth : float
        Slab thickness ``d > 0`` (units of ``lambda``).
    z : array_like, optional
        Depths in ``[0, d]`` at which to report; default 100 depths ``d/100 .. d``.
    load : {"needle", "tilted", "proportional"} or array_like
        See :func:`response.loads.make_load`.
    w0 : float
        Gaussian footprint width (default 1; 0 is a point load, whose
        unsplit chains give spikes at shallow depth that no grid resolves).
    level : int, optional
        Strength level of a needle/tilted load (default: most stress-carrying).
    angle : float
        Tilt of a tilted load (radians from the vertical).
    g_bottom : array_like, optional
        Upward-chain values at the bottom (ordered as ``transport(fp).up``);
        default zero, a rigid bottom plate.
    period : float, optional
        x-period ``L``. Default ``16 max(z)``, doubled (at most
        ``max_doublings`` times) until the periodic-images estimate is below
        ``image_tol``; a warning says when it is not. With ``tol``: the
        starting period of every depth's grid (default ``max(8, 8 w0, 4 z)``).
    dx : float, optional
        x-spacing; default ``min(w0, min z, 1) / 4`` (with ``tol``: per depth,
        ``min(w0, z, 1) / 4``, and the output grid takes the finest).
    tol : float, optional
        If given, every depth gets its own wavenumber grid, refined until its
        k-truncation and periodic-images estimates are below ``tol``
        (relative to that depth's peak; :mod:`response.grids`), and all the
        profiles are put on one x grid (the largest period, the finest
        spacing; each depth's profile is zero outside its own period).
        Shallow depths need large ``k`` but a short period, deep ones a long
        period but small ``k`` only, so this solves far fewer wavenumbers than
        one grid that serves every depth. ``image_tol`` and
        ``max_doublings`` then play no part.
    rtol : float
        Residual tolerance of the per-``k`` slab solutions (warns above it).
    progress : bool
        Show a progress bar over wavenumbers.
    workers : int, optional
        Threads for the wavenumber solves and the FFTs (default: one per
        usable CPU, at most 8).

    Returns
    -------
    Kernel
    """
    depth, z = _validate_depths(depth, z)
    if tol is not None and not (isinstance(tol, int | float) and 0 < tol < 1):
        raise ValueError(f"tol must be a relative error in (0, 1), got {tol!r}")
    T = transport(fixed_point)
    ld = make_load(T, load, w0=w0, level=level, angle=angle)
    if g_bottom is not None:
        g_bottom = np.asarray(g_bottom, dtype=float)
        if g_bottom.shape != (T.up.size,) or not np.all(np.isfinite(g_bottom)):
            raise ValueError(f"g_bottom must be a finite vector over the {T.up.size} upward chains")
    threads = n_workers(workers)
    common = dict(g_bottom=g_bottom, rtol=rtol, workers=threads)

    def scale_of(spec_zz0: np.ndarray) -> float:
        scale = float(spec_zz0.real.mean())
        if not abs(scale) > 1e-12 * abs(ld.injected_force[1]):
            raise ValueError(
                f"{fixed_point.label}: the load transmits no vertical force "
                f"(integral sigma_zz dx = {scale:.3e}), so no normalised kernel exists"
            )
        return scale

    grids = None
    if tol is None:
        auto = period is None
        L, n_x = _grid(z, ld.w0, period, dx)
        for attempt in range(max_doublings + 1):
            k = 2.0 * np.pi / L * np.arange(n_x // 2 + 1)
            spec = solve_wavenumbers(T, ld, k, z, depth, progress=progress, **common)
            transmitted_z = spec.sigma_zz[0].real
            scale = scale_of(transmitted_z)
            fields = _profiles(spec, n_x, (n_x / L) / scale, threads)
            edge = n_x // 16
            tails = np.abs(np.concatenate([fields[0][:, :edge], fields[0][:, -edge:]], axis=1))
            images = float(np.max(tails.max(axis=1) / np.abs(fields[0]).max(axis=1)))
            if not auto or images <= image_tol or attempt == max_doublings:
                break
            L, n_x = 2.0 * L, 2 * n_x
        x = (np.arange(n_x) - n_x // 2) * (L / n_x)
        extra = {"periodic_images": images}
        grid_settings = {"n_x": n_x, "dx": L / n_x}
    else:
        cache = SpectrumCache(T, ld, z, depth, progress=progress, **common)
        grids = plan_depth_grids(cache, tol=tol, dx=dx, period0=period)
        spec = cache.solution()
        transmitted_z = cache.get(np.array([0]))[0, 0].real
        scale = scale_of(transmitted_z)
        x, fields, L = assemble(cache, grids, scale)
        k = spec.k
        images = float(max(g.images for g in grids))
        extra = {"periodic_images": images, "k_tail": float(max(g.k_tail for g in grids))}
        grid_settings = {
            "n_x": x.size,
            "dx": float(x[1] - x[0]),
            "tol": tol,
            "grids": [[(b.period, b.n_k) for b in g.bands] for g in grids],
        }
    errors = {
        "force_balance": float(np.ptp(transmitted_z) / abs(scale)),
        **extra,
        "residual_bc": float(spec.residual_bc.max(initial=0.0)),
        "residual_ode": float(spec.residual_ode.max(initial=0.0)),
    }
    if errors["force_balance"] > 1e-8:
        warnings.warn(
            f"{fixed_point.label}: integral sigma_zz dx varies by {errors['force_balance']:.2e} "
            "(relative) over depth; force balance is broken",
            KernelWarning,
            stacklevel=2,
        )
    if tol is None and images > image_tol:
        warnings.warn(
            f"{fixed_point.label}: periodic images at {images:.2e} of the peak exceed "
            f"image_tol = {image_tol:.1e} (period {L:g}); pass a larger period",
            KernelWarning,
            stacklevel=2,
        )
    settings = {
        "period": L,
        **grid_settings,
        "n_k_solved": int(np.sum(spec.methods != "skipped")),
        "n_schur": int(np.sum(spec.methods == "schur")),
        "window": (int(fixed_point.m[0]), int(fixed_point.m[-1])),
        "matrix_size": T.size,
        "subnetworks": [len(b) for b in T.subnetworks],
        "rtol": rtol,
    }
    return Kernel(
        fixed_point=fixed_point,
        load=ld,
        depth=depth,
        x=x,
        z=z,
        sigma_zz=fields[0],
        sigma_xz=fields[1],
        sigma_xx=fields[2],
        transmitted=float(scale / ld.injected_force[1]),
        period=L,
        k=k,
        errors=errors,
        settings=settings,
        spectrum=spec,
        grids=grids,
    )
