"""The kernel stage: stress response ``sigma_ab(x, z)`` of a slab to a load on its top surface.

For each wavenumber ``k >= 0`` of the grids that the grid description asks
for (:mod:`response.grids`) the linearised transport problem
(:mod:`fixedpoints.linear`)::

    du/dz = M(k) u,   u_down(0) = g phi_hat(k),   u_up(d) = g_bottom phi_hat(k),

is solved (:func:`response.wavenumbers.solve_wavenumbers`), the stress
amplitudes are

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
from typing import Literal

import numpy as np
import xarray as xr

from fixedpoints.fixedpoint import FixedPoint
from fixedpoints.linear import transport
from fixedpoints.reprs import ShortRepr
from fixedpoints.validate import tolerance

from . import plot
from .grids import (
    DepthGrid,
    Grid,
    PerDepthGrid,
    UniformGrid,
    assemble,
    measure_uniform_images,
    plan_grids,
)
from .loads import Load, make_load
from .wavenumbers import WavenumberSolution
from .workers import n_workers

__all__ = ["DEFAULT_TOL", "Kernel", "KernelErrors", "KernelSettings", "KernelWarning", "kernel"]

#: Default accuracy of a kernel: ``sigma_zz`` to 1e-4 of each depth's peak.
DEFAULT_TOL = 1e-4


class KernelWarning(RuntimeWarning):
    """A kernel failed one of its own accuracy checks."""


@dataclass(frozen=True)
class KernelErrors:
    """Error estimates of a kernel (each relative, see the attribute).

    Attributes
    ----------
    force_balance : float
        Relative spread of ``integral sigma_zz dx`` over depth (exact force
        balance makes it rounding).
    periodic_images : float
        Largest :func:`response.grids.images_estimate` of any depth, relative to
        that depth's peak.
    residual_bc, residual_ode : float
        Largest slab residuals over all wavenumbers.
    k_tail : float or None
        Per-depth grids: the largest estimated k-truncation error, relative to
        the peak. None on a uniform grid, which keeps every wavenumber up to
        the Nyquist one of its spacing.
    """

    force_balance: float
    periodic_images: float
    residual_bc: float
    residual_ode: float
    k_tail: float | None = None

    def to_dict(self) -> dict[str, float]:
        """The estimates by name (``k_tail`` only where it was estimated)."""
        out = {"force_balance": self.force_balance, "periodic_images": self.periodic_images}
        if self.k_tail is not None:
            out["k_tail"] = self.k_tail
        out.update(residual_bc=self.residual_bc, residual_ode=self.residual_ode)
        return out

    def largest(self) -> float:
        """The largest of the estimates."""
        return max(self.to_dict().values())


@dataclass(frozen=True, repr=False)
class KernelSettings(ShortRepr):
    """What a kernel was computed with.

    Attributes
    ----------
    grid : UniformGrid or PerDepthGrid
        The grid description asked for.
    period, n_x, dx : float, int, float
        The common x grid of the profiles (``x_i = (i - n_x/2) dx``, ``n_x dx = period``).
    bands : tuple
        Per depth, its bands as ``(period, n_k)`` pairs (one for a uniform grid).
    n_k_solved, n_schur : int
        Wavenumbers solved, and those that took the Schur path.
    window : (int, int)
        Strength levels ``m_lo .. m_hi`` of the fixed point.
    matrix_size : int
        Order of ``M(k)``.
    subnetworks : tuple of int
        Size of each independent sub-network.
    rtol : float
        Residual tolerance of the slab solves.
    """

    grid: Grid
    period: float
    n_x: int
    dx: float
    bands: tuple[tuple[tuple[float, int], ...], ...]
    n_k_solved: int
    n_schur: int
    window: tuple[int, int]
    matrix_size: int
    subnetworks: tuple[int, ...]
    rtol: float

    def to_dict(self) -> dict:
        """Plain values (the grid description as ``grid_kind`` and its fields)."""
        out = {"period": self.period, "n_x": self.n_x, "dx": self.dx}
        if isinstance(self.grid, PerDepthGrid):
            out["tol"] = self.grid.tol
            out["grids"] = [list(b) for b in self.bands]
        out.update(
            n_k_solved=self.n_k_solved,
            n_schur=self.n_schur,
            window=self.window,
            matrix_size=self.matrix_size,
            subnetworks=list(self.subnetworks),
            rtol=self.rtol,
        )
        return out


@dataclass(frozen=True, repr=False)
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
        x-period ``L`` of the common x grid.
    k : ndarray
        Wavenumbers solved (sorted union of the depths' grids).
    errors : KernelErrors
        Error estimates. The kernel is real by construction: ``M(-k) = conj M(k)``
        makes the spectrum Hermitian.
    settings : KernelSettings
        Grid and solver settings used.
    spectrum : WavenumberSolution
        The per-wavenumber amplitudes and residuals on ``k``, every ``k``
        solved at every depth.
    grids : list of DepthGrid
        Each depth's grid: its bands (period, number of wavenumbers) and its
        ``k_tail`` and ``images`` error estimates.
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
    errors: KernelErrors
    settings: KernelSettings
    spectrum: WavenumberSolution = field(repr=False)
    grids: list[DepthGrid] = field(repr=False)

    def __repr__(self) -> str:
        z = self.z
        return (
            f"<Kernel {self.fixed_point.label}: {self.load.kind} load (level "
            f"{self.load.level}, w0 {self.load.w0:g}), depth {self.depth:g}, {z.size} depths "
            f"{z.min():g}..{z.max():g}, {self.x.size} x points over period {self.period:g}, "
            f"transmitted {self.transmitted:.6g}, largest error {self.errors.largest():.1e}>"
        )

    def to_xarray(self):
        """The kernel as an :class:`xarray.Dataset`.

        Coordinates ``x`` and ``z`` (units of ``lambda``); variables
        ``sigma_zz``, ``sigma_xz``, ``sigma_xx`` (dims ``z, x``; per unit
        transmitted vertical force, compression positive). The attributes hold
        the fixed point, the load, ``transmitted``, every error estimate
        (``error_<name>``) and the settings, as plain numbers and strings, so
        the dataset saves to netCDF (``ds.to_netcdf(path)``) as it is.
        """
        attrs = {
            "title": f"DFCN stress response kernel: {self.fixed_point.label}",
            "fixed_point": self.fixed_point.label,
            "family": self.fixed_point.family,
            "window_m_lo": int(self.settings.window[0]),
            "window_m_hi": int(self.settings.window[1]),
            "load": self.load.kind,
            "w0": float(self.load.w0),
            "depth": float(self.depth),
            "transmitted": float(self.transmitted),
            "normalisation": "integral sigma_zz dx = 1 at every depth (compression positive)",
            "grid": repr(self.settings.grid),
            "period": float(self.settings.period),
            "dx": float(self.settings.dx),
            "n_k_solved": int(self.settings.n_k_solved),
            "rtol": float(self.settings.rtol),
        }
        if self.load.level is not None:
            attrs["load_level"] = int(self.load.level)
        attrs.update({f"error_{k}": float(v) for k, v in self.errors.to_dict().items()})
        units = {"units": "1/lambda (per unit transmitted vertical force)"}
        return xr.Dataset(
            {
                name: (("z", "x"), getattr(self, name), dict(units, long_name=label))
                for name, label in (
                    ("sigma_zz", "vertical normal stress"),
                    ("sigma_xz", "shear stress"),
                    ("sigma_xx", "horizontal normal stress"),
                )
            },
            coords={
                "x": ("x", self.x, {"units": "lambda", "long_name": "horizontal position"}),
                "z": ("z", self.z, {"units": "lambda", "long_name": "depth below the top"}),
            },
            attrs=attrs,
        )

    def depth_spectrum(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """``(k, sigma_hat_zz(k, z_i))`` on depth ``i``'s own grid (unnormalised)."""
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


