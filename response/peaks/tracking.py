"""Peaks at every depth of a kernel, linked into tracks across depth.

Tracks (:func:`track_peaks`) link the peaks of successive depths by nearest
position (optimal assignment) and report the depth from which on there are two
significant maxima. Two equal Gaussians of std ``s`` at ``+-a`` are bimodal iff
``a > s``, but just above that the dip is shallow, and a profile that is not
exactly symmetric counts its lower maximum only once the dip exceeds
``rel_prominence`` (scipy ignores a neighbour of exactly equal height when it
measures prominence, so an exactly symmetric pair counts as soon as it is
resolved on the grid). Scaling laws along a track are fitted by
:mod:`response.peaks.fits`; the optimal assignment
(:func:`scipy.optimize.linear_sum_assignment`) is imported when first used.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from fixedpoints.reprs import ShortRepr
from fixedpoints.validate import boolean, nonnegative, positive, real_array
from response.peaks.detect import find_peaks_at_depth
from response.peaks.estimates import check_grid
from response.peaks.fits import fit_linear, fit_power_law
from response.peaks.records import LinearFit, Peak, PowerLawFit

__all__ = ["PeakTracks", "track_peaks"]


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
    from scipy.optimize import linear_sum_assignment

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
    symmetric: bool = False,
    centre_tol: float | None = None,
    max_jump: float | None = None,
    **detect: Any,
) -> PeakTracks:
    """Peaks of ``sigma[i]`` at every depth ``z[i]``, linked into tracks.

    Each row is analysed by :func:`find_peaks_at_depth` (options ``detect``). Peaks at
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
    symmetric : bool
        Link within the right / central / left classes only.
    centre_tol : float, optional
        Half width of the central class and of the ``"central"`` label;
        default a quarter of the grid spacing.
    max_jump : float, optional
        Largest position change linked between successive depths (default no limit).
    **detect
        The options of :func:`find_peaks_at_depth` (``width_method``,
        ``rel_prominence``, ``overlap``, ``periodic``, ``shoulders``), with its
        defaults; it checks them.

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
    symmetric = boolean(symmetric, "symmetric")
    h = check_grid(x)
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

    peaks = tuple(find_peaks_at_depth(x, row, **detect) for row in sigma)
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
