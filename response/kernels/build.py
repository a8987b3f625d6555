"""The kernel stage: stress response ``sigma_ab(x, z)`` of a slab to a load on its top surface.

For each wavenumber ``k >= 0`` of the grids that the grid description asks
for (:mod:`response.kernels.grids`) the linearised transport problem
(:mod:`fixedpoints.linear`)::

    du/dz = M(k) u,   u_down(0) = g phi_hat(k),   u_up(d) = g_bottom phi_hat(k),

is solved (:func:`response.bvp.wavenumbers.solve_wavenumbers`), the stress
amplitudes are

    sigma_hat_ab(k, z) = sum_{n,m} f_m n_a n_b u[n, m](k, z),

and ``sigma_ab(x, z) = (1/L) sum_k sigma_hat_ab(k, z) e^{i k x}`` follows by an
inverse real FFT (``M(-k) = conj M(k)`` makes the kernel real). Kernels are
normalised per unit transmitted vertical force, ``integral sigma_zz dx = 1``;
the transmitted vertical force ``sigma_hat_zz(0, z)`` is the same at every
depth because the conservative closure keeps force balance exact.

The records of the result (:class:`~response.kernels.result.Kernel`, its
errors, settings and warnings) are in :mod:`response.kernels.result`.
"""

from __future__ import annotations

import dataclasses
import functools
import warnings
from collections.abc import Callable
from typing import Literal

import numpy as np

from fixedpoints.cutoff import with_cutoff
from fixedpoints.fixedpoint import FixedPoint
from fixedpoints.linear import transport
from fixedpoints.nonlinear.record import NonlinearSlab
from fixedpoints.validate import (
    boolean,
    choice,
    depths,
    instance,
    positive,
    real_array,
    tolerance,
)
from response.bvp.loads import Load, make_load, vertical_magnitude
from response.bvp.wavenumbers import WavenumberSolution
from response.util.workers import n_workers

from .assembly import assemble
from .convergence import WindowChanges, window_changes
from .grids import Grid, PerDepthGrid, UniformGrid
from .memory import check_operator
from .planning import measure_uniform_images, measure_uniform_k_tail, plan_grids
from .result import Kernel, KernelErrors, KernelSettings, KernelWarning, NoTransmissionError

__all__ = [
    "DEFAULT_TOL",
    "MAX_KERNEL_ORDER",
    "MIN_INJECTED",
    "MIN_TRANSMITTED",
    "WINDOW_EXTEND",
    "WINDOW_MAX_LEVELS",
    "WINDOW_SAMPLE",
    "WINDOW_STRONG",
    "kernel",
]

#: Default accuracy of a kernel: ``sigma_zz`` to 1e-4 of each depth's peak.
DEFAULT_TOL = 1e-4

#: Weak levels added to the window for the window-convergence check (the report's kernels too).
WINDOW_EXTEND = 10

#: Strong levels added for the check of the strong end. Strong densities fall like
#: ``p^(-2^m)``, so the first level cut is what the strong truncation misses: the 8-fold
#: ``j = 1`` member at ``p = 30`` cut at ``m_hi = 2`` moved its kernel at depth 100 by
#: 3.8e-4 of the peak, which adding ``m = 3`` shows.
WINDOW_STRONG = 1

#: Most levels of a window that ``window="tol"`` adopts when its check moves the strong end.
WINDOW_MAX_LEVELS = 64

#: Solved wavenumbers (besides ``k = 0``) the window check recomputes.
WINDOW_SAMPLE = 8

#: Smallest transmitted fraction ``|integral sigma_zz dx| / t_z`` a kernel is
#: normalised by. Below it the kernel per unit transmitted force magnifies the
#: response by more than 1e6: the 6-fold ``a = 0.5`` slab (``transmitted`` 1.4e-11,
#: none in the closed form) gave a "kernel" of minimum -371 against a peak of 147.
MIN_TRANSMITTED = 1e-6

#: Largest order of a sub-network of ``M(k)`` (:func:`response.kernels.memory.subnetwork_order`)
#: a kernel accepts: it decomposes it densely at every wavenumber, a time growing as the
#: cube of the order. Measured: the 24-fold ``j = 1`` kernel (order 228, depth 100,
#: 132 wavenumbers) took 93 s, so 384 (the 40-fold members on their ``tol = 1e-4``
#: windows, 380) means about 7 minutes; ``kernel(isotropic(1000, 10.0), 5.0)``, order
#: 36000, raised a MemoryError for its dense Jacobian (order 72000, 38.6 GiB).
MAX_KERNEL_ORDER = 384

