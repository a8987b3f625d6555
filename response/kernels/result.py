"""What a kernel is: the :class:`Kernel` record, its error estimates and settings, its warnings.

:func:`response.kernels.build.kernel` computes a :class:`Kernel`; the records
are here, apart from the computation, so that whatever reads a kernel (the
window check, the report, the plots) imports them without importing the
computation. :class:`NoTransmissionError` is the refusal of a kernel per unit
transmitted force where no vertical force is transmitted.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from fixedpoints.fixedpoint import FixedPoint
from fixedpoints.nonlinear.record import NonlinearSlab
from fixedpoints.reprs import ShortRepr
from fixedpoints.validate import boolean, integer
from response.bvp.loads import Load
from response.bvp.wavenumbers import WavenumberSolution

from . import plot
from .grids import Grid, PerDepthGrid
from .spectra import DepthGrid

__all__ = ["Kernel", "KernelErrors", "KernelSettings", "KernelWarning", "NoTransmissionError"]


class KernelWarning(RuntimeWarning):
    """A kernel failed one of its own accuracy checks."""


class NoTransmissionError(ValueError):
    """No vertical force is transmitted, so no kernel per unit transmitted force exists.

    Raised by :func:`response.kernels.build.kernel` (with ``normalise``) for a
    load that injects no vertical force and for a slab that transmits less than
    ``MIN_TRANSMITTED`` of it; ``normalise=False`` gives the raw response instead.
    """


@dataclass(frozen=True)
class KernelErrors:
    """Error estimates of a kernel (each relative, see the attribute).

    Attributes
    ----------
    force_balance : float
        Relative spread of ``integral sigma_zz dx`` over depth (exact force
        balance makes it rounding).
    periodic_images : float
        Largest :func:`response.kernels.assembly.images_estimate` of any depth, relative to
        that depth's peak.
    residual_bc, residual_ode : float
        Largest slab residuals over all wavenumbers (NaN: no slab was solved, the
        far field of :func:`response.kernels.farfield.far_field`).
    k_tail : float or None
        The largest estimated k-truncation error of any depth, relative to
        its peak: per-depth grids, what their refinement leaves beyond their
        last wavenumber; a uniform grid, the part of the spectrum beyond the
        Nyquist wavenumber ``pi / dx`` of its x-spacing
        (:func:`response.kernels.planning.measure_uniform_k_tail`; it is what shows an
        x-spacing too coarse for the load).
    window : float or None
        How far the normalised ``sigma_hat_zz`` moves (relative to its peak,
        on a sample of the solved wavenumbers) when ``WINDOW_EXTEND`` weak
        levels are added to the window (:func:`response.kernels.convergence.window_changes`);
        0 for the 6-fold model (a single level, no truncation) and where a
        ``cutoff`` set the weak end (part of the model, no truncation);
        **None when it was not checked** (``kernel(..., check_window=False)``,
        and the far field, whose slow modes carry their own window checks).
    window_strong : float or None
        The same when ``WINDOW_STRONG`` strong levels are added (None when not
        checked).
    transmitted_window : float or None
        The larger change ``|T_ext - T|`` of ``transmitted`` in those two
        comparisons (``WindowChanges.transmitted_weak``, ``transmitted_strong``;
        NaN without a transmitted fraction, None when not checked). An error
        of ``transmitted``, not of ``sigma_zz``: it is not one of the
        estimates of :meth:`to_dict` and :meth:`largest`.
    mesh : float or None
        The real-slab kernel's estimated mesh error of ``sigma_zz``, relative
        to each depth's peak (:func:`response.kernels.realslab.slab_kernel`);
        None for the homogeneous kernel, whose slab solutions have no depth mesh.
    """

    force_balance: float
    periodic_images: float
    residual_bc: float
    residual_ode: float
    k_tail: float | None = None
    window: float | None = None
    window_strong: float | None = None
    mesh: float | None = None
    transmitted_window: float | None = None

    @property
    def window_checked(self) -> bool:
        """Whether the window convergence was checked (``window`` is not None)."""
        return self.window is not None

    def to_dict(self) -> dict[str, float]:
        """The estimates by name (``k_tail``, the window's and ``mesh`` only where estimated)."""
        out = {"force_balance": self.force_balance, "periodic_images": self.periodic_images}
        if self.k_tail is not None:
            out["k_tail"] = self.k_tail
        if self.window is not None:
            out["window"] = self.window
        if self.window_strong is not None:
            out["window_strong"] = self.window_strong
        if self.mesh is not None:
            out["mesh"] = self.mesh
        out.update(residual_bc=self.residual_bc, residual_ode=self.residual_ode)
        return out

    def largest(self) -> float:
        """The largest of the estimates (the window's only where it was checked; NaN, not
        computed, left out: the far field's residuals)."""
        return max((v for v in self.to_dict().values() if not math.isnan(v)), default=math.nan)


@dataclass(frozen=True, repr=False)
class KernelSettings(ShortRepr):
    """What a kernel was computed with.

    Attributes
    ----------
    grid : UniformGrid or PerDepthGrid or None
        The grid description asked for (None for the far field).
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
    cutoff : float or None
        The weak-chain cutoff ``f_min`` (units of ``f0``) that set the weak end
        of ``window`` (:mod:`fixedpoints.cutoff`); None where the weak end is a
        truncation chosen from ``tol``.
    far_field : bool
        True for the far field of the slow modes alone
        (:func:`response.kernels.farfield.far_field`), which solves no slab: then
        ``grid`` is None, ``bands`` and ``n_k_solved``, ``n_schur`` are empty or 0.
    refine : int or None
        The real-slab kernel's cuts of each interval of the slab's mesh
        (:func:`response.kernels.realslab.slab_kernel`); None for the
        homogeneous kernel.
    extrapolated : bool
        True where the real-slab kernel extrapolated every wavenumber from its
        mesh and every other node of it (Richardson, fourth order).
    """

    grid: Grid | None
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
    cutoff: float | None = None
    far_field: bool = False
    refine: int | None = None
    extrapolated: bool = False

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
            cutoff=self.cutoff,
        )
        if self.far_field:
            out["far_field"] = True
        if self.refine is not None:
            out["refine"] = self.refine
        if self.extrapolated:
            out["extrapolated"] = True
        return out


