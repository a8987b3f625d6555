"""Linear response of DFCN slabs: kernels, slow modes and peaks.

Data flow, one stage per module: a fixed point (:mod:`fixedpoints`) -> its
transport operator (:mod:`fixedpoints.linear`) -> the slab solved at every
wavenumber (:mod:`response.bvp.wavenumbers`, on :mod:`response.bvp.slab`) -> the
wavenumber grids (:mod:`response.kernels.grids`) -> the kernel in ``x``
(:mod:`response.kernels.build`) -> its peaks (:mod:`response.peaks.analysis`) -> the report.
:func:`sweep` (:mod:`response.sweeps.runner`) runs the slow modes and kernels of many
fixed points on any executor.
"""

from response.bvp.loads import Load, make_load
from response.bvp.slab import SlabSolution, SlabWarning, solve_slab
from response.bvp.wavenumbers import WavenumberSolution, solve_wavenumbers
from response.kernels.build import kernel
from response.kernels.convergence import WindowCheck, window_check
from response.kernels.elastic import (
    ElasticFourier,
    ElasticKernel,
    IsotropicElastic,
    OrthotropicElastic,
    elastic_fourier,
    elastic_kernel,
    flamant,
    half_plane_kernel,
)
from response.kernels.grids import GridWarning, PerDepthGrid, UniformGrid
from response.kernels.result import (
    Kernel,
    KernelErrors,
    KernelSettings,
    KernelWarning,
    NoTransmissionError,
)
from response.modes import SlowMode, SlowModes, SlowModeWarning, slow_modes, spectrum
from response.peaks import (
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
from response.sweeps import SweepRecord, SweepSettings, sweep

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
    "NoTransmissionError",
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
