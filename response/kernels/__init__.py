"""The kernel stage: ``sigma_hat(k, z)`` on planned wavenumber grids -> the kernel ``sigma(x, z)``.

:func:`kernel` (:mod:`~response.kernels.build`) asks for a grid description
(:mod:`~response.kernels.grids`), plans and solves it
(:mod:`~response.kernels.planning` on :mod:`~response.kernels.spectra`), puts
the profiles on one x grid (:mod:`~response.kernels.assembly`, through the one
inverse FFT of :mod:`~response.kernels.fft`, within the memory that
:mod:`~response.kernels.memory` allows), checks the window of levels
(:mod:`~response.kernels.convergence`) and returns a
:class:`~response.kernels.result.Kernel`. Beside it: the elastic slab by the same
engine (:mod:`~response.kernels.elastic`), the kernel of the state a nonlinear
slab selects (:mod:`~response.kernels.selected`) and the figures
(:mod:`~response.kernels.plot`, which imports matplotlib only when it draws).
"""

from .assembly import assemble, centred_profiles, images_estimate
from .build import (
    DEFAULT_TOL,
    MIN_INJECTED,
    MIN_TRANSMITTED,
    WINDOW_EXTEND,
    WINDOW_SAMPLE,
    kernel,
)
from .convergence import WindowCheck, window_check
from .elastic import (
    ElasticFourier,
    ElasticKernel,
    ElasticOperator,
    IsotropicElastic,
    OrthotropicElastic,
    characteristic_roots,
    elastic_fourier,
    elastic_kernel,
    flamant,
    half_plane_kernel,
    system_matrix,
)
from .fft import irfft
from .grids import Grid, GridWarning, PerDepthGrid, UniformGrid, starting_period
from .memory import available_memory, check_memory
from .planning import (
    measure_uniform_images,
    measure_uniform_k_tail,
    plan_depth_grids,
    plan_grids,
    plan_uniform_grid,
)
from .result import Kernel, KernelErrors, KernelSettings, KernelWarning, NoTransmissionError
from .selected import selected_response
from .spectra import Band, DepthGrid, SpectrumCache

__all__ = [
    "DEFAULT_TOL",
    "MIN_INJECTED",
    "MIN_TRANSMITTED",
    "WINDOW_EXTEND",
    "WINDOW_SAMPLE",
    "Band",
    "DepthGrid",
    "ElasticFourier",
    "ElasticKernel",
    "ElasticOperator",
    "Grid",
    "GridWarning",
    "IsotropicElastic",
    "Kernel",
    "KernelErrors",
    "KernelSettings",
    "KernelWarning",
    "NoTransmissionError",
    "OrthotropicElastic",
    "PerDepthGrid",
    "SpectrumCache",
    "UniformGrid",
    "WindowCheck",
    "assemble",
    "available_memory",
    "centred_profiles",
    "characteristic_roots",
    "check_memory",
    "elastic_fourier",
    "elastic_kernel",
    "flamant",
    "half_plane_kernel",
    "images_estimate",
    "irfft",
    "kernel",
    "measure_uniform_images",
    "measure_uniform_k_tail",
    "plan_depth_grids",
    "plan_grids",
    "plan_uniform_grid",
    "selected_response",
    "starting_period",
    "system_matrix",
    "window_check",
]
