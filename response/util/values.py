"""JSON-ready values for the report: cleaning, finite numbers, one-line errors.

:func:`clean` turns numpy scalars and arrays, NaN/inf, complex numbers and
dataclasses (the typed rows of :mod:`response.report.summary`, the peak analysis of
:mod:`response.peaks.analysis`) into plain JSON values. A dataclass field whose
metadata holds ``OMIT_NONE`` is left out of the output while it is ``None``
(summary.json lists some keys only once they are computed).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

__all__ = ["OMIT_NONE", "clean", "finite", "error_line", "optional"]

#: Field metadata: leave the field out of :func:`clean`'s output while it is None.
OMIT_NONE = {"omit_none": True}


def optional(default: Any = None) -> Any:
    """A dataclass field (default ``default``) that :func:`clean` omits while it is None."""
    return dataclasses.field(default=default, metadata=OMIT_NONE)


def clean(value: Any) -> Any:
    """JSON-ready copy: numpy to Python, NaN/inf to None, complex to its real part.

    Dataclass instances become dicts of their fields in declaration order,
    without the ``OMIT_NONE`` fields that are None; an object with a
    ``to_json()`` method is replaced by what that returns.
    """
    if hasattr(value, "to_json"):
        return clean(value.to_json())
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {
            f.name: clean(getattr(value, f.name))
            for f in dataclasses.fields(value)
            if not (f.metadata.get("omit_none") and getattr(value, f.name) is None)
        }
    if isinstance(value, dict):
        return {str(k): clean(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [clean(v) for v in value]
    if isinstance(value, np.ndarray):
        return clean(value.tolist())
    if isinstance(value, bool | np.bool_):
        return bool(value)
    if isinstance(value, int | np.integer):
        return int(value)
    if isinstance(value, complex | np.complexfloating):
        value = complex(value).real
    if isinstance(value, float | np.floating):
        value = float(value)
        return value if math.isfinite(value) else None
    return value


def finite(value: Any) -> float | None:
    """``value`` as a finite float, or None (not a number, NaN or infinite)."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def error_line(exc: BaseException) -> str:
    """``"TypeName: message"``, first line only (how the report records a failure)."""
    return f"{type(exc).__name__}: {exc}".splitlines()[0]
