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
slab selects (:mod:`~response.kernels.selected`), the far field of the slow
modes alone (:mod:`~response.kernels.farfield`) and the figures
(:mod:`~response.kernels.plot`, which imports matplotlib only when it draws).
"""

from .build import kernel
from .convergence import WindowChanges, window_changes
from .farfield import far_field
from .grids import GridWarning, PerDepthGrid, UniformGrid
from .result import Kernel, KernelErrors, KernelSettings, KernelWarning, NoTransmissionError
from .selected import selected_response

__all__ = [
    "GridWarning",
    "Kernel",
    "KernelErrors",
    "KernelSettings",
    "KernelWarning",
    "NoTransmissionError",
    "PerDepthGrid",
    "UniformGrid",
    "WindowChanges",
    "far_field",
    "kernel",
    "selected_response",
    "window_changes",
]