#: A load injects no vertical force when ``|t_z|`` is below this fraction of
#: ``sum_down f cos^2(theta) |g|`` (``load = [1, -1]`` gives 5.6e-16).
MIN_INJECTED = 1e-9


def _validate_depths(depth: float, z: np.ndarray | None) -> tuple[float, np.ndarray]:
    depth = positive(depth, "depth")
    if z is None:
        z = np.linspace(depth / 100, depth, 100)
    z = depths(z, depth)
    return depth, z


def _check_point_load(ld: Load, z: np.ndarray, grid: Grid) -> None:
    """Refuse the surface ``z = 0`` under a point load on per-depth grids of default
    spacing: that spacing, ``min(w0, z, 1) / 4``, is 0 there (the profile is the load's
    delta function), so no x grid exists."""
    if ld.w0 == 0 and np.any(z == 0) and isinstance(grid, PerDepthGrid) and grid.dx is None:
        raise ValueError(
            "z must be > 0 under a point load (w0 = 0) on per-depth grids: the default "
            "x-spacing min(w0, z, 1)/4 is 0 at z = 0, where the profile is a delta function; "
            "pass depths z > 0, a footprint w0 > 0 or a grid dx"
        )


def _check_finite(fixed_point: FixedPoint, fields: np.ndarray) -> None:
    """Refuse to return non-finite stresses (an overflow the checks at the door missed)."""
    bad = ~np.isfinite(fields)
    if np.any(bad):
        raise FloatingPointError(
            f"{fixed_point.label}: {int(bad.sum())} of the {fields.size} stress values are not "
            "finite (an overflow in the slab solutions); no kernel is returned"
        )


