"""Peaks of a kernel: the stage after :mod:`response.kernels`.

Data flow, one job per module: the kernel ``sigma_zz(x, z)`` -> its peaks at each
depth (:mod:`response.peaks.detect`, on the local estimates of
:mod:`response.peaks.estimates` and the Gaussian fits of
:mod:`response.peaks.gaussians`) -> tracks across depth
(:mod:`response.peaks.tracking`) -> power-law and linear fits along a track
(:mod:`response.peaks.fits`) -> the analysis, headline exponents included
(:mod:`response.peaks.analysis`). The result records are in
:mod:`response.peaks.records`. Everything works on plain arrays, and
:mod:`scipy.signal` and :mod:`scipy.optimize` are imported only when a profile
is analysed.
"""

from response.peaks.analysis import PeakAnalysis, analyse_peaks, main_track, x_extent
from response.peaks.detect import WidthMethod, find_peaks_at_depth
from response.peaks.fits import fit_linear, fit_power_law
from response.peaks.records import (
    FitSummary,
    LinearFit,
    Peak,
    PeakExponents,
    PowerLawFit,
    TrackSummary,
)
from response.peaks.tracking import PeakTracks, track_peaks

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
