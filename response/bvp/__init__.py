"""The boundary-value stage: the slab ``du/dz = M(k) u`` between its two plates, per wavenumber.

A top load (:mod:`~response.bvp.loads`) drives the two-point problem in depth,
solved at one wavenumber by mode matching (:mod:`~response.bvp.slab`), for a
whole set of wavenumbers at once (:mod:`~response.bvp.wavenumbers`, on the
stacked linear algebra of :mod:`~response.bvp.stacks`, the mode matching of
:mod:`~response.bvp.modal` and the depth sums of :mod:`~response.bvp.depthsums`),
or by Chebyshev collocation as an independent check
(:mod:`~response.bvp.collocation`). Its result, ``sigma_hat(k, z)``, is what the
kernel stage (:mod:`response.kernels`) transforms to ``x``.
"""

from .collocation import CollocationSolution, cheb, solve_collocation
from .loads import FOOTPRINT_CUT, LOAD_KINDS, Load, make_load, vertical_magnitude
from .slab import SlabSolution, SlabWarning, solve_slab
from .wavenumbers import SlabOperator, WavenumberSolution, solve_wavenumbers

__all__ = [
    "FOOTPRINT_CUT",
    "LOAD_KINDS",
    "CollocationSolution",
    "Load",
    "SlabOperator",
    "SlabSolution",
    "SlabWarning",
    "WavenumberSolution",
    "cheb",
    "make_load",
    "solve_collocation",
    "solve_slab",
    "solve_wavenumbers",
    "vertical_magnitude",
]