def _window(
    fixed_point: FixedPoint, tol: float, window: str, cutoff: float | None = None
) -> FixedPoint:
    """The fixed point on the window the kernel uses (see :func:`kernel`'s ``window``
    and ``cutoff``)."""
    instance(fixed_point, "fixed_point", FixedPoint)
    choice(window, "window", ("tol", "given"))
    if not fixed_point.admissible:
        raise ValueError(
            f"fixed_point {fixed_point.label} is not admissible: {'; '.join(fixed_point.issues)}"
        )
    wanted = fixed_point.windowed(tol)
    if cutoff is not None:  # the weak end is the model's: only the strong end is chosen
        hi = wanted.m[-1] if window == "tol" else fixed_point.m[-1]
        return with_cutoff(fixed_point, cutoff, int(hi))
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
    fixed_point: FixedPoint | NonlinearSlab,
    depth: float | None = None,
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
    check_window: bool = True,
    normalise: bool = True,
    cutoff: float | None = None,
) -> Kernel:
    """Stress response kernel of a slab ``0 <= z <= depth`` to a top load.

    Parameters
    ----------
    fixed_point : FixedPoint or NonlinearSlab
        An admissible fixed point; or a solved nonlinear slab, whose
        ``z``-dependent state is linearised (the real-slab kernel,
        :func:`response.kernels.realslab.slab_kernel`: ``kernel(slab, z,
        load=..., tol=..., grid=..., w0=..., level=..., angle=..., rtol=...,
        normalise=...)``, the depth the slab's, ``load`` also a plate mapping
        ``{(n, m): weight}``).
    depth : float
        Slab thickness ``d > 0`` (units of ``lambda``).
    z : array_like, optional
        Depths in ``[0, d]`` at which to report; default 100 depths ``d/100 .. d``.
    load : {"needle", "tilted", "proportional"} or array_like
        See :func:`response.bvp.loads.make_load`. The default needle injects a
        unit vertical force into the two downward chains nearest the vertical
        at the strength level ``level``.
    tol : float
        Target accuracy of ``sigma_zz``, relative to each depth's peak
        (default ``1e-4``; docs/tolerances.rst). It sets the window of levels
        (``window="tol"``), the default grids (``PerDepthGrid(tol)``) and the
        default residual tolerance of the slab solves (``rtol = tol``).
    window : {"tol", "given"}
        ``"tol"`` (default): the fixed point is re-windowed from its closed form
        at ``tol`` (:meth:`fixedpoints.FixedPoint.windowed`), and, with
        ``check_window``, a strong end whose check exceeds ``tol`` is moved,
        a level at a time, until it does not (the window policy of
        docs/tolerances.rst, searched on the check's sample of wavenumbers,
        :func:`response.kernels.convergence.window_changes`) and the kernel is
        solved again on that window; a weak end that fails is warned about,
        not moved (see :func:`~response.kernels.convergence.window_changes`
        for why). ``"given"``: its window is used as it is, with a
        :class:`KernelWarning` if it is shorter than the one ``tol`` picks.
    grid : UniformGrid or PerDepthGrid, optional
        The wavenumber grids (:mod:`response.kernels.grids`). Default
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
        stress-carrying level of the window; 0 is the unit force ``f0``);
        refused with the other loads, which do not use it.
    angle : float
        Tilt of a tilted load (radians from the vertical); a non-zero angle is
        refused with the other loads.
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
    check_window : bool
        Check the convergence in the window of strength levels at both ends
        (:func:`response.kernels.convergence.window_changes`): the normalised
        ``sigma_hat_zz`` is recomputed on ``WINDOW_SAMPLE + 1`` of the solved
        wavenumbers with ``WINDOW_EXTEND = 10`` weak levels added, and with
        ``WINDOW_STRONG = 1`` strong level added; the largest changes are
        ``errors.window`` and ``errors.window_strong`` (the change of
        ``transmitted``, ``errors.transmitted_window``), and a
        :class:`KernelWarning` says when either exceeds ``tol`` (with
        ``window="tol"``, after a failing strong end was moved).
        Default on: it costs two solves of the sample on the larger
        operators (measured in docs/tolerances.rst), nothing for the 6-fold
        model. ``False`` (or a ``g_bottom``, which the check does not carry
        over) leaves both None, flagged "window not checked" in the repr.
    normalise : bool
        Default True: the stresses are per unit transmitted vertical force,
        ``integral sigma_zz dx = 1``. A :class:`NoTransmissionError` (a
        ``ValueError``) refuses a load that
        injects no vertical force (``|t_z| < MIN_INJECTED sum f cos^2 |g|``,
        for example ``load=[1, -1]``) and a slab that transmits less than
        ``MIN_TRANSMITTED = 1e-6`` of it (the 6-fold ``a < 1``, whose slow
        modes are controlled from the bottom): there the kernel per unit
        transmitted force is no meaningful quantity. False: the stresses are
        the response to the load as given, per unit footprint area, and
        ``transmitted`` is NaN (with a :class:`KernelWarning`) when no vertical
        force is injected.
    cutoff : float, optional
        The weak-chain cutoff ``f_min`` (units of ``f0``; :mod:`fixedpoints.cutoff`):
        the model keeps the levels ``f_m = xi^m >= f_min``, closed conservatively
        below. The weak end is then part of the model: ``tol`` (``window="tol"``)
        or the fixed point's own window (``"given"``) sets the strong end only, the
        check moves (``"tol"``) and measures the strong end only, and
        ``errors.window`` is 0. ``0 < cutoff <= xi^(m_hi - 1)``; refused for the
        6-fold model. Default None: the weak end is the truncation ``tol`` picks.
        Recorded in ``settings.cutoff``.

    Returns
    -------
    Kernel

    Raises
    ------
    TypeError
        For an argument of the wrong type (``fixed_point`` not a
        :class:`~fixedpoints.FixedPoint`, a number given as a string or
        ``bool``, ``grid`` not a grid description, ...).
    ValueError
        For an argument out of range or inconsistent with another (``depth
        <= 0``, ``z`` outside ``[0, depth]``, ``z = 0`` under a point load
        ``w0 = 0`` on per-depth grids without ``dx``, ``tol`` outside
        ``(0, 1)``, a ``level`` outside the window, a ``level`` or ``angle``
        the load does not use, an array load above
        :data:`response.bvp.loads.MAX_LOAD`, ``g_bottom`` of the wrong shape,
        an inadmissible fixed point), and, before anything is solved, for a
        request too large to finish, naming its size and the limit: a
        sub-network of ``M(k)`` beyond :data:`MAX_KERNEL_ORDER`, one depth's x grid beyond
        :data:`response.kernels.planning.MAX_X_POINTS` (the spacing is
        ``min(w0, z, 1) / 4``: ``z >= 1e-5`` for ``w0 <= 1``) or the profiles
        beyond :data:`response.kernels.planning.MAX_GRID_POINTS` (depths times
        x points; ``check_memory`` also refuses arrays beyond half the
        available memory).
    FloatingPointError
        If a stress value came out non-finite (an overflow; never returned).
    NoTransmissionError
        A ``ValueError``: with ``normalise``, for a load or slab that transmits
        no vertical force (above).

    Warns
    -----
    KernelWarning
        When force balance is broken (spread over depth above 1e-8), a uniform
        grid's x-spacing leaves more than ``tol`` of the spectrum beyond its
        Nyquist wavenumber (``errors.k_tail``), or the window is not converged
        to ``tol`` at either end (``errors.window``, ``errors.window_strong``).
    GridWarning
        When a grid stops short of its tolerances.

    Examples
    --------
    >>> import fixedpoints as fx
    >>> from response import kernel
    >>> K = kernel(fx.sixfold(2.0), 20.0, z=[5.0, 20.0])  # 6-fold a = 2, tol 1e-4
    >>> round(K.transmitted, 10)  # 1 - a^-2 of the injected vertical force (thick slab)
    0.75
    >>> ds = K.to_xarray()  # x, z and sigma_zz, sigma_xz, sigma_xx; ds.to_netcdf(path) saves it
    >>> sorted(ds.data_vars)
    ['sigma_xx', 'sigma_xz', 'sigma_zz']
    """
    if isinstance(fixed_point, NonlinearSlab):
        from .realslab import slab_kernel  # the real-slab kernel: the depth is the slab's

        # kernel(slab, z, load): the depth is the slab's, so the positional slots after
        # the slab are the depths and the load.
        if depth is not None and z is not None:
            if not (isinstance(load, str) and load == "needle"):
                raise TypeError("kernel(slab, z, load): the depth is the slab's; got three")
            z, load = depth, z
        if g_bottom is not None or window != "tol":
            raise TypeError(
                "kernel(slab, z, load): the window and the bottom are the slab's; pass no "
                "window or g_bottom"
            )
        return slab_kernel(
            fixed_point,
            depth if z is None else z,
            load,
            tol=tol,
            grid=grid,
            w0=w0,
            level=level,
            angle=angle,
            rtol=rtol,
            normalise=normalise,
            progress=progress,
        )
    depth, z = _validate_depths(depth, z)
    tol = tolerance(tol)
    rtol = tol if rtol is None else tolerance(rtol, "rtol")
    grid = (
        PerDepthGrid(tol) if grid is None else instance(grid, "grid", (UniformGrid, PerDepthGrid))
    )
    progress = boolean(progress, "progress")
    check_window = boolean(check_window, "check_window")
    normalise = boolean(normalise, "normalise")
    workers = n_workers(workers)
    fixed_point = _window(fixed_point, tol, window, cutoff)
    cutoff = None if cutoff is None else float(cutoff)
    _check_order(fixed_point)  # before the transport operator is built
    if g_bottom is not None:
        g_bottom = real_array(g_bottom, "g_bottom", shape=(transport(fixed_point).up.size,))
    solve = functools.partial(
        _solve,
        depth=depth,
        z=z,
        load=load,
        tol=tol,
        grid=grid,
        w0=w0,
        level=level,
        angle=angle,
        g_bottom=g_bottom,
        rtol=rtol,
        progress=progress,
        workers=workers,
        normalise=normalise,
        cutoff=cutoff,
    )
    K = solve(fixed_point)
    if check_window and g_bottom is None:
        changes = window_changes(
            K,
            tol,
            weak_levels=WINDOW_EXTEND,
            strong_levels=WINDOW_STRONG,
            search=window == "tol",
            max_levels=WINDOW_MAX_LEVELS,
            n_sample=WINDOW_SAMPLE,
            rtol=rtol,
            workers=workers,
            weak_fixed=cutoff is not None,
        )
        if changes.window != K.settings.window:
            K = solve(fixed_point.with_window(*changes.window))
        _warn_window(K, changes, tol)
        errors = dataclasses.replace(
            K.errors,
            window=changes.weak,
            window_strong=changes.strong,
            transmitted_window=float(np.fmax(changes.transmitted_weak, changes.transmitted_strong)),
        )
        K = dataclasses.replace(K, errors=errors)
    return K


