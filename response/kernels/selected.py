"""The response of the state a nonlinear slab selects (plate conditions -> kernel)."""

from __future__ import annotations

from fixedpoints.nonlinear import NonlinearSlab

from .build import kernel
from .result import Kernel

__all__ = ["selected_response"]


def selected_response(slab: NonlinearSlab, depth: float, z=None, **kernel_options) -> Kernel:
    """The response kernel of the fixed point a slab's bulk selects (:func:`response.kernel`).

    The homogeneous state's response; the response about the slab's own
    ``z``-dependent state, boundary layers included, is ``response.kernel(slab, z)``
    (:func:`response.kernels.realslab.slab_kernel`).

    Raises
    ------
    ValueError
        When the slab's answer is not unique (no single fixed point is selected).
    """
    return kernel(slab.bulk_fixed_point(), depth, z, **kernel_options)
