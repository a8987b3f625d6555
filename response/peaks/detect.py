"""Peaks of one stress profile: positions, heights and widths.

Works on plain arrays, independently of how the profiles were computed. A profile
``f(x) = sigma_zz(x, z)`` at one depth is sampled on a uniform grid ``x`` (possibly
periodic). Hyperbolic kernels have two peaks near ``x = +-c z`` of width
``sqrt(2 D z + w0^2)``; elliptic ones a single central peak of width ``~ z``.

Peak finding (:func:`find_peaks_at_depth`)
------------------------------------------
1. *Maxima*: local maxima of ``f`` with topographic prominence at least
   ``rel_prominence * max(f)`` (:func:`scipy.signal.find_peaks`) and positive
   height. Small negative ripples and insignificant bumps are ignored this way;
   a narrow boundary-layer spike near ``z = 0`` is a genuine maximum and is
   reported if it is prominent enough; a spike only a sample or two wide is
   not resolved, and its width is then meaningless (flagged by a
   ``width_error`` comparable to or above the width). Raise
   ``rel_prominence`` or skip the shallowest depths to drop such spikes.
2. *Regions*: each maximum owns the samples between its neighbouring minima
   (the lowest sample between it and the next maximum; the lowest sample
   towards the grid end for the outermost ones).
3. *Position and height*: the position is the vertex of the parabola through
   the three samples at the maximum, fitted to ``log f`` (Gaussian
   interpolation, exact for a Gaussian) when the three samples are positive, to
   ``f`` otherwise; the height is the value there of the quartic through the
   five samples at the maximum (same scale). With
   ``width_method="gaussian"`` the fitted Gaussian centre and amplitude replace
   them.
4. *Width* (``width_method``):

   - ``"gaussian"``: least squares (:func:`scipy.optimize.curve_fit`) of
     ``sum_j a_j exp(-(x - m_j)^2 / (2 s_j^2))``, width ``s_j``, error the
     standard error of ``s_j`` from the covariance scaled by the residual
     variance (so zero for an exact Gaussian; model error of non-Gaussian
     peaks shows up through the residuals). Adjacent maxima whose separating
     minimum exceeds ``overlap`` times the lower of the two heights form one
     group, fitted jointly over the union of their regions (one component per
     maximum, plus one per shoulder when ``shoulders=True``); an isolated
     maximum is fitted alone over its region. Seeds: the vertex height, the
     vertex position (isolated) or the region's first moment (groups), and the
     region's moment width. There is no baseline term: the kernel is assumed
     to decay to zero, and negative ripples inside the region bias the fit
     slightly. If a fit fails or gives a component outside its region, that
     group falls back to ``"moment"``.
   - ``"hwhm"``: half width at half maximum, ``(x_right - x_left) / 2`` with
     ``f(x_{left,right}) = height / 2`` found inside the region by quartic
     interpolation through five samples; error ``|quartic - cubic|`` of the
     crossings plus the shift of the half level by ``|quartic - parabola|``
     at the vertex (a conservative estimate). If the half level is crossed on
     one side only (a dip above half maximum), that side's distance to the
     position is used; if on neither side, ``nan``.
   - ``"moment"``: ``sqrt`` of the second central moment of ``max(f, 0)`` over
     the region (rectangle rule, spectrally accurate for smooth peaks); error
     the change when each end of the region moves 10 % of the way towards the
     maximum (sensitivity to truncation, large for heavy tails). Every peak also carries this
     quantity as ``width_moment``, a cross-check of the other methods (biased
     for overlapping peaks, whose regions contain each other's tails).

5. *Shoulders* (``shoulders=True``, ``"gaussian"`` only): maxima of the
   curvature ``-f''`` (second differences) with ``f'' < 0``, prominence at least
   ``rel_prominence`` times the largest ``-f''`` and ``f >= rel_prominence * max
   f`` seed extra Gaussian components; each maximum claims the curvature
   maximum nearest to it, the rest are shoulders. Two equal Gaussians of std
   ``s`` at ``+-a`` show a flat top (two curvature maxima, one profile maximum)
   for ``0.742 s < a < s``.

The local estimates are in :mod:`response.peaks.estimates`, the Gaussian fits
in :mod:`response.peaks.gaussians`; :mod:`scipy.signal` is imported when a
profile is first analysed.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Literal

import numpy as np

from fixedpoints.validate import boolean, choice, interval, real_array
from response.peaks.estimates import check_grid, hwhm, refine_height, region_moments, vertex
from response.peaks.gaussians import fit_gaussians, shoulder_seeds
from response.peaks.records import Peak

__all__ = ["WidthMethod", "find_peaks_at_depth"]

WidthMethod = Literal["gaussian", "hwhm", "moment"]
_WIDTH_METHODS = ("gaussian", "hwhm", "moment")


def _check_options(
    width_method: str, rel_prominence: float, overlap: float, shoulders: bool
) -> None:
    """Validate the options of :func:`find_peaks_at_depth`."""
    choice(width_method, "width_method", _WIDTH_METHODS)
    interval(rel_prominence, "rel_prominence", 0.0, 1.0, open_hi=True)
    interval(overlap, "overlap", 0.0, 1.0)
    if boolean(shoulders, "shoulders") and width_method != "gaussian":
        raise ValueError("shoulders=True requires width_method='gaussian'")


def _peaks_on_grid(
    x: np.ndarray,
    f: np.ndarray,
    h: float,
    width_method: str,
    rel_prominence: float,
    overlap: float,
    shoulders: bool,
) -> list[Peak]:
    """Peaks of ``f`` on a non-periodic uniform grid (see module docstring)."""
    from scipy.signal import find_peaks

    fmax = float(f.max())
    if fmax <= 0:
        return []
    idx, props = find_peaks(f, height=0.0, prominence=rel_prominence * fmax)
    if idx.size == 0:
        return []
    prom = props["prominences"]
    # neighbouring minima: lowest sample between consecutive maxima, and towards the ends
    mins = [int(np.argmin(f[: idx[0] + 1]))]
    mins += [int(a + np.argmin(f[a : b + 1])) for a, b in zip(idx[:-1], idx[1:], strict=True)]
    mins += [int(idx[-1] + np.argmin(f[idx[-1] :]))]
    lo, hi = np.array(mins[:-1]), np.array(mins[1:])

    verts = [vertex(x, f, int(i)) for i in idx]
    moments = [
        region_moments(x, f, int(a), int(i), int(b)) for a, i, b in zip(lo, idx, hi, strict=True)
    ]

    def simple(method: str) -> list[Peak]:
        out = []
        for k, i in enumerate(idx):
            pos, height = verts[k]
            height, dh = refine_height(x, f, int(i), pos, height)
            if method == "hwhm":
                w, e = hwhm(x, f, int(i), int(lo[k]), int(hi[k]), pos, height, dh)
            else:
                w, e = moments[k][1:]
            out.append(
                Peak(
                    pos,
                    height,
                    w,
                    e,
                    method,
                    "maximum",
                    float(prom[k]),
                    (float(x[lo[k]]), float(x[hi[k]])),
                    moments[k][1],
                )
            )
        return out

    if width_method != "gaussian":
        return simple(width_method)

    # groups of overlapping maxima
    groups: list[list[int]] = [[0]]
    for k in range(1, idx.size):
        if f[lo[k]] > overlap * min(f[idx[k - 1]], f[idx[k]]):
            groups[-1].append(k)
        else:
            groups.append([k])
    extra = shoulder_seeds(x, f, h, rel_prominence, fmax) if shoulders else np.zeros(0, int)
    fallback = simple("moment")
    peaks: list[Peak] = []
    for g in groups:
        glo, ghi = int(lo[g[0]]), int(hi[g[-1]])
        seeds, kinds, owner = [], [], []
        cand = extra[(extra >= glo) & (extra <= ghi)]
        claimed = set()
        for k in g:
            if cand.size:
                claimed.add(int(cand[np.argmin(np.abs(cand - idx[k]))]))
        for k in g:
            mean, width = moments[k][:2]
            pos, height = verts[k]
            seeds.append((height, mean if len(g) > 1 else pos, width))
            kinds.append("maximum")
            owner.append(k)
        for c in cand:
            if int(c) in claimed:
                continue
            dist = np.min(np.abs(x[idx[g]] - x[c]))
            seeds.append((0.5 * f[c], x[c], max(0.5 * dist, 2 * h)))
            kinds.append("shoulder")
            owner.append(-1)
        fit = fit_gaussians(x, f, glo, ghi, seeds)
        if fit is None:
            peaks += [fallback[k] for k in g]
            continue
        p, err = fit
        method = "gaussian" if len(seeds) == 1 else "gaussian-sum"
        for j, kind in enumerate(kinds):
            k = owner[j]
            peaks.append(
                Peak(
                    float(p[j, 1]),
                    float(p[j, 0]),
                    float(p[j, 2]),
                    float(err[j, 2]),
                    method,
                    kind,
                    float(prom[k]) if k >= 0 else 0.0,
                    (float(x[lo[k]]), float(x[hi[k]]))
                    if k >= 0
                    else (float(x[glo]), float(x[ghi])),
                    moments[k][1] if k >= 0 else np.nan,
                )
            )
    return sorted(peaks, key=lambda pk: pk.position)


def _shift(peak: Peak, dx: float) -> Peak:
    """``peak`` moved by ``dx`` (position and bounds)."""
    lo, hi = peak.bounds
    return replace(peak, position=float(peak.position + dx), bounds=(lo + dx, hi + dx))


def find_peaks_at_depth(
    x: np.ndarray,
    profile: np.ndarray,
    *,
    width_method: WidthMethod = "gaussian",
    rel_prominence: float = 1e-3,
    overlap: float = 1e-4,
    periodic: bool = False,
    shoulders: bool = False,
) -> tuple[Peak, ...]:
    """Peaks of one profile ``f(x)``, sorted by position.

    Maxima with prominence at least ``rel_prominence * max(f)`` are kept;
    positions are refined below the grid spacing and widths measured by
    ``width_method`` (method and equations in the module docstring).

    Parameters
    ----------
    x : ndarray, shape (n,)
        Increasing uniform grid (``n >= 5``).
    profile : ndarray, shape (n,)
        Finite samples ``f(x)``.
    width_method : {"gaussian", "hwhm", "moment"}
        Gaussian least-squares ``sigma`` (jointly for overlapping peaks), half
        width at half maximum, or second-moment width.
    rel_prominence : float
        Minimum prominence relative to the global maximum, in ``[0, 1)``.
    overlap : float
        Adjacent maxima whose separating minimum exceeds ``overlap`` times the
        lower height are fitted jointly (``"gaussian"`` only), in ``[0, 1]``.
    periodic : bool
        Treat the grid as periodic with period ``n h``: the profile is rotated so
        that its lowest sample comes first, and positions are mapped back into
        ``[x[0], x[0] + n h)``.
    shoulders : bool
        Also fit Gaussian components at shoulders (``"gaussian"`` only).

    Returns
    -------
    tuple of Peak
        Empty when ``max(f) <= 0`` or no maximum is significant.

    Raises
    ------
    ValueError
        Non-uniform or non-increasing ``x``, mismatched shapes, NaN/inf, or an
        invalid option.

    Examples
    --------
    A Gaussian of std 2 centred at 1 is recovered exactly by the Gaussian fit:

    >>> import numpy as np
    >>> x = np.linspace(-10.0, 10.0, 401)
    >>> (peak,) = find_peaks_at_depth(x, np.exp(-0.5 * ((x - 1.0) / 2.0) ** 2))
    >>> peak.method, round(peak.position, 9), round(peak.width, 9), round(peak.height, 9)
    ('gaussian', 1.0, 2.0, 1.0)
    """
    x = real_array(x, "x")
    f = real_array(profile, "profile", ndim=None)
    periodic = boolean(periodic, "periodic")
    h = check_grid(x)
    if f.shape != x.shape:
        raise ValueError(f"profile shape {f.shape} does not match x shape {x.shape}")
    if not np.all(np.isfinite(f)):
        raise ValueError("profile contains NaN or inf")
    _check_options(width_method, rel_prominence, overlap, shoulders)
    if not periodic:
        return tuple(_peaks_on_grid(x, f, h, width_method, rel_prominence, overlap, shoulders))
    n = x.size
    period = n * h
    start = int(np.argmin(f))
    xr = x[0] + h * (start + np.arange(n))
    peaks = _peaks_on_grid(
        xr, np.roll(f, -start), h, width_method, rel_prominence, overlap, shoulders
    )
    out = [_shift(p, -period * np.floor((p.position - x[0]) / period)) for p in peaks]
    return tuple(sorted(out, key=lambda pk: pk.position))