def _check_order(fixed_point: FixedPoint) -> None:
    """Refuse, before anything is built, a window whose M(k) exceeds :data:`MAX_KERNEL_ORDER`."""
    check_operator(
        fixed_point.label,
        fixed_point.star.n_dirs,
        fixed_point.n_levels,
        bool(fixed_point.star.level_shift),
        limit=MAX_KERNEL_ORDER,
        why="a kernel decomposes it at every wavenumber: 93 s at order 228, growing as the cube",
        change="choose a smaller model (N) or a larger tol (a shorter window of levels)",
    )


def _solve(
    fixed_point: FixedPoint,
    *,
    depth: float,
    z: np.ndarray,
    load: str | np.ndarray,
    tol: float,
    grid: Grid,
    w0: float,
    level: int | None,
    angle: float,
    g_bottom: np.ndarray | None,
    rtol: float,
    progress: bool,
    workers: int,
    normalise: bool,
    cutoff: float | None,
) -> Kernel:
    """The kernel of ``fixed_point`` on its window, arguments checked (see :func:`kernel`)."""
    _check_order(fixed_point)  # the window may have been extended
    T = transport(fixed_point)
    ld = make_load(T, load, w0=w0, level=level, angle=angle)
    _check_point_load(ld, z, grid)
    cache, grids = plan_grids(
        grid, T, ld, z, depth, g_bottom=g_bottom, rtol=rtol, workers=workers, progress=progress
    )
    return assemble_kernel(
        fixed_point,
        ld,
        T,
        cache,
        grids,
        depth=depth,
        z=z,
        grid=grid,
        tol=tol,
        rtol=rtol,
        normalise=normalise,
        window=(int(fixed_point.m[0]), int(fixed_point.m[-1])),
        matrix_size=T.size,
        subnetworks=tuple(len(b) for b in T.subnetworks),
        cutoff=cutoff,
    )


