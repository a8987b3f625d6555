"""Homogeneous fixed points of directed force chain network (DFCN) models.

Models: the 6-fold star and the 4N-fold stars (Socolar 2003). Fixed points:
:func:`sixfold`, :func:`isotropic`, :func:`anisotropic`, each a
:class:`FixedPoint` with densities ``P[n, m]`` on a window of strength levels.
"""

from .boltzmann import jacobian, rhs
from .families import anisotropic, eigenvector, isotropic, normal_form, sixfold, zeta
from .fixedpoint import FixedPoint, Stress
from .forces import ContactForces, TailFit, contact_forces, peak_level, tail_exponent
from .linear import Block, MirrorInfo, Transport, transport
from .neutral import NeutralManifold, SubnetworkNeutral, neutral_manifold
from .star import Star, fourfold_star, sixfold_star

__all__ = [
    "Block",
    "MirrorInfo",
    "Transport",
    "transport",
    "ContactForces",
    "FixedPoint",
    "NeutralManifold",
    "Star",
    "Stress",
    "SubnetworkNeutral",
    "TailFit",
    "anisotropic",
    "contact_forces",
    "eigenvector",
    "fourfold_star",
    "isotropic",
    "jacobian",
    "neutral_manifold",
    "normal_form",
    "peak_level",
    "rhs",
    "sixfold",
    "sixfold_star",
    "tail_exponent",
    "zeta",
]
