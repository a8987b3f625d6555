"""Checks of user input at the door: numbers are numbers, in range, with the parameter named.

Every public function of :mod:`fixedpoints` and :mod:`response` checks its
arguments with these helpers, so that a bad value raises a ``TypeError``
(wrong type: strings and ``bool`` are not numbers; numpy scalars and 0-d
arrays are) or a ``ValueError`` (out of range) whose message names the
parameter, the allowed range and the value given.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["integer", "positive", "real", "tolerance"]


def real(value: object, name: str) -> float:
    """``value`` as a finite float.

    Raises
    ------
    TypeError
        If ``value`` is not a real number (``bool`` and strings are refused).
    ValueError
        If it is not finite.
    """
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    if isinstance(value, bool | np.bool_) or not isinstance(
        value, int | float | np.integer | np.floating
    ):
        raise TypeError(f"{name} must be a real number, got {type(value).__name__} {value!r}")
    if not math.isfinite(float(value)):
        raise ValueError(f"{name} must be finite, got {value}")
    return float(value)


def positive(value: object, name: str) -> float:
    """``value`` as a finite float ``> 0`` (see :func:`real`)."""
    value = real(value, name)
    if not value > 0:
        raise ValueError(f"{name} must be > 0, got {value}")
    return value


def tolerance(value: object, name: str = "tol") -> float:
    """A relative tolerance in ``(0, 1)`` (see :func:`real`)."""
    value = real(value, name)
    if not 0 < value < 1:
        raise ValueError(f"{name} must lie in (0, 1), got {value}")
    return value


def integer(value: object, name: str, lo: int | None = None) -> int:
    """``value`` as an int ``>= lo`` (numpy integers accepted, ``bool`` and floats refused)."""
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    if isinstance(value, bool | np.bool_) or not isinstance(value, int | np.integer):
        raise TypeError(f"{name} must be an integer, got {type(value).__name__} {value!r}")
    if lo is not None and value < lo:
        raise ValueError(f"{name} must be an integer >= {lo}, got {value}")
    return int(value)
