"""Linear response of DFCN slabs: kernels, slow modes and peaks.

Data flow, one stage per module: a fixed point (:mod:`fixedpoints`) -> its
transport operator (:mod:`fixedpoints.linear`) -> the slab solved at every
wavenumber (:mod:`response.wavenumbers`, on :mod:`response.slab`) -> the
wavenumber grids (:mod:`response.grids`) -> the kernel in ``x``
(:mod:`response.kernel`) -> its peaks (:mod:`response.peaks`) -> the report.
:func:`sweep` (:mod:`response.sweeps`) runs the slow modes and kernels of many
fixed points on any executor.
"""

from .convergence import WindowCheck, window_check
from .elastic import (
    ElasticFourier,
    ElasticKernel,
    IsotropicElastic,
    OrthotropicElastic,
    elastic_fourier,
    elastic_kernel,
    flamant,
    half_plane_kernel,
)
from .grids import GridWarning, PerDepthGrid, UniformGrid
from .kernel import Kernel, KernelErrors, KernelSettings, KernelWarning, kernel
from .loads import Load, make_load
from .peaks import (
    LinearFit,
    Peak,
    PeakAnalysis,
    PeakTracks,
    PowerLawFit,
    analyse_peaks,
    find_peaks_at_depth,
    fit_linear,
    fit_power_law,
    track_peaks,
)
from .slab import SlabSolution, SlabWarning, solve_slab
from .spectrum import SlowMode, SlowModes, SlowModeWarning, slow_modes, spectrum
from .sweeps import SweepRecord, SweepSettings, sweep
from .wavenumbers import WavenumberSolution, solve_wavenumbers

__all__ = [
    "ElasticFourier",
    "ElasticKernel",
    "GridWarning",
    "IsotropicElastic",
    "Kernel",
    "KernelErrors",
    "KernelSettings",
    "KernelWarning",
    "LinearFit",
    "Load",
    "OrthotropicElastic",
    "Peak",
    "PeakAnalysis",
    "PeakTracks",
    "PerDepthGrid",
    "PowerLawFit",
    "SlabSolution",
    "SlabWarning",
    "SlowMode",
    "SlowModeWarning",
    "SlowModes",
    "SweepRecord",
    "SweepSettings",
    "UniformGrid",
    "WavenumberSolution",
    "WindowCheck",
    "analyse_peaks",
    "elastic_fourier",
    "elastic_kernel",
    "find_peaks_at_depth",
    "fit_linear",
    "fit_power_law",
    "flamant",
    "half_plane_kernel",
    "kernel",
    "make_load",
    "slow_modes",
    "solve_slab",
    "solve_wavenumbers",
    "spectrum",
    "sweep",
    "track_peaks",
    "window_check",
]
