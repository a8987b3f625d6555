"""The peak analysis of a kernel: tracks on the cropped grid, fits, headline exponents.

:func:`analyse_peaks` crops the kernel ``sigma_zz(x, z)`` to the x range that
matters (:func:`x_extent`), tracks its peaks across depth
(:func:`response.peaks.tracking.track_peaks`), fits every track's position and
width (:mod:`response.peaks.fits`) and takes the headline exponents from
:func:`main_track`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fixedpoints.reprs import ShortRepr
from fixedpoints.validate import boolean, interval, nonnegative, real_array
from response.peaks.records import FitSummary, PeakExponents, TrackSummary
from response.peaks.tracking import PeakTracks, track_peaks
from response.util.values import error_line

__all__ = ["PeakAnalysis", "analyse_peaks", "main_track", "x_extent"]


@dataclass(frozen=True, eq=False, repr=False)
class PeakAnalysis(ShortRepr):
    """What :func:`analyse_peaks` finds in a kernel.

    Attributes
    ----------
    tracks : PeakTracks
        Tracks on the cropped grid ``|x| <= x_extent``.
    fits : dict
        Per track index: ``{"z_min": ..., "position": PowerLawFit, "width":
        PowerLawFit}`` (the fits that succeeded; for
        :func:`response.kernels.plot.peaks_vs_depth`).
    exponents : PeakExponents
        The summary of the fits.
    x_extent : float
        Half-width of the x range analysed (and drawn).
    """

    tracks: PeakTracks
    fits: dict
    exponents: PeakExponents
    x_extent: float


def x_extent(x: np.ndarray, sigma: np.ndarray, floor: float = 1e-3) -> float:
    """Half-width of the x range where the deepest profile exceeds ``floor`` of its maximum.

    Widened by 15 %, at least 5 and at most the grid's ``max |x|``.
    """
    deep = np.abs(sigma[-1])
    big = np.flatnonzero(deep >= floor * deep.max())
    half = float(np.max(np.abs(x[big]))) if big.size else float(x.max())
    return min(max(1.15 * half, 5.0), float(np.max(np.abs(x))))


def _fit_track(tracks: PeakTracks, t: int, z_lo: float) -> tuple[TrackSummary, dict]:
    """Fits of track ``t`` from ``z_lo`` on (from its start if it has fewer than 3 depths there)."""
    present = tracks.tracks[t] >= 0
    zt = tracks.z[present]
    z_min = z_lo if np.count_nonzero(zt >= z_lo) >= 3 else None
    fit_entry: dict = {"z_min": z_min if z_min is not None else float(zt.min())}
    found: dict[str, FitSummary] = {}
    errors = []
    for name, method in (("position", tracks.fit_positions), ("width", tracks.fit_widths)):
        try:
            fit = method(t, z_min=z_min)
            found[name] = FitSummary.of(fit)
            fit_entry[name] = fit
        except (ValueError, np.linalg.LinAlgError) as exc:
            errors.append(f"{name}: {error_line(exc)}")
    drift = var = None
    try:
        drift = tracks.fit_drift(t, z_min=z_min)
        var = tracks.fit_variance(t, z_min=z_min)
    except (ValueError, np.linalg.LinAlgError) as exc:
        errors.append(f"drift/variance: {error_line(exc)}")
    summary = TrackSummary(
        track=t,
        label=tracks.labels[t],
        z_range=(float(zt.min()), float(zt.max())),
        n_depths=int(present.sum()),
        position=found.get("position"),
        width=found.get("width"),
        drift_c=None if drift is None else drift.slope,
        drift_c_error=None if drift is None else drift.slope_error,
        D_from_variance=None if var is None else var.slope / 2,
        D_from_variance_error=None if var is None else var.slope_error / 2,
        fit_errors=tuple(errors),
    )
    return summary, fit_entry


def main_track(tracks: PeakTracks, summaries: tuple[TrackSummary, ...]) -> int | None:
    """The track the headline exponents come from.

    The highest peak at the deepest depth among the tracks with a width fit
    (a ``"right"`` one on a tie with its mirror image, then the longest), else
    the longest track; None without tracks.
    """
    if not summaries:
        return None
    heights = np.array([tracks.heights(t)[-1] for t in range(len(summaries))])
    fitted = [t for t, s in enumerate(summaries) if s.width is not None and np.isfinite(heights[t])]
    if fitted:
        top = max(heights[t] for t in fitted)
        best = [t for t in fitted if heights[t] >= (1 - 1e-3) * top]
        return max(best, key=lambda t: (summaries[t].label == "right", summaries[t].n_depths))
    return max(range(len(summaries)), key=lambda t: summaries[t].n_depths)


def analyse_peaks(
    x: np.ndarray,
    z: np.ndarray,
    sigma_zz: np.ndarray,
    *,
    symmetric: bool,
    elliptic: bool = False,
    rel_prominence: float = 1e-2,
    fit_from_depth: float = 0.0,
) -> PeakAnalysis:
    """Peak tracks of a kernel and power-law fits of their positions and widths.

    The grid is cropped to ``|x| <= x_extent(x, sigma_zz)``. Widths are Gaussian
    fits, or half widths at half maximum for elliptic kernels (whose peaks
    have power-law flanks that a Gaussian fit would misread). Each track is
    fitted from ``fit_from_depth`` on when it has three depths there, else
    over its whole length. The headline exponents are those of
    :func:`main_track` (no position exponent for a central track).

    Parameters
    ----------
    x : ndarray, shape (nx,)
        Uniform grid centred on the load.
    z : ndarray, shape (nz,)
        Increasing depths.
    sigma_zz : ndarray, shape (nz, nx)
        The kernel.
    symmetric : bool
        The kernel is mirror symmetric (tracks linked within right, central
        and left classes; see :func:`track_peaks`).
    elliptic : bool
        Use ``"hwhm"`` widths.
    rel_prominence : float
        Smallest peak prominence, relative to the profile maximum.
    fit_from_depth : float
        Shallowest depth of the fits.

    Returns
    -------
    PeakAnalysis
    """
    x = real_array(x, "x")
    z = real_array(z, "z")
    sigma_zz = real_array(sigma_zz, "sigma_zz", ndim=2, shape=(z.size, x.size))
    symmetric = boolean(symmetric, "symmetric")
    width_method = "hwhm" if boolean(elliptic, "elliptic") else "gaussian"
    interval(rel_prominence, "rel_prominence", 0.0, 1.0, open_hi=True)
    fit_from_depth = nonnegative(fit_from_depth, "fit_from_depth")
    half = x_extent(x, sigma_zz)
    keep = np.abs(x) <= half
    xs = x[keep]
    tracks = track_peaks(
        xs,
        z,
        sigma_zz[:, keep],
        symmetric=symmetric,
        width_method=width_method,
        rel_prominence=rel_prominence,
        centre_tol=max(0.25 * (xs[1] - xs[0]), 1e-9),
    )
    summaries, fits = [], {}
    for t in range(len(tracks.labels)):
        summary, fits[t] = _fit_track(tracks, t, fit_from_depth)
        summaries.append(summary)
    summaries = tuple(summaries)
    main = main_track(tracks, summaries)
    head = summaries[main] if main is not None else None
    pos = head.position if head is not None and head.label != "central" else None
    width = head.width if head is not None else None
    exponents = PeakExponents(
        main_track=main,
        position_exponent=None if pos is None else pos.value,
        position_exponent_error=None if pos is None else pos.error,
        width_exponent=None if width is None else width.value,
        width_exponent_error=None if width is None else width.error,
        drift_c=None if head is None else head.drift_c,
        D_from_variance=None if head is None else head.D_from_variance,
        fit_from_depth=fit_from_depth,
        width_method=width_method,
        crossover_depth=tracks.crossover_depth,
        n_peaks_deepest=int(tracks.n_peaks[-1]),
        n_peaks=tuple(int(n) for n in tracks.n_peaks),
        tracks=summaries,
        converged=bool(
            width is not None
            and math.isfinite(width.error)
            and width.error < 0.05
            and width.n_points >= 3
        ),
        width_power_law=None if width is None else width.power_law,
        position_power_law=None if pos is None else pos.power_law,
    )
    return PeakAnalysis(tracks, fits, exponents, half)
