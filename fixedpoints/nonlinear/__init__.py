"""The x-independent nonlinear slab between two plates: which fixed point plate conditions select.

Stages: plate conditions (:mod:`.plates`) -> the depth mesh (:mod:`.mesh`) and the
window of levels (:mod:`.window`) -> the box scheme on them (:mod:`.boxscheme`) ->
continuation in depth (:mod:`.slab`; each closed sub-network apart, :mod:`.subnetworks`)
-> the nearest homogeneous member (:mod:`.nearest`), what the slab selects
(:mod:`.selection`) and the record returned (:mod:`.record`). A member moved onto a
closed window's fixed point: :mod:`.closed`.
"""

from .closed import closed_fixed_point
from .plates import PRESETS, injected_stress, preset
from .slab import NonlinearSlab, SelectionWarning, nonlinear_slab

__all__ = [
    "PRESETS",
    "NonlinearSlab",
    "SelectionWarning",
    "closed_fixed_point",
    "injected_stress",
    "nonlinear_slab",
    "preset",
]
