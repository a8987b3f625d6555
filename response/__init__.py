"""Linear response of DFCN slabs: kernels, slow modes and peaks.

Data flow, one stage per module: a fixed point (:mod:`fixedpoints`) -> its
transport operator (:mod:`fixedpoints.linear`) -> the slab solved at every
wavenumber (:mod:`response.wavenumbers`, on :mod:`response.slab`) -> the
wavenumber grids (:mod:`response.grids`) -> the kernel in ``x``
(:mod:`response.kernel`) -> its peaks (:mod:`response.peaks`) -> the report.
"""

from .grids import GridWarning, PerDepthGrid, UniformGrid
from .kernel import Kernel, KernelErrors, KernelSettings, KernelWarning, kernel
from .loads import Load, make_load
from .slab import SlabSolution, SlabWarning, solve_slab
from .wavenumbers import WavenumberSolution, solve_wavenumbers

__all__ = [
    "GridWarning",
    "Kernel",
    "KernelErrors",
    "KernelSettings",
    "KernelWarning",
    "Load",
    "PerDepthGrid",
    "SlabSolution",
    "SlabWarning",
    "UniformGrid",
    "WavenumberSolution",
    "kernel",
    "make_load",
    "solve_slab",
    "solve_wavenumbers",
]
