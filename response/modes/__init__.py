"""Slow modes of the transport operator near ``k = 0``: directions ``c``, diffusion ``D``, kind.

The stage after the fixed point and its transport operator
(:mod:`fixedpoints.linear`): :func:`slow_modes` finds every eigenvalue branch
of ``M(k)`` that vanishes at ``k = 0`` and reports each as a
:class:`SlowMode` (theory and fitting: :mod:`response.modes.slow`). Modules,
one step each: ``records`` (results and the serialisable
:class:`ModeRecord`), ``branches`` (eigen-solves and tracking on the ``k``
ladder), ``fits`` (power, ``c``, ``D`` or ``b``, kind, :func:`validity_range`),
``perturbation`` (:func:`perturbative_modes` on ``ker M(0)``), ``windows``
(one window, the comparison of windows, load amplitudes), ``policy`` (which
windows are compared: both ends of each, docs/tolerances.rst "Window
policy"), ``ladder`` (the
``k`` ladder and the :func:`spectral_gap` that scales it), ``slow``
(:func:`slow_modes`, :func:`spectrum`) and ``closedforms`` (the 6-fold
benchmark).
"""

from .branches import SPARSE_MIN_SIZE
from .fits import K_VALID_RTOL, validity_range
from .ladder import K_MAX, K_MIN, LADDER_GAP, k_ladder, spectral_gap, spectral_gaps
from .perturbation import perturbative_modes
from .policy import MAX_SLOW_LEVELS
from .records import ModeRecord, SlowMode, SlowModes, SlowModeWarning, mode_differences
from .slow import slow_modes, spectrum

__all__ = [
    "K_MAX",
    "K_MIN",
    "K_VALID_RTOL",
    "LADDER_GAP",
    "MAX_SLOW_LEVELS",
    "SPARSE_MIN_SIZE",
    "ModeRecord",
    "SlowMode",
    "SlowModeWarning",
    "SlowModes",
    "k_ladder",
    "mode_differences",
    "perturbative_modes",
    "slow_modes",
    "spectral_gap",
    "spectral_gaps",
    "spectrum",
    "validity_range",
]