def _window(fixed_point: FixedPoint, tol: float, window: str) -> FixedPoint:
    """The fixed point on the window the kernel uses (see :func:`kernel`'s ``window``)."""
    if not isinstance(fixed_point, FixedPoint):
        raise TypeError(f"fixed_point must be a FixedPoint, got {type(fixed_point).__name__}")
    if window not in ("tol", "given"):
        raise ValueError(f"window must be 'tol' or 'given', got {window!r}")
    wanted = fixed_point.windowed(tol)
    if window == "tol":
        return wanted
    have, want = fixed_point.m, wanted.m
    if want[0] < have[0] or want[-1] > have[-1]:
        warnings.warn(
            f"{fixed_point.label}: its window m = {have[0]}..{have[-1]} is shorter than the "
            f"m = {want[0]}..{want[-1]} that tol = {tol:g} asks for; the kernel uses it as "
            "given (window='tol' re-windows it)",
            KernelWarning,
            stacklevel=3,
        )
    return fixed_point


def kernel(
    fixed_point: FixedPoint,
    depth: float,
    z: np.ndarray | None = None,
    load: str | np.ndarray = "needle",
    *,
    tol: float = DEFAULT_TOL,
    window: Literal["tol", "given"] = "tol",
    grid: Grid | None = None,
    w0: float = 1.0,
    level: int | None = None,
    angle: float = 0.0,
    g_bottom: np.ndarray | None = None,
    rtol: float | None = None,
    progress: bool = False,
    workers: int | None = None,
) -> Kernel:
    """Stress response kernel of a slab ``0 <= z <= depth`` to a top load.

    Parameters
    ----------
    fixed_point : FixedPoint
        An admissible fixed point.
    depth : float
        Slab thickness ``d > 0`` (units of ``lambda``).
    z : array_like, optional
        Depths in ``[0, d]`` at which to report; default 100 depths ``d/100 .. d``.
    load : {"needle", "tilted", "proportional"} or array_like
        See :func:`response.loads.make_load`. The default needle injects a
        unit vertical force into the two downward chains nearest the vertical
        at the strength level ``level``.
    tol : float
        Target accuracy of ``sigma_zz``, relative to each depth's peak
        (default ``1e-4``; docs/tolerances.rst). It sets the window of levels
        (``window="tol"``), the default grids (``PerDepthGrid(tol)``) and the
        default residual tolerance of the slab solves (``rtol = tol``).
    window : {"tol", "given"}
        ``"tol"`` (default): the fixed point is re-windowed from its closed form
        at ``tol`` (:meth:`fixedpoints.FixedPoint.windowed`); ``"given"``: its
        window is used as it is, with a :class:`KernelWarning` if it is shorter
        than the one ``tol`` picks.
    grid : UniformGrid or PerDepthGrid, optional
        The wavenumber grids (:mod:`response.grids`). Default
        ``PerDepthGrid(tol)``: one grid per depth, refined until its
        k-truncation and periodic-images estimates are below ``tol``, all the
        profiles put on one x grid (the largest period, the finest spacing;
        each depth's profile is zero outside its own period). Shallow depths
        need large ``k`` but a short period, deep ones a long period but small
        ``k`` only, so this solves far fewer wavenumbers than one grid that
        serves every depth. ``UniformGrid(...)`` gives one grid for all depths.
    w0 : float
        Gaussian footprint width (default 1; 0 is a point load, whose
        unsplit chains give spikes at shallow depth that no grid resolves).
    level : int, optional
        Strength level of a needle/tilted load (default: the most
        stress-carrying level of the window; 0 is the unit force ``f0``).
    angle : float
        Tilt of a tilted load (radians from the vertical).
    g_bottom : array_like, optional
        Upward-chain values at the bottom (ordered as ``transport(fp).up``);
        default zero, a rigid bottom plate.
    rtol : float, optional
        Residual tolerance of the per-``k`` slab solutions (warns above it);
        default ``tol``.
    progress : bool
        Show a progress bar over wavenumbers.
    workers : int, optional
        Threads for the wavenumber solves (default: one per usable CPU, at most 8).

    Returns
    -------
    Kernel

    Examples
    --------
    >>> import fixedpoints as fx
    >>> from response import kernel
    >>> K = kernel(fx.sixfold(2.0), 20.0, z=[5.0, 20.0])  # 6-fold a = 2, tol 1e-4
    >>> round(K.transmitted, 10)  # 1 - a^-2 of the injected vertical force
    0.75
    >>> ds = K.to_xarray()  # x, z and sigma_zz, sigma_xz, sigma_xx; ds.to_netcdf(path) saves it
    >>> sorted(ds.data_vars)
    ['sigma_xx', 'sigma_xz', 'sigma_zz']
    """
    depth, z = _validate_depths(depth, z)
    tol = tolerance(tol)
    rtol = tol if rtol is None else tolerance(rtol, "rtol")
    grid = PerDepthGrid(tol) if grid is None else grid
    fixed_point = _window(fixed_point, tol, window)
    T = transport(fixed_point)
    ld = make_load(T, load, w0=w0, level=level, angle=angle)
    if g_bottom is not None:
        g_bottom = np.asarray(g_bottom, dtype=float)
        if g_bottom.shape != (T.up.size,) or not np.all(np.isfinite(g_bottom)):
            raise ValueError(f"g_bottom must be a finite vector over the {T.up.size} upward chains")
    cache, grids = plan_grids(
        grid,
        T,
        ld,
        z,
        depth,
        g_bottom=g_bottom,
        rtol=rtol,
        workers=n_workers(workers),
        progress=progress,
    )
    spec = cache.solution()
    transmitted_z = cache.get(np.array([0]))[0, 0].real
    scale = float(transmitted_z.mean())
    if not abs(scale) > 1e-12 * abs(ld.injected_force[1]):
        raise ValueError(
            f"{fixed_point.label}: the load transmits no vertical force "
            f"(integral sigma_zz dx = {scale:.3e}), so no normalised kernel exists"
        )
    x, fields, L = assemble(cache, grids, scale)
    uniform = isinstance(grid, UniformGrid)
    if uniform:
        measure_uniform_images(grids, fields[0], grid.image_tol)
    errors = KernelErrors(
        force_balance=float(np.ptp(transmitted_z) / abs(scale)),
        periodic_images=float(max(g.images for g in grids)),
        residual_bc=float(spec.residual_bc.max(initial=0.0)),
        residual_ode=float(spec.residual_ode.max(initial=0.0)),
        k_tail=None if uniform else float(max(g.k_tail for g in grids)),
    )
    if errors.force_balance > 1e-8:
        warnings.warn(
            f"{fixed_point.label}: integral sigma_zz dx varies by {errors.force_balance:.2e} "
            "(relative) over depth; force balance is broken",
            KernelWarning,
            stacklevel=2,
        )
    settings = KernelSettings(
        grid=grid,
        period=L,
        n_x=int(x.size),
        dx=float(x[1] - x[0]),
        bands=tuple(tuple((b.period, b.n_k) for b in g.bands) for g in grids),
        n_k_solved=int(np.sum(spec.methods != "skipped")),
        n_schur=int(np.sum(spec.methods == "schur")),
        window=(int(fixed_point.m[0]), int(fixed_point.m[-1])),
        matrix_size=T.size,
        subnetworks=tuple(len(b) for b in T.subnetworks),
        rtol=rtol,
    )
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
        k=spec.k,
        errors=errors,
        settings=settings,
        spectrum=spec,
        grids=grids,
    )
