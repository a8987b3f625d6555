"""Homogeneous fixed points of directed force chain network (DFCN) models.

Models: the 6-fold star and the 4N-fold stars (Socolar 2003). Fixed points:
:func:`sixfold`, :func:`isotropic`, :func:`anisotropic`, each a
:class:`FixedPoint` with densities ``P[n, m]`` on a window of strength levels.
:func:`nonlinear_slab` finds which of them a slab with given plate
conditions selects.
"""

from .boltzmann import jacobian, rhs
from .families import anisotropic, eigenvector, isotropic, normal_form, sixfold, zeta
from .fixedpoint import FixedPoint, Stress
from .forces import ContactForces, TailFit, contact_forces, peak_level, tail_exponent
from .linear import Block, MirrorInfo, Transport, transport
from .neutral import NeutralManifold, SubnetworkNeutral, neutral_manifold
from .nonlinear import (
    NonlinearSlab,
    SelectionWarning,
    closed_fixed_point,
    nonlinear_slab,
)
from .star import Star, fourfold_star, sixfold_star

__all__ = [
    "Block",
    "MirrorInfo",
    "Transport",
    "transport",
    "ContactForces",
    "FixedPoint",
    "NeutralManifold",
    "NonlinearSlab",
    "SelectionWarning",
    "Star",
    "Stress",
    "SubnetworkNeutral",
    "TailFit",
    "anisotropic",
    "closed_fixed_point",
    "contact_forces",
    "eigenvector",
    "fourfold_star",
    "isotropic",
    "jacobian",
    "neutral_manifold",
    "nonlinear_slab",
    "normal_form",
    "peak_level",
    "rhs",
    "sixfold",
    "sixfold_star",
    "tail_exponent",
    "zeta",
]
