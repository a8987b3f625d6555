"""Linear response of DFCN slabs: kernels, slow modes and peaks.

Data flow: a fixed point (:mod:`fixedpoints`) -> its transport operator
(:mod:`fixedpoints.linear`) -> one slab problem per wavenumber
(:mod:`response.slab`) -> the kernel in ``x`` (:mod:`response.kernel`).
"""

from .kernel import Kernel, KernelWarning, kernel
from .loads import Load, make_load
from .slab import SlabSolution, SlabWarning, solve_slab

__all__ = [
    "Kernel",
    "KernelWarning",
    "Load",
    "SlabSolution",
    "SlabWarning",
    "kernel",
    "make_load",
    "solve_slab",
]