def assemble_kernel(
    source: FixedPoint | NonlinearSlab,
    ld: Load,
    operator,
    cache,
    grids: list,
    *,
    depth: float,
    z: np.ndarray,
    grid: Grid,
    tol: float,
    rtol: float,
    normalise: bool,
    mesh_error: Callable[[WavenumberSolution, np.ndarray], float] | None = None,
    **settings,
) -> Kernel:
    """From solved spectra to the :class:`Kernel` record, for every kernel builder.

    The homogeneous kernel (:func:`kernel`) and the real-slab kernel
    (:func:`response.kernels.realslab.slab_kernel`) share it: the normalisation
    (:func:`_normalisation`, ``operator`` giving the downward chains), the inverse
    FFT (:func:`response.kernels.assembly.assemble`), the uniform grid's
    measured images and ``k`` tail, the error estimates (``mesh_error(spec,
    peaks)`` adds the real slab's mesh estimate) and the settings; ``settings``
    are the builder's own :class:`KernelSettings` fields (window, matrix size,
    sub-networks, cutoff or refine).
    """
    transmitted_z = cache.get(np.array([0]))[0, 0].real
    scale, fraction, force_scale = _normalisation(source, ld, operator, transmitted_z, normalise)
    x, fields, L = assemble(cache, grids, scale)
    _check_finite(source, fields)
    peaks = np.abs(fields[0]).max(axis=-1) * abs(scale)
    if isinstance(grid, UniformGrid):
        measure_uniform_images(grids, fields[0], grid.image_tol)
        measure_uniform_k_tail(cache, grids, peaks)
    spec = cache.solution()
    errors = KernelErrors(
        force_balance=float(np.ptp(transmitted_z) / force_scale),
        periodic_images=float(max(g.images for g in grids)),
        residual_bc=float(spec.residual_bc.max(initial=0.0)),
        residual_ode=float(spec.residual_ode.max(initial=0.0)),
        k_tail=float(max(g.k_tail for g in grids)),
        mesh=None if mesh_error is None else mesh_error(spec, peaks),
    )
    _warn_errors(source, ld, errors, tol, grid, grids)
    kernel_settings = KernelSettings(
        grid=grid,
        period=L,
        n_x=int(x.size),
        dx=float(x[1] - x[0]),
        bands=tuple(tuple((b.period, b.n_k) for b in g.bands) for g in grids),
        n_k_solved=int(np.sum(spec.methods != "skipped")),
        n_schur=int(np.sum(spec.methods == "schur")),
        rtol=rtol,
        **settings,
    )
    return Kernel(
        fixed_point=source,
        load=ld,
        depth=depth,
        x=x,
        z=z,
        sigma_zz=fields[0],
        sigma_xz=fields[1],
        sigma_xx=fields[2],
        transmitted=fraction,
        period=L,
        k=spec.k,
        errors=errors,
        settings=kernel_settings,
        spectrum=spec,
        grids=grids,
        normalised=normalise,
    )


