"""Linear response of DFCN slabs: kernels, slow modes and peaks.

Data flow, one subpackage per stage: a fixed point (:mod:`fixedpoints`) -> its
transport operator (:mod:`fixedpoints.linear`) -> the slab solved at every
wavenumber (:mod:`response.bvp`) -> wavenumber grids and the kernel in ``x``
(:mod:`response.kernels`) -> slow modes near ``k = 0`` (:mod:`response.modes`)
-> peaks (:mod:`response.peaks`). Applications: the report
(:mod:`response.report`), sweeps over many fixed points on any executor
(:mod:`response.sweeps`), the command line (:mod:`response.cli`). The module
map is in ``docs/numerics.rst`` ("Where the code is").
"""

from response.bvp.loads import Load, make_load
from response.bvp.slab import SlabSolution, SlabWarning, solve_slab
from response.bvp.wavenumbers import WavenumberSolution, solve_wavenumbers
from response.kernels import (
    GridWarning,
    Kernel,
    KernelErrors,
    KernelSettings,
    KernelWarning,
    NoTransmissionError,
    PerDepthGrid,
    UniformGrid,
    WindowChanges,
    far_field,
    kernel,
    window_changes,
)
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
    "WindowChanges",
    "analyse_peaks",
    "elastic_fourier",
    "elastic_kernel",
    "far_field",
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
    "window_changes",
]
