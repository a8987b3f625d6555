"""Planning the wavenumber grids: each depth's grid refined to its tolerance, and solved.

One uniform grid that serves every requested depth needs the period of the
deepest depth (a wide x-range: fine ``dk``) and the largest wavenumber of
the shallowest one (narrow peaks: large ``k_max``). Each depth alone needs far
fewer wavenumbers: shallow depths a coarse ``dk`` up to a large ``k``, deep
ones a fine ``dk`` over small ``k`` only. Here every depth ``z_i`` gets its own
grid ``k_j = 2 pi j / L_i``, ``0 <= j <= J_i``, with ``L_i = L_unit 2^a_i`` a
power-of-two multiple of one unit, so that all grids are nested in the
finest one: a wavenumber that several depths need is solved once, every
solve evaluates all requested depths, and doubling a period only adds the odd
multiples of the new ``dk``.

Each depth's grid is refined adaptively against a tolerance ``tol``
(relative to that depth's peak ``max_x |sigma_zz|``):

* ``k``-truncation: the omitted part of the inverse transform,
  ``(2/L) sum_{j > J} |sigma_hat_zz(k_j, z)|``, is estimated by extrapolating
  the decay of the computed tail (geometric in ``j``, from the envelope of its
  last points; conservative for the super-exponential decay of a Gaussian
  footprint times ``exp(Re lambda(k) z)``). ``J`` grows to the predicted need until the
  estimate is below ``tol / 4``, and is then trimmed to the smallest ``J``
  that keeps it there;
* periodic images: :func:`response.kernels.assembly.images_estimate`,
  ``max |sigma_zz|`` over the outer thirty-second of the period on each side,
  relative to the peak; the period doubles until it is below ``tol / 2`` (the
  error at the edge is about ``sigma(L/2)``, which this bounds for tails that
  decrease away from the peaks).

The remaining ``tol / 4`` is left to the window of strength levels, which
this module does not choose (see ``benchmarks/kernels.py``).

A uniform grid (:class:`response.kernels.grids.UniformGrid`) is the same
machinery with one band of a given period for every depth
(:func:`plan_uniform_grid`); its error estimates are measured on the kernel's
own profiles (:func:`measure_uniform_images`, :func:`measure_uniform_k_tail`).
:func:`plan_grids` is the entry point for either description.
"""

from __future__ import annotations

import warnings

import numpy as np

from fixedpoints.linear import Transport
from fixedpoints.validate import size_limit
from response.bvp.loads import Load

from .assembly import band_profiles, centred_profiles, embed, images_estimate, x_points
from .grids import Grid, GridWarning, PerDepthGrid, UniformGrid, starting_period
from .memory import check_memory
from .spectra import Band, DepthGrid, SpectrumCache

__all__ = [
    "MAX_GRID_POINTS",
    "MAX_X_POINTS",
    "measure_uniform_images",
    "measure_uniform_k_tail",
    "plan_depth_grids",
    "plan_grids",
    "plan_uniform_grid",
]

#: Most x points of one depth's grid when it is planned (its period grows from there).
#: Measured, 6-fold ``a = 2`` at ``w0 = 1``: a single depth ``z = 1e-5`` (2^22 points,
#: spacing ``z / 4``) took 34 s, ``z = 1e-4`` (2^18) 2.2 s; ``z = 1e-6`` (2^25) ran over
#: 2 minutes. With the default spacing ``min(w0, z, 1) / 4`` this keeps ``z >= 1e-5``.
MAX_X_POINTS = 2**22

#: Most points of a kernel's profiles, depths times the x points of their common grid.
#: Measured, 6-fold ``a = 2`` at depth 10000 (one worker): 100 depths on 2^18 points
#: took 20 s, 256 depths (2^26 points) 107 s, at about 1.6 microseconds a point; the
#: 1000 depths of ``dfcn-response kernel --a 2 --depth 10000 --nz 1000`` would take 7.
MAX_GRID_POINTS = 2**26


