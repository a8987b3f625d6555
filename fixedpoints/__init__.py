"""Homogeneous fixed points of directed force chain network (DFCN) models.

Models: the 6-fold star and the 4N-fold stars (Socolar 2003). Fixed points:
:func:`sixfold`, :func:`isotropic`, :func:`anisotropic`, each a
:class:`FixedPoint` with densities ``P[n, m]`` on a window of strength levels.
"""

from .boltzmann import jacobian, rhs
from .families import anisotropic, eigenvector, isotropic, normal_form, sixfold, zeta
from .fixedpoint import FixedPoint, Stress
from .star import Star, fourfold_star, sixfold_star

__all__ = [
    "FixedPoint",
    "Star",
    "Stress",
    "anisotropic",
    "eigenvector",
    "fourfold_star",
    "isotropic",
    "jacobian",
    "normal_form",
    "rhs",
    "sixfold",
    "sixfold_star",
    "zeta",
]