def _normalisation(
    fixed_point: FixedPoint, ld: Load, T, transmitted_z: np.ndarray, normalise: bool
) -> tuple[float, float, float]:
    """``(scale, fraction, force_scale)``: what the fields are divided by, the transmitted
    fraction (NaN without injected vertical force) and the force the spread over depth
    is measured against.

    Raises
    ------
    NoTransmissionError
        With ``normalise``, when the load injects no vertical force or the slab
        transmits less than ``MIN_TRANSMITTED`` of it.
    """
    raw = float(transmitted_z.mean())
    t_z = float(ld.injected_force[1])
    size = vertical_magnitude(T, ld)
    no_force = not abs(t_z) > MIN_INJECTED * size
    fraction = np.nan if no_force else raw / t_z
    if normalise:
        if no_force:
            raise NoTransmissionError(
                f"{fixed_point.label}: the load transmits no vertical force: it injects none "
                f"(t_z = {t_z:.3g}, "
                f"{abs(t_z) / size:.2g} of sum f cos^2(theta) |g| = {size:.3g}), so no kernel "
                "per unit transmitted force exists; pass normalise=False for the response to "
                "the load as given"
            )
        if not abs(fraction) >= MIN_TRANSMITTED:
            raise NoTransmissionError(
                f"{fixed_point.label}: the slab transmits no vertical force to normalise by: "
                f"the transmitted fraction {fraction:.3g} of the injected force is below "
                f"MIN_TRANSMITTED = {MIN_TRANSMITTED:g} (the kernel per unit transmitted force "
                f"would magnify the response {1 / max(abs(fraction), 1e-300):.2g} times); pass "
                "normalise=False for the response per unit footprint area"
            )
        return raw, fraction, abs(raw)
    if no_force:
        warnings.warn(
            f"{fixed_point.label}: the load injects no vertical force (t_z = {t_z:.3g}); "
            "transmitted is NaN, the stresses are the response to the load as given",
            KernelWarning,
            stacklevel=4,
        )
    return 1.0, fraction, max(abs(raw), size)


def _warn_errors(
    fixed_point: FixedPoint, ld: Load, errors: KernelErrors, tol: float, grid, grids
) -> None:
    """A :class:`KernelWarning` for broken force balance or a uniform grid's too coarse dx."""
    if errors.force_balance > 1e-8:
        warnings.warn(
            f"{fixed_point.label}: integral sigma_zz dx varies by {errors.force_balance:.2e} "
            "(relative) over depth; force balance is broken",
            KernelWarning,
            stacklevel=4,
        )
    if isinstance(grid, UniformGrid) and not errors.k_tail <= tol:
        dx = grids[0].dx
        warnings.warn(
            f"{fixed_point.label}: the x-spacing dx = {dx:.3g} is too coarse for the load: the "
            f"spectrum beyond the Nyquist wavenumber pi/dx = {np.pi / dx:.3g} is estimated at "
            f"{errors.k_tail:.2e} of the peak (> tol = {tol:g}); pass a smaller dx"
            + (" (a point load, w0 = 0, is resolved by no dx)" if ld.w0 == 0 else ""),
            KernelWarning,
            stacklevel=4,
        )


def _warn_window(K: Kernel, changes: WindowChanges, tol: float) -> None:
    """A :class:`KernelWarning` for each end of the window whose change exceeds ``tol``."""
    ends = [
        f"adding {n} {end} level{'s' if n > 1 else ''} moves sigma_hat_zz by {e:.2e} of its peak"
        for end, n, e in (
            ("weak", changes.weak_levels, changes.weak),
            ("strong", changes.strong_levels, changes.strong),
        )
        if not e <= tol
    ]
    if not ends:
        return
    fp = K.fixed_point
    warnings.warn(
        f"{fp.label}: the window m = {fp.m[0]}..{fp.m[-1]} is not converged: "
        + " and ".join(ends)
        + f" (> tol = {tol:g})"
        + (f"; {changes.note}" if changes.note else "")
        + "; pass the fixed point on a wider window (window='given') or a smaller tol",
        KernelWarning,
        stacklevel=3,
    )
