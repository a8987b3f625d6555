"""The x-independent nonlinear slab between two plates: which fixed point plate conditions select.

Stages: plate conditions (:mod:`.plates`) -> the box scheme on a depth mesh
(:mod:`.boxscheme`) -> continuation in depth and the selected state
(:mod:`.slab`) -> the nearest homogeneous member (:mod:`.nearest`).
"""

from .plates import PRESETS, injected_stress, preset
from .slab import NonlinearSlab, SelectionWarning, closed_fixed_point, nonlinear_slab

__all__ = [
    "PRESETS",
    "NonlinearSlab",
    "SelectionWarning",
    "closed_fixed_point",
    "injected_stress",
    "nonlinear_slab",
    "preset",
]
