"""Result records of the peak stage: peaks, fits and their summaries.

Frozen dataclasses holding values only (no computation beyond
:meth:`FitSummary.of`), shared by the detection (:mod:`response.peaks.detect`),
the fits (:mod:`response.peaks.fits`), the tracks
(:mod:`response.peaks.tracking`) and the analysis
(:mod:`response.peaks.analysis`), which import them from here.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = [
    "FitSummary",
    "LinearFit",
    "Peak",
    "PeakExponents",
    "PowerLawFit",
    "TrackSummary",
]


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
        Estimated error of ``width`` (per method: :mod:`response.peaks.detect`).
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
    z_range : tuple of float
        The smallest and largest ``z`` fitted.
    exponent_spread : float
        How much the local exponent ``d ln y / d ln z`` varies over ``z_range``
        (:func:`response.peaks.fits.exponent_spread`).
    power_law : bool
        ``exponent_spread <= POWER_LAW_SPREAD``
        (:data:`response.peaks.fits.POWER_LAW_SPREAD`): the data are a power law
        over ``z_range``; if not, ``exponent`` describes no scaling of them.
    """

    exponent: float
    exponent_error: float
    prefactor: float
    prefactor_error: float
    residual: float
    n_points: int
    z_range: tuple[float, float]
    exponent_spread: float
    power_law: bool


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
    z_range, residual, exponent_spread, power_law
        As in :class:`PowerLawFit`.
    """

    value: float
    error: float
    prefactor: float
    n_points: int
    z_range: tuple[float, float]
    residual: float
    exponent_spread: float
    power_law: bool

    @classmethod
    def of(cls, fit: PowerLawFit) -> FitSummary:
        """The summary of ``fit``."""
        return cls(
            fit.exponent,
            fit.exponent_error,
            fit.prefactor,
            fit.n_points,
            fit.z_range,
            fit.residual,
            fit.exponent_spread,
            fit.power_law,
        )


@dataclass(frozen=True)
class TrackSummary:
    """Fits of one peak track (``None`` where a fit failed; why in ``fit_errors``).

    Attributes
    ----------
    track : int
        Index into :attr:`response.peaks.tracking.PeakTracks.tracks`.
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
        The track the headline values come from (see :func:`response.peaks.analysis.analyse_peaks`).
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
        See :attr:`response.peaks.tracking.PeakTracks.crossover_depth`.
    n_peaks_deepest : int
        Maxima at the deepest depth.
    n_peaks : tuple of int
        Maxima at every depth.
    tracks : tuple of TrackSummary
        Every track's fits.
    converged : bool
        The main track's width exponent has an error below 0.05 from three
        depths or more.
    width_power_law, position_power_law : bool or None
        The headline fits are power laws (:attr:`PowerLawFit.power_law`; None
        where there is no such exponent). ``converged`` does not say this: an
        exponent can be precise and still describe no scaling of the data.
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
    width_power_law: bool | None
    position_power_law: bool | None
