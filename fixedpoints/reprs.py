"""Short ``repr`` for result objects: what the object is, never a dump of its arrays.

:class:`ShortRepr` gives a dataclass (declared with ``repr=False``) the repr
``ClassName(label; field=value, ...)``: arrays appear as their shape, long
sequences as their length, nested results by their class name, floats with six
significant digits, so that a result printed at the prompt says what it is in
a line or two.
"""

from __future__ import annotations

import dataclasses

import numpy as np

__all__ = ["ShortRepr", "brief"]

#: Sequences and arrays longer than this are shown by their size only.
_SHORT = 6

#: Longest text of one field.
_WIDTH = 60


def brief(value: object) -> str:
    """A one-line description of ``value`` (see the module docstring)."""
    if isinstance(value, np.ndarray):
        if value.size > _SHORT or value.ndim > 1:
            return f"<{value.dtype} array {value.shape}>"
        return np.array2string(value, precision=4, separator=", ")
    if isinstance(value, float | np.floating):
        return f"{float(value):.6g}"
    if isinstance(value, list | tuple) and (
        len(value) > _SHORT or any(dataclasses.is_dataclass(v) for v in value)
    ):
        return f"<{type(value).__name__} of {len(value)}>"
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        label = getattr(value, "label", None)
        return f"<{type(value).__name__}{' ' + label if isinstance(label, str) else ''}>"
    if isinstance(value, dict) and len(value) > _SHORT:
        return f"<dict of {len(value)}>"
    text = repr(value).splitlines()[0] if repr(value) else ""
    return text if len(text) <= _WIDTH else text[: _WIDTH - 3] + "..."


class ShortRepr:
    """Mixin: a short ``__repr__`` for a dataclass declared with ``repr=False``."""

    def __repr__(self) -> str:
        parts = []
        for f in dataclasses.fields(self):
            if not f.repr or f.name == "label":
                continue
            parts.append(f"{f.name}={brief(getattr(self, f.name))}")
        label = getattr(self, "label", None)
        head = f"{label}; " if isinstance(label, str) else ""
        return f"{type(self).__name__}({head}{', '.join(parts)})"