@dataclass(frozen=True, repr=False)
class Kernel:
    """Stress response of a slab to a top load, per unit transmitted vertical force.

    Attributes
    ----------
    fixed_point : FixedPoint or NonlinearSlab
        The background state: a homogeneous fixed point, or the nonlinear
        slab whose ``z``-dependent state was linearised (the real-slab kernel,
        :mod:`response.kernels.realslab`).
    load : Load
        The top load.
    depth : float
        Slab thickness ``d`` (units of ``lambda``).
    x : ndarray, shape (nx,)
        Horizontal positions, centred on the load (``-L/2 <= x < L/2``).
    z : ndarray, shape (nz,)
        Depths.
    sigma_zz, sigma_xz, sigma_xx : ndarray, shape (nz, nx)
        Stresses normalised so that ``integral sigma_zz dx = 1`` at every depth
        (unless ``normalised`` is False).
    transmitted : float
        Transmitted over injected vertical force,
        ``integral sigma_zz dx / sum_down f cos^2(theta) g``; NaN (with a
        :class:`KernelWarning`) when the load injects no vertical force.
    normalised : bool
        True: the stresses are per unit transmitted vertical force
        (``integral sigma_zz dx = 1``). False (``kernel(..., normalise=False)``):
        they are the response to the load as given, per unit footprint area.
    period : float
        x-period ``L`` of the common x grid.
    k : ndarray
        Wavenumbers solved (sorted union of the depths' grids).
    errors : KernelErrors
        Error estimates. The kernel is real by construction: ``M(-k) = conj M(k)``
        makes the spectrum Hermitian.
    settings : KernelSettings
        Grid and solver settings used.
    spectrum : WavenumberSolution or None
        The per-wavenumber amplitudes and residuals on ``k``, every ``k``
        solved at every depth; None for the far field
        (:func:`response.kernels.farfield.far_field`, ``settings.far_field``),
        which solves no wavenumber.
    grids : list of DepthGrid
        Each depth's grid: its bands (period, number of wavenumbers) and its
        ``k_tail`` and ``images`` error estimates (empty for the far field).
    """

    fixed_point: FixedPoint | NonlinearSlab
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
    spectrum: WavenumberSolution | None = field(repr=False)
    grids: list[DepthGrid] = field(repr=False)
    normalised: bool = True

    def __repr__(self) -> str:
        z = self.z
        checked = "" if self.errors.window_checked else " (window not checked)"
        norm = "" if self.normalised else ", not normalised"
        errors = (
            "far field of the slow modes (its error is that of the asymptotics)"
            if self.settings.far_field
            else f"largest error {self.errors.largest():.1e}{checked}"
        )
        return (
            f"<Kernel {self.fixed_point.label}: {self.load.kind} load (level "
            f"{self.load.level}, w0 {self.load.w0:g}), depth {self.depth:g}, {z.size} depths "
            f"{z.min():g}..{z.max():g}, {self.x.size} x points over period {self.period:g}, "
            f"transmitted {self.transmitted:.6g}{norm}, {errors}>"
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
        import xarray as xr

        attrs = {
            "title": f"DFCN stress response kernel: {self.fixed_point.label}",
            "fixed_point": self.fixed_point.label,
            "family": (
                self.fixed_point.family
                if isinstance(self.fixed_point, FixedPoint)
                else "nonlinear slab"
            ),
            "window_m_lo": int(self.settings.window[0]),
            "window_m_hi": int(self.settings.window[1]),
            "load": self.load.kind,
            "w0": float(self.load.w0),
            "depth": float(self.depth),
            "transmitted": float(self.transmitted),
            "normalisation": (
                "integral sigma_zz dx = 1 at every depth (compression positive)"
                if self.normalised
                else "none: the response to the load as given, per unit footprint area"
            ),
            "window_checked": int(self.errors.window_checked),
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
        i = integer(i, "i", lo=0, hi=self.z.size - 1)
        if self.spectrum is None:
            raise ValueError("the far field has no spectrum: it solves no wavenumber")
        want = np.unique(np.concatenate([b.k() for b in self.grids[i].bands]))
        j = np.searchsorted(self.k, want * (1 - 1e-12))
        if not np.allclose(self.k[j], want, rtol=1e-12, atol=0):
            raise RuntimeError("depth grid wavenumbers are not in the solved set")
        return self.k[j], self.spectrum.sigma_zz[j, i]

    def plot(self, depths=None, ax=None, *, scaled: bool = False):
        """Profiles ``sigma_zz(x)`` at chosen depths (see :mod:`response.kernels.plot`).

        Parameters
        ----------
        depths : float or sequence of float, optional
            Depths to draw (nearest grid depth), finite and in ``[0, max z]``;
            default a few spread over ``z``.
        ax : matplotlib Axes, optional
            Axes to draw into; a new figure is made if omitted.
        scaled : bool
            Plot ``z sigma_zz`` against ``x / z`` (the scaling collapse, with
            the isotropic elastic response overlaid).

        Returns
        -------
        matplotlib Axes

        Raises
        ------
        TypeError
            For ``depths`` that are not numbers (a string, ``bool``), an ``ax``
            that is not a matplotlib Axes, a ``scaled`` that is not a bool.
        ValueError
            For non-finite depths or depths outside ``[0, max z]``.
        """
        draw = plot.collapse if boolean(scaled, "scaled") else plot.profiles
        return draw(self, depths=depths, ax=ax, title=self.fixed_point.label)
