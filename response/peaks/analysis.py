"""Peaks of stress profiles: positions, widths, tracks across depth, scaling fits.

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

Tracks (:func:`track_peaks`) link the peaks of successive depths by nearest
position (optimal assignment) and report the depth from which on there are two
significant maxima. Two equal Gaussians of std ``s`` at ``+-a`` are bimodal iff
``a > s``, but just above that the dip is shallow, and a profile that is not
exactly symmetric counts its lower maximum only once the dip exceeds
``rel_prominence`` (scipy ignores a neighbour of exactly equal height when it
measures prominence, so an exactly symmetric pair counts as soon as it is
resolved on the grid). Scaling laws are fitted by :func:`fit_power_law` and
:func:`fit_linear`.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, replace
from typing import Literal

import numpy as np
from scipy.optimize import OptimizeWarning, curve_fit, linear_sum_assignment
from scipy.signal import find_peaks

from fixedpoints.reprs import ShortRepr
from fixedpoints.validate import boolean, choice, interval, nonnegative, positive, real_array
from response.util.values import error_line

__all__ = [
    "FitSummary",
    "LinearFit",
    "Peak",
    "PeakAnalysis",
    "PeakExponents",
    "PeakTracks",
    "PowerLawFit",
    "TrackSummary",
    "WidthMethod",
    "analyse_peaks",
    "find_peaks_at_depth",
    "fit_linear",
    "fit_power_law",
    "main_track",
    "track_peaks",
    "x_extent",
]

WidthMethod = Literal["gaussian", "hwhm", "moment"]
_WIDTH_METHODS = ("gaussian", "hwhm", "moment")
_UNIFORM_RTOL = 1e-6
_TRIM = 0.1


@dataclass(frozen=True)
class Peak:
    """One peak (or shoulder) of a profile.

    Attributes
    ----------
    position : float
        Sub-grid position: fitted Gaussian centre (``"gaussian"``, ``"gaussian-sum"``)
        or vertex of the three-point (log-)parabola (``"hwhm"``, ``"moment"``).
    height : float
        Fitted Gaussian amplitude, or the five-point quartic at ``position``.
    width : float
        Width by ``method`` (Gaussian ``sigma``, half width at half maximum, or
        ``sqrt`` of the second central moment).
    width_error : float
        Estimated error of ``width`` (see the module docstring per method).
    method : str
        ``"gaussian"`` (isolated fit), ``"gaussian-sum"`` (joint fit of an
        overlapping group), ``"hwhm"`` or ``"moment"``.
    kind : str
        ``"maximum"`` or ``"shoulder"`` (a Gaussian component without its own
        maximum).
    prominence : float
        Topographic prominence of the maximum (0 for a shoulder).
    bounds : tuple of float
        ``(x_left, x_right)``: the peak's region between its neighbouring minima
        (for a shoulder, the region of its group).
        On a periodic grid it is shifted by the same period as ``position`` and
        may reach past the grid ends.
    width_moment : float
        Second-moment width over the peak's own region (cross-check); ``nan``
        for a shoulder.
    """

    position: float
    height: float
    width: float
    width_error: float
    method: str
    kind: str
    prominence: float
    bounds: tuple[float, float]
    width_moment: float


@dataclass(frozen=True)
class PowerLawFit:
    """Least-squares fit ``y = prefactor * z**exponent``.

    Attributes
    ----------
    exponent, exponent_error : float
        ``b`` and its standard error.
    prefactor, prefactor_error : float
        ``A`` and its standard error (``A * se(log A)``).
    residual : float
        Root mean square of the residuals of ``log y`` (a relative misfit).
    n_points : int
        Number of points fitted.
    """

    exponent: float
    exponent_error: float
    prefactor: float
    prefactor_error: float
    residual: float
    n_points: int


@dataclass(frozen=True)
class LinearFit:
    """Least-squares fit ``y = slope * z + intercept``.

    Attributes
    ----------
    slope, slope_error, intercept, intercept_error : float
        Parameters and their standard errors.
    residual : float
        Root mean square of the residuals of ``y``.
    n_points : int
        Number of points fitted.
    """

    slope: float
    slope_error: float
    intercept: float
    intercept_error: float
    residual: float
    n_points: int


# ---------------------------------------------------------------- validation


def _check_grid(x: np.ndarray, name: str = "x") -> float:
    """Validate a finite, increasing, uniform 1-D grid; return its spacing."""
    if x.ndim != 1 or x.size < 5:
        raise ValueError(f"{name} must be 1-D with at least 5 points, got shape {x.shape}")
    if not np.all(np.isfinite(x)):
        raise ValueError(f"{name} contains NaN or inf")
    dx = np.diff(x)
    h = float(dx.mean())
    if h <= 0 or np.max(np.abs(dx - h)) > _UNIFORM_RTOL * h:
        raise ValueError(f"{name} must be increasing and uniformly spaced")
    return h


def _check_options(
    width_method: str, rel_prominence: float, overlap: float, shoulders: bool
) -> None:
    """Validate the options of :func:`find_peaks_at_depth`."""
    choice(width_method, "width_method", _WIDTH_METHODS)
    interval(rel_prominence, "rel_prominence", 0.0, 1.0, open_hi=True)
    interval(overlap, "overlap", 0.0, 1.0)
    if boolean(shoulders, "shoulders") and width_method != "gaussian":
        raise ValueError("shoulders=True requires width_method='gaussian'")


# ----------------------------------------------------------- local estimates


def _vertex(x: np.ndarray, f: np.ndarray, i: int) -> tuple[float, float]:
    """Vertex ``(position, value)`` of the parabola through samples ``i-1, i, i+1``.

    The parabola is fitted to ``log f`` when the three samples are positive.
    """
    y = f[i - 1 : i + 2]
    use_log = bool(np.all(y > 0))
    if use_log:
        y = np.log(y)
    curv = y[0] - 2.0 * y[1] + y[2]
    slope = 0.5 * (y[2] - y[0])
    t = -slope / curv if curv < 0 else 0.0
    value = y[1] + 0.5 * slope * t
    h = x[i + 1] - x[i]
    return float(x[i] + t * h), float(np.exp(value) if use_log else value)


def _moments(x: np.ndarray, f: np.ndarray, lo: int, i: int, hi: int) -> tuple[float, float, float]:
    """Mean, second-moment width and trim sensitivity of ``max(f, 0)`` on ``[lo, hi]``.

    The sensitivity is the change of the width when each end of the region is
    moved 10 % of the way towards the maximum sample ``i``.
    """

    def moments(a: int, b: int) -> tuple[float, float]:
        w = np.clip(f[a : b + 1], 0.0, None)
        total = w.sum()
        if total <= 0:
            return np.nan, np.nan
        mu = np.sum(w * x[a : b + 1]) / total
        return float(mu), float(np.sqrt(np.sum(w * (x[a : b + 1] - mu) ** 2) / total))

    mean, full = moments(lo, hi)
    trimmed = moments(lo + int(_TRIM * (i - lo)), hi - int(_TRIM * (hi - i)))[1]
    return mean, full, abs(full - trimmed)


def _crossing(
    x: np.ndarray, f: np.ndarray, j: int, level: float, lo: int, hi: int
) -> tuple[float, float]:
    """Crossing of ``level`` between samples ``j`` and ``j + 1``: estimate and error.

    Quartic interpolation through the five samples ``j-2 .. j+2`` (window kept
    inside ``[lo, hi]``); the error is its difference from the cubic through
    ``j-1 .. j+2``. Lower orders where the region has fewer samples.
    """
    h = x[j + 1] - x[j]
    t_lin = (level - f[j]) / (f[j + 1] - f[j])

    def root(m: int) -> float:
        m = min(m, hi - lo + 1)
        if m <= 2:
            return t_lin
        start = min(max(j - (m - 1) // 2, lo), hi - m + 1)
        idx = np.arange(start, start + m)
        t = (x[idx] - x[j]) / h
        coef = np.polynomial.polynomial.polyfit(t, f[idx] - level, m - 1)
        r = np.polynomial.polynomial.polyroots(coef)
        r = r[(np.abs(r.imag) < 1e-9) & (r.real > -1e-9) & (r.real < 1 + 1e-9)].real
        return float(r[np.argmin(np.abs(r - t_lin))]) if r.size else t_lin

    t5 = root(5)
    return float(x[j] + t5 * h), float(abs(t5 - root(4)) * h)


def _refine_height(
    x: np.ndarray, f: np.ndarray, i: int, position: float, height: float
) -> tuple[float, float]:
    """Height at ``position`` from the quartic through samples ``i-2 .. i+2``, and error.

    Same scale (``log f`` or ``f``) as :func:`_vertex`. The error estimate is the
    change from the parabola's value, ``|q(position) - height|`` (conservative:
    the quartic is the more accurate of the two). Near the grid ends or with
    non-positive samples in a log fit the parabola's value is kept, error 0.
    """
    if i < 2 or i > f.size - 3:
        return height, 0.0
    y = f[i - 2 : i + 3]
    use_log = bool(np.all(f[i - 1 : i + 2] > 0))
    if use_log and not np.all(y > 0):
        return height, 0.0
    t = (x[i - 2 : i + 3] - x[i]) / (x[i + 1] - x[i])
    coef = np.polynomial.polynomial.polyfit(t, np.log(y) if use_log else y, 4)
    q = np.polynomial.polynomial.polyval((position - x[i]) / (x[i + 1] - x[i]), coef)
    q = float(np.exp(q) if use_log else q)
    return q, abs(q - height)


def _hwhm(
    x: np.ndarray,
    f: np.ndarray,
    i: int,
    lo: int,
    hi: int,
    position: float,
    height: float,
    height_error: float,
) -> tuple[float, float]:
    """Half width at half maximum inside ``[lo, hi]`` around the maximum sample ``i``.

    Error: crossing interpolation errors (in quadrature, halved) plus
    ``height_error / (2 |f'|)`` at the crossings (it shifts both sides alike).
    """
    h = x[1] - x[0]
    level = 0.5 * height
    dist, cross, slope = [], [], []
    right = np.nonzero(f[i : hi + 1] < level)[0]
    if right.size:
        j = i + right[0] - 1
        xr, er = _crossing(x, f, j, level, lo, hi)
        dist.append(xr - position)
        cross.append(er)
        slope.append(abs(f[j + 1] - f[j]) / h)
    left = np.nonzero(f[lo : i + 1][::-1] < level)[0]
    if left.size:
        j = i - left[0]
        xl, el = _crossing(x, f, j, level, lo, hi)
        dist.append(position - xl)
        cross.append(el)
        slope.append(abs(f[j + 1] - f[j]) / h)
    if not dist:
        return np.nan, np.nan
    n = len(dist)
    err = float(np.sqrt(np.sum(np.square(cross)))) / n
    err += 0.5 * height_error * float(np.mean(1.0 / np.array(slope)))
    return float(np.mean(dist)), err


# ------------------------------------------------------------- Gaussian fits


def _gauss_sum(x: np.ndarray, *p: float) -> np.ndarray:
    """``sum_j a_j exp(-(x - m_j)^2 / (2 s_j^2))`` with ``p = (a_1, m_1, s_1, ...)``."""
    out = np.zeros_like(x)
    for a, m, s in zip(p[0::3], p[1::3], p[2::3], strict=True):
        out += a * np.exp(-0.5 * ((x - m) / s) ** 2)
    return out


def _gauss_sum_jac(x: np.ndarray, *p: float) -> np.ndarray:
    """Jacobian of :func:`_gauss_sum` with respect to ``p``, shape ``(len(x), len(p))``."""
    cols = []
    for a, m, s in zip(p[0::3], p[1::3], p[2::3], strict=True):
        u = (x - m) / s
        g = np.exp(-0.5 * u**2)
        cols += [g, a * g * u / s, a * g * u**2 / s]
    return np.stack(cols, axis=1)


def _fit_gaussians(
    x: np.ndarray, f: np.ndarray, lo: int, hi: int, seeds: list[tuple[float, float, float]]
) -> tuple[np.ndarray, np.ndarray] | None:
    """Joint Gaussian fit on ``[lo, hi]`` from seeds ``(a, m, s)``; ``None`` on failure.

    A region with fewer than ``3 k + 2`` samples is widened to that many.
    Returns ``(params, errors)`` with shape ``(k, 3)`` each.
    """
    k = len(seeds)
    need = 3 * k + 2
    if x.size < need:
        return None
    if hi - lo + 1 < need:
        lo = max(0, min((lo + hi) // 2 - need // 2, x.size - need))
        hi = lo + need - 1
    xs, fs = x[lo : hi + 1], f[lo : hi + 1]
    p0 = np.asarray(seeds, dtype=float).ravel()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", OptimizeWarning)
            warnings.simplefilter("ignore", RuntimeWarning)
            p, cov = curve_fit(
                _gauss_sum, xs, fs, p0=p0, jac=_gauss_sum_jac, ftol=1e-12, xtol=1e-12, gtol=1e-12
            )
    except (RuntimeError, ValueError):
        return None
    p = p.reshape(k, 3)
    p[:, 2] = np.abs(p[:, 2])
    err = np.sqrt(np.abs(np.diag(cov))).reshape(k, 3)
    ok = (
        np.all(np.isfinite(p))
        and np.all(p[:, 0] > 0)
        and np.all(p[:, 2] > 0)
        and np.all((p[:, 1] >= x[lo]) & (p[:, 1] <= x[hi]))
        and np.all(p[:, 2] < x[hi] - x[lo])
    )
    return (p, err) if ok else None


def _shoulder_seeds(
    x: np.ndarray, f: np.ndarray, h: float, rel_prominence: float, fmax: float
) -> np.ndarray:
    """Sample indices of significant maxima of ``-f''`` where ``f'' < 0``."""
    d2 = (f[:-2] - 2.0 * f[1:-1] + f[2:]) / h**2
    neg = -d2
    top = neg.max()
    if top <= 0:
        return np.zeros(0, dtype=int)
    idx, _ = find_peaks(neg, height=0.0, prominence=rel_prominence * top)
    idx = idx + 1
    return idx[f[idx] >= rel_prominence * fmax]


# --------------------------------------------------------------- peak finding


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

    verts = [_vertex(x, f, int(i)) for i in idx]
    moments = [_moments(x, f, int(a), int(i), int(b)) for a, i, b in zip(lo, idx, hi, strict=True)]

    def simple(method: str) -> list[Peak]:
        out = []
        for k, i in enumerate(idx):
            pos, height = verts[k]
            height, dh = _refine_height(x, f, int(i), pos, height)
            if method == "hwhm":
                w, e = _hwhm(x, f, int(i), int(lo[k]), int(hi[k]), pos, height, dh)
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
    extra = _shoulder_seeds(x, f, h, rel_prominence, fmax) if shoulders else np.zeros(0, int)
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
        fit = _fit_gaussians(x, f, glo, ghi, seeds)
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
    """
    x = real_array(x, "x")
    f = real_array(profile, "profile", ndim=None)
    periodic = boolean(periodic, "periodic")
    h = _check_grid(x)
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


# --------------------------------------------------------------------- tracks


@dataclass(frozen=True, eq=False, repr=False)
class PeakTracks(ShortRepr):
    """Peaks at every depth, linked into tracks.

    Attributes
    ----------
    z : ndarray, shape (nz,)
        Depths.
    peaks : tuple of tuple of Peak
        Peaks at each depth (maxima and, if requested, shoulders).
    n_peaks : ndarray of int, shape (nz,)
        Number of maxima (shoulders excluded) at each depth.
    tracks : ndarray of int, shape (n_tracks, nz)
        ``tracks[t, i]`` indexes ``peaks[i]``, ``-1`` where track ``t`` is absent.
        Tracks are contiguous in depth and ordered by first depth, then position.
    labels : tuple of str
        Per track: ``"right"`` (all positions ``> centre_tol``), ``"left"`` (all
        ``< -centre_tol``), ``"central"`` (all ``|x| <= centre_tol``) or ``"mixed"``.
    crossover_depth : float
        Depth from which on every depth has exactly two maxima: linear
        interpolation in ``z`` of the zero of the normalised curvature
        ``f''/max f`` (at the single maximum at the shallower bracketing depth,
        at the minimum between the two maxima at the deeper one; second
        differences at the samples). Equal to the deeper bracketing depth when
        the shallower one does not have exactly one maximum or the curvature
        does not change sign, ``z[0]`` when every depth has two, ``nan`` when the
        deepest does not.
    crossover_bracket : tuple of float
        ``(z[i-1], z[i])`` with ``i`` the first index of the final two-peak run;
        ``(nan, z[0])`` or ``(nan, nan)`` in the edge cases above.
    """

    z: np.ndarray
    peaks: tuple[tuple[Peak, ...], ...]
    n_peaks: np.ndarray
    tracks: np.ndarray
    labels: tuple[str, ...]
    crossover_depth: float
    crossover_bracket: tuple[float, float]

    def track_index(self, track: int | str) -> int:
        """Index of ``track``: an index, or the longest track with that label."""
        if isinstance(track, str):
            cand = [t for t, lab in enumerate(self.labels) if lab == track]
            if not cand:
                raise ValueError(f"track: no track labelled {track!r} (labels: {self.labels})")
            lengths = [(self.tracks[t] >= 0).sum() for t in cand]
            return cand[int(np.argmax(lengths))]
        t = int(track)
        if not 0 <= t < self.tracks.shape[0]:
            raise ValueError(f"track index {t} out of range [0, {self.tracks.shape[0]})")
        return t

    def _field(self, track: int | str, name: str) -> np.ndarray:
        """Attribute ``name`` of the peaks along ``track``, ``nan`` where absent."""
        row = self.tracks[self.track_index(track)]
        return np.array(
            [getattr(self.peaks[i][j], name) if j >= 0 else np.nan for i, j in enumerate(row)]
        )

    def positions(self, track: int | str) -> np.ndarray:
        """Positions along ``track`` vs depth, ``nan`` where absent."""
        return self._field(track, "position")

    def widths(self, track: int | str) -> np.ndarray:
        """Widths along ``track`` vs depth, ``nan`` where absent."""
        return self._field(track, "width")

    def width_errors(self, track: int | str) -> np.ndarray:
        """Width errors along ``track`` vs depth, ``nan`` where absent."""
        return self._field(track, "width_error")

    def heights(self, track: int | str) -> np.ndarray:
        """Heights along ``track`` vs depth, ``nan`` where absent."""
        return self._field(track, "height")

    def _select(self, y: np.ndarray, z_min: float | None, z_max: float | None) -> np.ndarray:
        """Mask of depths in ``[z_min, z_max]`` where ``y`` is finite."""
        keep = np.isfinite(y)
        if z_min is not None:
            keep &= self.z >= z_min
        if z_max is not None:
            keep &= self.z <= z_max
        return keep

    def fit_positions(
        self, track: int | str, *, z_min: float | None = None, z_max: float | None = None
    ) -> PowerLawFit:
        """Power law ``|position| = A z^a`` over ``z_min <= z <= z_max`` where present."""
        y = np.abs(self.positions(track))
        keep = self._select(y, z_min, z_max)
        return fit_power_law(self.z[keep], y[keep])

    def fit_widths(
        self,
        track: int | str,
        *,
        z_min: float | None = None,
        z_max: float | None = None,
        weighted: bool = False,
    ) -> PowerLawFit:
        """Power law ``width = A z^b``; ``weighted`` uses ``width_error`` as ``sigma_y``."""
        y = self.widths(track)
        keep = self._select(y, z_min, z_max)
        sigma = self.width_errors(track)[keep] if weighted else None
        return fit_power_law(self.z[keep], y[keep], sigma)

    def fit_drift(
        self, track: int | str, *, z_min: float | None = None, z_max: float | None = None
    ) -> LinearFit:
        """Straight line ``position = c z + b`` (``c`` the drift, ``b = -x0``)."""
        y = self.positions(track)
        keep = self._select(y, z_min, z_max)
        return fit_linear(self.z[keep], y[keep])

    def fit_variance(
        self,
        track: int | str,
        *,
        z_min: float | None = None,
        z_max: float | None = None,
        weighted: bool = False,
    ) -> LinearFit:
        """Straight line ``width^2 = 2 D z + w0^2``: ``slope = 2 D``, ``intercept = w0^2``.

        ``weighted`` uses ``sigma_y = 2 width width_error``.
        """
        w = self.widths(track)
        keep = self._select(w, z_min, z_max)
        sigma = 2 * w[keep] * self.width_errors(track)[keep] if weighted else None
        return fit_linear(self.z[keep], w[keep] ** 2, sigma)


def _link(positions: list[np.ndarray], max_jump: float) -> list[list[tuple[int, int]]]:
    """Nearest-position continuation: list of tracks, each a list of ``(depth, index)``."""
    tracks: list[list[tuple[int, int]]] = []
    active: list[int] = []
    for i, q in enumerate(positions):
        new_active = []
        matched = np.zeros(q.size, dtype=bool)
        if active and q.size:
            p = np.array([positions[tracks[t][-1][0]][tracks[t][-1][1]] for t in active])
            cost = np.abs(p[:, None] - q[None, :])
            rows, cols = linear_sum_assignment(cost)
            for r, c in zip(rows, cols, strict=True):
                if cost[r, c] <= max_jump:
                    tracks[active[r]].append((i, int(c)))
                    new_active.append(active[r])
                    matched[c] = True
        for c in np.nonzero(~matched)[0]:
            tracks.append([(i, int(c))])
            new_active.append(len(tracks) - 1)
        active = new_active
    return tracks


def _climb(f: np.ndarray, x: np.ndarray, position: float) -> int:
    """Local-maximum sample reached uphill from the sample nearest ``position``."""
    j = int(np.argmin(np.abs(x - position)))
    while True:
        nb = [k for k in (j - 1, j + 1) if 0 <= k < f.size and f[k] > f[j]]
        if not nb:
            return j
        j = max(nb, key=lambda k: f[k])


def _crossover(
    x: np.ndarray,
    sigma: np.ndarray,
    z: np.ndarray,
    n_peaks: np.ndarray,
    peaks: tuple[tuple[Peak, ...], ...],
) -> tuple[float, tuple[float, float]]:
    """Crossover depth and bracket (definitions in :class:`PeakTracks`)."""
    nz = len(z)
    if n_peaks[-1] != 2:
        return np.nan, (np.nan, np.nan)
    i = nz - 1
    while i > 0 and n_peaks[i - 1] == 2:
        i -= 1
    if i == 0:
        return float(z[0]), (np.nan, float(z[0]))
    bracket = (float(z[i - 1]), float(z[i]))
    if n_peaks[i - 1] != 1:
        return float(z[i]), bracket

    def curvature(f: np.ndarray, j: int) -> float:
        j = min(max(j, 1), f.size - 2)
        return (f[j - 1] - 2 * f[j] + f[j + 1]) / f.max()

    f1, f2 = sigma[i - 1], sigma[i]
    (j1,) = [_climb(f1, x, p.position) for p in peaks[i - 1] if p.kind == "maximum"]
    a, b = sorted(_climb(f2, x, p.position) for p in peaks[i] if p.kind == "maximum")
    j2 = a + int(np.argmin(f2[a : b + 1]))
    c1, c2 = curvature(f1, int(j1)), curvature(f2, int(j2))
    if not (c1 < 0 < c2):
        return float(z[i]), bracket
    t = -c1 / (c2 - c1)
    return float(z[i - 1] + t * (z[i] - z[i - 1])), bracket


def track_peaks(
    x: np.ndarray,
    z: np.ndarray,
    sigma: np.ndarray,
    *,
    width_method: WidthMethod = "gaussian",
    rel_prominence: float = 1e-3,
    overlap: float = 1e-4,
    periodic: bool = False,
    shoulders: bool = False,
    symmetric: bool = False,
    centre_tol: float | None = None,
    max_jump: float | None = None,
) -> PeakTracks:
    """Peaks of ``sigma[i]`` at every depth ``z[i]``, linked into tracks.

    Each row is analysed by :func:`find_peaks_at_depth` (same options). Peaks at
    successive depths are linked by an optimal assignment minimising ``sum |dx|``
    (:func:`scipy.optimize.linear_sum_assignment`); a pair further apart than
    ``max_jump`` is not linked, an unlinked peak starts a new track, and a track
    ends at its first depth without a partner. With ``symmetric=True`` (mirror
    symmetric kernels) peaks are first split into right (``x > centre_tol``),
    central and left classes and linked only within a class, so the central
    shallow peak, the right track ``x ~ +c z`` and its mirror are separate tracks.
    See :class:`PeakTracks` for the crossover depth.

    Parameters
    ----------
    x : ndarray, shape (n,)
        Increasing uniform grid.
    z : ndarray, shape (nz,)
        Strictly increasing depths.
    sigma : ndarray, shape (nz, n)
        Profiles, ``sigma[i] = f(x, z[i])``.
    width_method, rel_prominence, overlap, periodic, shoulders
        As in :func:`find_peaks_at_depth`.
    symmetric : bool
        Link within the right / central / left classes only.
    centre_tol : float, optional
        Half width of the central class and of the ``"central"`` label;
        default a quarter of the grid spacing.
    max_jump : float, optional
        Largest position change linked between successive depths (default no limit).

    Returns
    -------
    PeakTracks

    Raises
    ------
    ValueError
        Bad grids, ``sigma`` not of shape ``(len(z), len(x))``, NaN/inf, bad options.
    """
    x = real_array(x, "x")
    z = real_array(z, "z")
    sigma = real_array(sigma, "sigma", ndim=2)
    periodic = boolean(periodic, "periodic")
    symmetric = boolean(symmetric, "symmetric")
    h = _check_grid(x)
    if z.ndim != 1 or z.size < 1:
        raise ValueError(f"z must be 1-D and non-empty, got shape {z.shape}")
    if not np.all(np.isfinite(z)):
        raise ValueError("z contains NaN or inf")
    if np.any(np.diff(z) <= 0):
        raise ValueError("z must be strictly increasing")
    if sigma.shape != (z.size, x.size):
        raise ValueError(f"sigma shape {sigma.shape} is not (len(z), len(x)) = {(z.size, x.size)}")
    if not np.all(np.isfinite(sigma)):
        raise ValueError("sigma contains NaN or inf")
    tol = 0.25 * h if centre_tol is None else nonnegative(centre_tol, "centre_tol")
    jump = np.inf if max_jump is None else positive(max_jump, "max_jump")

    peaks = tuple(
        find_peaks_at_depth(
            x,
            row,
            width_method=width_method,
            rel_prominence=rel_prominence,
            overlap=overlap,
            periodic=periodic,
            shoulders=shoulders,
        )
        for row in sigma
    )
    n_peaks = np.array([sum(p.kind == "maximum" for p in row) for row in peaks], dtype=int)
    pos = [np.array([p.position for p in row]) for row in peaks]

    if symmetric:
        raw: list[list[tuple[int, int]]] = []
        for cls in (lambda q: q < -tol, lambda q: np.abs(q) <= tol, lambda q: q > tol):
            sel = [np.nonzero(cls(q))[0] for q in pos]
            sub = _link([q[s] for q, s in zip(pos, sel, strict=True)], jump)
            raw += [[(i, int(sel[i][j])) for i, j in tr] for tr in sub]
    else:
        raw = _link(pos, jump)
    raw.sort(key=lambda tr: (tr[0][0], pos[tr[0][0]][tr[0][1]]))

    tracks = np.full((len(raw), z.size), -1, dtype=int)
    labels = []
    for t, tr in enumerate(raw):
        q = np.array([pos[i][j] for i, j in tr])
        for i, j in tr:
            tracks[t, i] = j
        if np.all(q > tol):
            labels.append("right")
        elif np.all(q < -tol):
            labels.append("left")
        elif np.all(np.abs(q) <= tol):
            labels.append("central")
        else:
            labels.append("mixed")
    tracks.setflags(write=False)
    z = z.copy()
    z.setflags(write=False)
    n_peaks.setflags(write=False)
    depth, bracket = _crossover(x, sigma, z, n_peaks, peaks)
    return PeakTracks(z, peaks, n_peaks, tracks, tuple(labels), depth, bracket)


# ----------------------------------------------------------------------- fits


def _check_xy(
    z: np.ndarray, y: np.ndarray, sigma_y: np.ndarray | None, name_z: str = "z"
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Validate fit data: equal 1-D shapes, at least 3 finite points, positive errors."""
    z = real_array(z, name_z)
    y = real_array(y, "y")
    if z.ndim != 1 or y.shape != z.shape:
        raise ValueError(f"{name_z} and y must be 1-D of equal length, got {z.shape}, {y.shape}")
    if z.size < 3:
        raise ValueError(f"need at least 3 points to fit with errors, got {z.size}")
    if not (np.all(np.isfinite(z)) and np.all(np.isfinite(y))):
        raise ValueError(f"{name_z} or y contains NaN or inf")
    s = None
    if sigma_y is not None:
        s = real_array(sigma_y, "sigma_y")
        if s.shape != z.shape:
            raise ValueError(f"sigma_y shape {s.shape} does not match {z.shape}")
        if not (np.all(np.isfinite(s)) and np.all(s > 0)):
            raise ValueError("sigma_y must be finite and positive")
    return z, y, s


def _weighted_line(
    u: np.ndarray, v: np.ndarray, s: np.ndarray | None, absolute_sigma: bool
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``v = p0 + p1 u`` by weighted least squares; parameters, covariance, residuals."""
    w = np.ones_like(u) if s is None else 1.0 / s
    X = np.stack([np.ones_like(u), u], axis=1)
    Xw, vw = X * w[:, None], v * w
    p, *_ = np.linalg.lstsq(Xw, vw, rcond=None)
    r = v - X @ p
    cov = np.linalg.inv(Xw.T @ Xw)
    if s is None or not absolute_sigma:
        cov = cov * (np.sum((r * w) ** 2) / (u.size - 2))
    return p, cov, r


def fit_power_law(
    z: np.ndarray,
    y: np.ndarray,
    sigma_y: np.ndarray | None = None,
    *,
    absolute_sigma: bool = False,
) -> PowerLawFit:
    """Fit ``y = A z^b`` by linear least squares of ``log y = log A + b log z``.

    With ``sigma_y`` the points are weighted by ``1 / sigma_log``,
    ``sigma_log = sigma_y / y`` (first-order propagation). The covariance
    ``(X^T W X)^-1`` is scaled by the reduced chi-square ``sum (w r)^2 / (n - 2)``
    unless ``absolute_sigma`` (then ``sigma_y`` are taken as absolute errors).
    ``prefactor_error = A se(log A)``.

    Parameters
    ----------
    z, y : ndarray, shape (n,)
        Positive, finite, ``n >= 3``.
    sigma_y : ndarray, shape (n,), optional
        Positive standard errors of ``y``.
    absolute_sigma : bool
        Do not rescale the covariance by the residuals.

    Returns
    -------
    PowerLawFit

    Raises
    ------
    ValueError
        Shapes, fewer than 3 points, NaN/inf, or non-positive ``z``, ``y``, ``sigma_y``.
    """
    z, y, s = _check_xy(z, y, sigma_y)
    absolute_sigma = boolean(absolute_sigma, "absolute_sigma")
    if np.any(z <= 0):
        raise ValueError("z must be positive for a power-law fit")
    if np.any(y <= 0):
        raise ValueError("y must be positive for a power-law fit")
    ly = np.log(y)
    p, cov, r = _weighted_line(np.log(z), ly, None if s is None else s / y, absolute_sigma)
    a = float(np.exp(p[0]))
    return PowerLawFit(
        exponent=float(p[1]),
        exponent_error=float(np.sqrt(cov[1, 1])),
        prefactor=a,
        prefactor_error=a * float(np.sqrt(cov[0, 0])),
        residual=float(np.sqrt(np.mean(r**2))),
        n_points=int(z.size),
    )


def fit_linear(
    z: np.ndarray,
    y: np.ndarray,
    sigma_y: np.ndarray | None = None,
    *,
    absolute_sigma: bool = False,
) -> LinearFit:
    """Fit ``y = slope z + intercept`` by (weighted) linear least squares.

    Used for ``x = c z - x0`` and ``width^2 = 2 D z + w0^2``. Standard errors from
    ``(X^T W X)^-1``, scaled by the reduced chi-square unless ``absolute_sigma``.

    Parameters
    ----------
    z, y : ndarray, shape (n,)
        Finite, ``n >= 3``.
    sigma_y : ndarray, shape (n,), optional
        Positive standard errors of ``y`` (weights ``1 / sigma_y^2``).
    absolute_sigma : bool
        Do not rescale the covariance by the residuals.

    Returns
    -------
    LinearFit

    Raises
    ------
    ValueError
        Shapes, fewer than 3 points, NaN/inf, non-positive ``sigma_y``.
    """
    z, y, s = _check_xy(z, y, sigma_y)
    absolute_sigma = boolean(absolute_sigma, "absolute_sigma")
    p, cov, r = _weighted_line(z, y, s, absolute_sigma)
    return LinearFit(
        slope=float(p[1]),
        slope_error=float(np.sqrt(cov[1, 1])),
        intercept=float(p[0]),
        intercept_error=float(np.sqrt(cov[0, 0])),
        residual=float(np.sqrt(np.mean(r**2))),
        n_points=int(z.size),
    )


# ------------------------------------------------------------ kernel analysis


@dataclass(frozen=True)
class FitSummary:
    """A power-law fit of one track, as the report lists it.

    Attributes
    ----------
    value, error : float
        Exponent and its standard error.
    prefactor : float
        ``A`` of ``A z^value``.
    n_points : int
        Depths used.
    """

    value: float
    error: float
    prefactor: float
    n_points: int

    @classmethod
    def of(cls, fit: PowerLawFit) -> FitSummary:
        """The summary of ``fit``."""
        return cls(fit.exponent, fit.exponent_error, fit.prefactor, fit.n_points)


@dataclass(frozen=True)
class TrackSummary:
    """Fits of one peak track (``None`` where a fit failed; why in ``fit_errors``).

    Attributes
    ----------
    track : int
        Index into :attr:`PeakTracks.tracks`.
    label : str
        ``"right"``, ``"left"``, ``"central"`` or ``"mixed"``.
    z_range : tuple of float
        First and last depth of the track.
    n_depths : int
        Depths where the track is present.
    position, width : FitSummary or None
        ``|x| = A z^a`` and ``width = B z^b``.
    drift_c, drift_c_error : float or None
        Slope of ``x = c z + b`` and its error.
    D_from_variance, D_from_variance_error : float or None
        Half the slope of ``width^2 = 2 D z + w^2`` and its error.
    fit_errors : tuple of str
        One line per failed fit.
    """

    track: int
    label: str
    z_range: tuple[float, float]
    n_depths: int
    position: FitSummary | None = None
    width: FitSummary | None = None
    drift_c: float | None = None
    drift_c_error: float | None = None
    D_from_variance: float | None = None
    D_from_variance_error: float | None = None
    fit_errors: tuple[str, ...] = ()


@dataclass(frozen=True)
class PeakExponents:
    """Headline exponents (from the main track) and every track's fits.

    Attributes
    ----------
    main_track : int or None
        The track the headline values come from (see :func:`analyse_peaks`).
    position_exponent, position_exponent_error : float or None
        ``|x_peak| ~ z^a`` (None for a central main track).
    width_exponent, width_exponent_error : float or None
        ``width ~ z^b``.
    drift_c, D_from_variance : float or None
        The main track's drift and variance growth.
    fit_from_depth : float
        Fits use depths from here on (where a track has three of them).
    width_method : str
        ``"gaussian"`` or ``"hwhm"``.
    crossover_depth : float
        See :attr:`PeakTracks.crossover_depth`.
    n_peaks_deepest : int
        Maxima at the deepest depth.
    n_peaks : tuple of int
        Maxima at every depth.
    tracks : tuple of TrackSummary
        Every track's fits.
    converged : bool
        The main track's width exponent has an error below 0.05 from three
        depths or more.
    """

    main_track: int | None
    position_exponent: float | None
    position_exponent_error: float | None
    width_exponent: float | None
    width_exponent_error: float | None
    drift_c: float | None
    D_from_variance: float | None
    fit_from_depth: float
    width_method: str
    crossover_depth: float
    n_peaks_deepest: int
    n_peaks: tuple[int, ...]
    tracks: tuple[TrackSummary, ...]
    converged: bool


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
    )
    return PeakAnalysis(tracks, fits, exponents, half)