def _check_grid_size(n_one: int, one: str, n_z: int, n_common: int, common: str) -> None:
    """Refuse, before anything is solved, x grids beyond :data:`MAX_X_POINTS` (one depth's,
    ``n_one`` points, described by ``one``) or :data:`MAX_GRID_POINTS` (``n_z`` profiles on
    ``n_common`` points, ``common``)."""
    size_limit(
        n_one,
        MAX_X_POINTS,
        f"the x grid of {one}",
        unit="points",
        why="one depth of 2^22 points took 34 s, and the time grows with the points",
        change="pass deeper depths z (the spacing is min(w0, z, 1)/4: z >= 1e-5 for w0 <= 1) "
        "or a larger grid dx",
    )
    size_limit(
        n_z * n_common,
        MAX_GRID_POINTS,
        f"the kernel's grid of {n_z} depths times {n_common} x points ({common})",
        unit="points",
        why="256 depths of 2^18 points took 107 s, and the time grows with the points",
        change="pass fewer depths z, a smaller depth or a larger grid dx",
    )


def _tail_estimate(mag: np.ndarray, window: float = 0.0) -> tuple[float, float, float]:
    """Sum of ``|s_j|`` beyond the last point, extrapolated geometrically from the tail.

    ``window`` is the fraction of the points (of the k-range) whose two halves
    give the envelope ratio (default ``n // 8`` points). Returns
    ``(tail, late, rho)``: the estimate, the envelope of the last points and
    the decay ratio per point (``tail = inf`` when the tail does not decay).
    """
    n = mag.size
    if n and mag[-1] == 0:
        return 0.0, 0.0, 0.0
    if n < 8:
        return np.inf, float(mag.max(initial=0.0)), 1.0
    m = max(8, int(np.ceil(n * window))) if window else max(4, n // 8)
    m = min(m, n)
    half = m // 2
    late = float(mag[n - half :].max())
    early = float(mag[n - m : n - half].max())
    if late == 0:
        return 0.0, 0.0, 0.0
    if not early > late:
        return np.inf, late, 1.0
    rho = (late / early) ** (1.0 / half)
    return late * rho / (1.0 - rho), late, rho


def _k_check(s: np.ndarray, period: float, peak: float, budget: float, cut_index: int, footprint):
    """k-truncation check of the spectrum ``s`` (``j < n_k``) of one depth.

    ``s = phi(k) t(k)`` with ``phi`` the load's footprint (known in closed form)
    and ``t`` the slab's transfer, whose tail is extrapolated geometrically from
    the envelope of its last points; the omitted part is
    ``(2/L) sum_{j >= n_k} phi(k_j) |t_j|``.

    Returns ``(error, n_k, ok)``: the estimated omitted part (absolute) and
    either the smallest sufficient ``n_k`` (ok) or a larger one to try next.
    """
    n = s.size
    scale = 2.0 / period
    target = budget * peak
    dk = 2.0 * np.pi / period
    phi = footprint(dk * np.arange(n))
    mag = np.abs(s)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(phi > 0, mag / phi, 0.0)
    if n >= cut_index:
        beyond, rho = 0.0, 0.0  # the footprint is below the cut: nothing omitted
        tail_terms = np.zeros(0)
    else:
        _, late, rho = _tail_estimate(t, window=0.25)
        # Omitted terms phi(k_j) |t_late| rho^(j - n + 1) for j = n .. cut_index - 1.
        j = np.arange(n, min(cut_index, n + 1_000_000))
        with np.errstate(under="ignore"):
            tail_terms = footprint(dk * j) * late * rho ** (j - n + 1.0) if rho < 1 else None
        if tail_terms is None:
            beyond = np.inf
        else:
            beyond = float(tail_terms.sum())
    err = scale * beyond
    if not err <= target:
        if tail_terms is not None and tail_terms.size:
            rest = scale * np.cumsum(tail_terms[::-1])[::-1]  # rest[i]: omitted from n + i on
            need = int(np.argmax(rest <= target)) if np.any(rest <= target) else rest.size
            grow = need + 2
        else:
            grow = n // 4
        # Small steps: points beyond the final (trimmed) grid are wasted solves.
        return err, int(min(n + min(max(grow, 4), max(4, n // 4)), cut_index)), False
    # Trim: the smallest n_k whose omitted part stays within the budget.
    suffix = np.cumsum(mag[::-1])[::-1]  # suffix[j] = sum_{i >= j} |s_i|
    ok = scale * (suffix + beyond) <= target
    ok[0] = False
    trimmed = n
    if np.any(ok):
        trimmed = max(int(np.argmax(ok)), min(n, 8))
        if trimmed < n:
            err = scale * (suffix[trimmed] + beyond)
    return err, trimmed, True


def plan_depth_grids(
    cache: SpectrumCache,
    *,
    tol: float,
    dx: float | None = None,
    period0: np.ndarray | float | None = None,
    max_period: float = 2.0**20,
    max_rounds: int = 100,
    max_k: int = 1 << 16,
    max_bands: int = 8,
    split: bool = True,
    leak: str = "collapse",
) -> list[DepthGrid]:
    """Refine one grid per depth of ``cache.z`` until each meets ``tol`` (see module docstring).

    Parameters
    ----------
    cache : SpectrumCache
        Solver and memory of solved wavenumbers; filled as the grids grow.
    tol : float
        Target error relative to each depth's peak: ``tol/4`` goes to the
        k-truncation, ``tol/2`` to the periodic images (``tol/4`` for the
        finest band, ``tol/4`` shared by the coarser ones: each split may use
        half of what the earlier ones left), and ``tol/4`` is left to the
        window of levels (not chosen here).
    dx : float, optional
        x-spacing of the output profiles; default ``min(w0, z, 1) / 4`` per depth.
    period0 : float or array, optional
        Starting periods (rounded up to ``L_unit 2^a``); default
        ``starting_period(z, w0, 4) = max(8, 8 w0, 4 z)``.
    max_period, max_rounds, max_k : optional
        Limits on a period, on refinement rounds and on the wavenumbers solved
        in total; a `GridWarning` says which depths stopped short of ``tol``.
    max_bands : int
        Most bands per depth.
    split : bool
        Allow band splits (else every depth keeps one uniform grid).
    leak : {"collapse", "double"}
        When a coarse band's periodic images exceed their share: replace the
        bands by one uniform grid on the finest period up to the largest ``k``
        (``"collapse"``), or double every band's period, keeping its k-range
        (``"double"``: far fewer wavenumbers when a coarse band reaches a large
        ``k``; the collapse still where the period would exceed ``max_period``).
    """
    z = cache.z
    w0 = cache.load.w0
    footprint = cache.load.footprint
    budget_k = tol / 4.0
    # Images: tol/4 for the finest band, tol/4 shared by the coarser ones (each
    # split may take half of what the earlier ones left).
    budget_last, budget_coarse = tol / 4.0, tol / 4.0
    budget_images = budget_last + budget_coarse
    unit = cache.unit
    if period0 is None:
        period0 = starting_period(z, w0, 4.0)
    period0 = np.broadcast_to(np.asarray(period0, dtype=float), z.shape)
    k_cut = cache.load.k_cut
    grids, dxs = [], []
    for zi, L0 in zip(z, period0, strict=True):
        a = int(np.ceil(np.log2(L0 / unit)))
        L = unit * 2.0**a
        n_k = int(min(16, np.floor(k_cut * L / (2 * np.pi)) + 1)) if np.isfinite(k_cut) else 16
        d = dx if dx is not None else min(w0 if w0 > 0 else zi, zi if zi > 0 else 1.0, 1.0) / 4.0
        if np.isfinite(k_cut):
            d = min(d, np.pi / k_cut)  # every band resolves its k-range on the common x grid
        dxs.append(d)
        grids.append(DepthGrid(float(zi), [Band(L, a, max(n_k, 8))], x_points(L, d)))
    # The profiles end on one x grid: at least the largest starting period at the finest
    # spacing, for every depth and all three stresses.
    L_max = max(g.period for g in grids)
    n_common = L_max / min(dxs)
    # The fixed size limits first, then this machine's memory (the same refusal anywhere).
    i = int(np.argmax([g.n_x for g in grids]))
    _check_grid_size(
        grids[i].n_x,
        f"depth z = {z[i]:g} (period {grids[i].period:g}, spacing {dxs[i]:.3g})",
        z.size,
        x_points(L_max, min(dxs)),
        f"period {L_max:g}, spacing {min(dxs):.3g}",
    )
    check_memory(
        32.0 * z.size * n_common,
        f"{z.size} profiles on one x grid of at least {n_common:.3g} points (x-spacing "
        f"{min(dxs):.3g} at z = {z[int(np.argmin(dxs))]:g}, period {L_max:g})",
        "pass fewer or shallower depths z, no tiny depth (dx = min(w0, z, 1)/4), or a larger "
        "grid dx",
    )

    def cover(L: float, k: float) -> int:
        return int(np.floor(k * L / (2 * np.pi))) + 1

    for _ in range(max_rounds):
        todo = [i for i, g in enumerate(grids) if not g.converged]
        if not todo:
            break
        if np.unique(np.concatenate([g.keys() for g in grids])).size > max_k:
            break
        cache.ensure(np.concatenate([grids[i].keys() for i in todo]))
        for i in todo:
            g = grids[i]
            spectra = [cache.get(b.keys())[0, :, i] for b in g.bands]
            b0 = g.bands[0]
            profiles = band_profiles(spectra, g, dxs[i])
            g.n_x = profiles[-1].size
            total = sum(embed(p, g.n_x) for p in profiles)
            peak = float(np.abs(total).max())
            if not peak > 0:
                # Every sampled amplitude underflowed to zero (the 6-fold a = 1e-6 at
                # z = 5): the zero profile is the rounded response, with nothing to refine.
                g.k_tail, g.images, g.converged = 0.0, 0.0, True
                continue
            cut_index = cover(b0.period, k_cut) if np.isfinite(k_cut) else 1 << 62
            err, n_next, k_ok = _k_check(
                spectra[0], b0.period, peak, budget_k, cut_index, footprint
            )
            g.k_tail = err / peak if peak > 0 else np.inf
            if not k_ok:
                # Truncation ringing spreads over every x: judge the images
                # only once the k-tail is resolved.
                b0.n_k = n_next
                continue
            b0.n_k = n_next
            edges = [images_estimate(p) / peak if peak > 0 else np.inf for p in profiles]
            g.images = float(sum(edges))
            spare = budget_coarse - sum(edges[:-1])
            if spare < 0:
                if leak == "double" and g.bands[-1].period * 2 <= max_period:
                    # A coarse band leaks: every band's period doubled (same k-ranges).
                    for band in g.bands:
                        band.period, band.exponent = 2.0 * band.period, band.exponent + 1
                        band.n_k = 2 * band.n_k - 1
                    continue
                # A coarse band leaks after all: one uniform grid on the finest period.
                last = g.bands[-1]
                g.bands = [Band(last.period, last.exponent, cover(last.period, g.k_max))]
                continue
            if edges[-1] <= budget_last:
                g.converged = True
                continue
            last = g.bands[-1]
            if last.period * 2 > max_period:
                g.converged = True  # give up on this depth (warned below)
                continue
            new = None
            if split and len(g.bands) < max_bands:
                new = _choose_split(spectra[-1], last, profiles[-1], peak, spare / 2)
            doubled = 2 * last.n_k - 1
            if new is not None and new.n_k // 2 < last.n_k - 1:
                g.bands.append(new)
            else:
                last.period *= 2.0
                last.exponent += 1
                last.n_k = doubled
    failed = [g for g in grids if not (g.k_tail <= budget_k and g.images <= budget_images)]
    if failed:
        warnings.warn(
            f"per-depth grids did not reach k-tail <= {budget_k:.1e}, images <= "
            f"{budget_images:.1e} at z = {[g.z for g in failed]} "
            + f"(k-tail {[f'{g.k_tail:.1e}' for g in failed]}, "
            + f"images {[f'{g.images:.1e}' for g in failed]})",
            GridWarning,
            stacklevel=2,
        )
    # Make sure the final (trimmed) grids are solved; final x points.
    cache.ensure(np.concatenate([g.keys() for g in grids]))
    for g, d in zip(grids, dxs, strict=True):
        g.n_x = x_points(g.period, d)
        g.dx = d
    return grids


def _choose_split(s, last: Band, profile: np.ndarray, peak: float, budget: float):
    """The cheapest smooth cut that leaves the last band compact on its own period.

    The last band keeps ``sigma_hat (chi_last - chi_new)`` and a new band of
    twice the period takes ``sigma_hat chi_new``, sampled for
    ``k < cut + 4 width`` (``erfc(4) / 2 < 1e-8``). Among the cuts and widths
    whose remaining band has its edge below ``budget`` (relative to the peak),
    the one needing fewest new wavenumbers is returned; None if none passes.
    """
    dk = 2.0 * np.pi / last.period
    k = dk * np.arange(s.size)
    n_x = profile.size
    top = k[-1]
    best, best_cost = None, np.inf
    if top <= 5 * dk:
        return None
    from scipy.special import erfc

    for cut in np.geomspace(3 * dk, 0.7 * top, 24):
        for width in (cut / 2.0, cut / 3.0, cut / 5.0):
            width = max(width, dk)
            L = 2.0 * last.period
            n = int(np.floor((cut + 4.0 * width) * L / (2 * np.pi))) + 2
            cost = n // 2 + max(0, n - 2 * s.size) // 2  # odd points, and evens beyond
            if cost >= best_cost:
                continue
            w = last.chi(k) - 0.5 * erfc((k - cut) / width)
            if images_estimate(centred_profiles(s * w, last.period, n_x)) / peak <= budget:
                best, best_cost = Band(L, last.exponent + 1, n, cut, width), cost
    return best


def plan_uniform_grid(cache: SpectrumCache, grid: UniformGrid) -> list[DepthGrid]:
    """One band of period ``L = cache.unit`` (doubled as ``grid`` allows) for every depth.

    Every wavenumber ``k_j = 2 pi j / L``, ``j = 0 .. n_x / 2``, is solved. The
    period doubles (each doubling adds the odd multiples of the new ``dk``)
    while the largest :func:`response.kernels.assembly.images_estimate` over the
    depths, relative to each depth's peak, exceeds ``grid.image_tol``, at most
    ``grid.doublings`` times. The final grid's estimate is measured on the
    kernel's own profiles (:func:`measure_uniform_images`), which are that grid's
    profiles.
    """
    z, w0 = cache.z, cache.load.w0
    L = cache.unit
    dx = grid.dx
    if dx is None:
        positive = z[z > 0]
        shallow = positive.min() if positive.size else 1.0
        dx = min(w0 if w0 > 0 else shallow, shallow, 1.0) / 4.0
    if not dx < L:
        raise ValueError(f"dx must lie in (0, period) = (0, {L:g}), got {dx}")
    n_x = int(2 ** np.ceil(np.log2(L / dx)))
    where = f"period {L:g}, spacing {dx:.3g}"
    _check_grid_size(n_x, f"a uniform grid ({where})", z.size, n_x, where)
    check_memory(
        8.0 * (L / dx) * 2**grid.doublings * (z.size + 2),
        f"a uniform grid of period {L:g} and x-spacing {dx:.3g} for {z.size} depths",
        "pass a larger dx, a smaller period or fewer depths z (or use PerDepthGrid)",
    )
    for attempt in range(grid.doublings + 1):
        band = Band(L * 2.0**attempt, attempt, n_x // 2 + 1)
        cache.ensure(band.keys())
        if attempt == grid.doublings:
            break  # no doubling left: the images are measured on the kernel's profiles
        zz = centred_profiles(cache.get(band.keys())[0].T, band.period, n_x)
        if np.max(images_estimate(zz) / np.abs(zz).max(axis=-1)) <= grid.image_tol:
            break
        n_x *= 2
    return [
        DepthGrid(float(zi), [band], n_x, k_tail=np.nan, converged=True, dx=band.period / n_x)
        for zi in z
    ]


def measure_uniform_images(grids: list[DepthGrid], sigma_zz: np.ndarray, image_tol: float) -> None:
    """Set each uniform grid's ``images`` from its profile ``sigma_zz`` (nz, n_x) on that grid.

    The estimate is :func:`response.kernels.assembly.images_estimate` relative to
    each depth's peak; a :class:`response.kernels.grids.GridWarning` says when the
    largest exceeds ``image_tol``.
    """
    images = images_estimate(sigma_zz) / np.abs(sigma_zz).max(axis=-1)
    for g, im in zip(grids, np.atleast_1d(images), strict=True):
        g.images = float(im)
    if np.max(images) > image_tol:
        warnings.warn(
            f"periodic images at {np.max(images):.2e} of the peak exceed image_tol = "
            f"{image_tol:.1e} (period {grids[0].period:g}); pass a larger period",
            GridWarning,
            stacklevel=4,
        )


def measure_uniform_k_tail(cache: SpectrumCache, grids: list[DepthGrid], peaks: np.ndarray) -> None:
    """Set each uniform grid's ``k_tail``: the part of the spectrum beyond its Nyquist ``k``.

    A uniform grid keeps every wavenumber up to the Nyquist one of its
    x-spacing, ``pi / dx``; what lies beyond is lost. The omitted part of the
    inverse transform, ``(2/L) sum_{k_j > pi/dx} |sigma_hat_zz(k_j, z)|``, is
    estimated as ``(2/L) sum_j phi(k_j) |t_late| rho^(j - n + 1)`` up to the
    footprint's cut: the load's footprint ``phi`` in closed form times the
    slab's transfer ``t = |sigma_hat| / phi``, extrapolated geometrically from
    the envelope ``t_late`` of its last quarter (:func:`_tail_estimate`). A
    transfer that does not decay there (``rho >= 1``: the unsplit chains reach
    shallow depths undamped at every ``k``) is taken as constant at its
    envelope, bounded by the footprint alone; a point load (``w0 = 0``) then has
    ``k_tail = inf``. Relative to each depth's peak ``peaks`` (same units as
    the spectrum). It is rounding (or 0) when the footprint is negligible at
    ``pi / dx`` and of order one when ``dx`` is comparable to ``w0``.
    """
    band = grids[0].bands[0]
    s = np.abs(cache.get(band.keys())[0])  # (n_k, nz)
    n = s.shape[0]
    dk = 2.0 * np.pi / band.period
    k_cut = cache.load.k_cut
    phi = cache.load.footprint(dk * np.arange(n))
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(phi[:, None] > 0, s / phi[:, None], 0.0)
    if np.isfinite(k_cut):
        j = np.arange(n, max(n, int(np.floor(k_cut / dk)) + 1))
    else:
        j = np.arange(n, n + 1_000_000)
    with np.errstate(under="ignore"):
        phi_beyond = cache.load.footprint(dk * j)
    for i, g in enumerate(grids):
        peak = float(peaks[i])
        _, late, rho = _tail_estimate(t[:, i], window=0.25)
        if late == 0 or j.size == 0:
            omitted = 0.0
        elif rho >= 1 and not np.isfinite(k_cut):
            omitted = np.inf
        else:
            with np.errstate(under="ignore"):
                omitted = float(np.sum(phi_beyond * late * min(rho, 1.0) ** (j - n + 1.0)))
        g.k_tail = float(2.0 / band.period * omitted / peak) if peak > 0 else np.inf


def plan_grids(
    grid: Grid,
    T: Transport,
    load: Load,
    z: np.ndarray,
    depth: float,
    spectra: type[SpectrumCache] = SpectrumCache,
    leak: str = "collapse",
    **solver,
) -> tuple[SpectrumCache, list[DepthGrid]]:
    """The wavenumber grids of every depth for a grid description, solved.

    Parameters
    ----------
    grid : UniformGrid or PerDepthGrid
        What to build (see each class).
    T, load, z, depth
        The slab problem (see :class:`response.kernels.spectra.SpectrumCache`).
    spectra : type
        The cache that solves the wavenumbers: :class:`SpectrumCache` (the
        homogeneous slab) or a subclass with its own ``solve`` (the linearised
        nonlinear slab, :mod:`response.kernels.realslab`).
    leak : {"collapse", "double"}
        What a per-depth grid does when a coarse band leaks (:func:`plan_depth_grids`).
    **solver
        Passed to ``spectra``: for :class:`SpectrumCache` ``g_bottom``,
        ``rtol``, ``max_basis_condition``, ``workers``, ``progress``, given to
        :func:`response.bvp.wavenumbers.solve_wavenumbers`.

    Returns
    -------
    (SpectrumCache, list of DepthGrid)
        Every wavenumber solved, and each depth's bands and error estimates.
    """
    z = np.asarray(z, dtype=float)
    if isinstance(grid, UniformGrid):
        L = grid.period
        if L is None:
            L = float(starting_period(z.max(), load.w0, grid.factor, grid.speed))
        cache = spectra(T, load, z, depth, unit=L, **solver)
        return cache, plan_uniform_grid(cache, grid)
    if isinstance(grid, PerDepthGrid):
        cache = spectra(T, load, z, depth, **solver)
        return cache, plan_depth_grids(
            cache, tol=float(grid.tol), dx=grid.dx, period0=grid.period, leak=leak
        )
    raise TypeError(f"grid must be a UniformGrid or a PerDepthGrid, got {grid!r}")
