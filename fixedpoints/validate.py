"""Checks of user input at the door: numbers are numbers, in range, with the parameter named.

Every public function of :mod:`fixedpoints` and :mod:`response` checks its
arguments with these helpers, so that a bad value raises a ``TypeError``
(wrong type: strings and ``bool`` are not numbers; numpy scalars and 0-d
arrays are) or a ``ValueError`` (out of range, not finite, inconsistent with
another parameter) whose message names the parameter, the allowed range and
the value given. Requests too large to finish are refused before anything is
computed by :func:`size_limit`, whose message names the estimated size and the
limit; a store or output folder is checked by :func:`writable_folder`.
"""

from __future__ import annotations

import math
import os
import tempfile
from collections.abc import Sequence
from pathlib import Path

import numpy as np

__all__ = [
    "boolean",
    "choice",
    "depths",
    "instance",
    "integer",
    "interval",
    "nonnegative",
    "positive",
    "real",
    "real_array",
    "size_limit",
    "tolerance",
    "writable_folder",
]


def _scalar(value: object) -> object:
    """A 0-d array as its scalar; anything else unchanged."""
    if isinstance(value, np.ndarray) and value.ndim == 0:
        return value[()]
    return value


def real(value: object, name: str) -> float:
    """``value`` as a finite float.

    Raises
    ------
    TypeError
        If ``value`` is not a real number (``bool`` and strings are refused).
    ValueError
        If it is not finite.
    """
    value = _scalar(value)
    if isinstance(value, bool | np.bool_) or not isinstance(
        value, int | float | np.integer | np.floating
    ):
        raise TypeError(f"{name} must be a real number, got {type(value).__name__} {value!r}")
    if not math.isfinite(float(value)):
        raise ValueError(f"{name} must be finite, got {value}")
    return float(value)


def interval(
    value: object,
    name: str,
    lo: float = -math.inf,
    hi: float = math.inf,
    *,
    open_lo: bool = False,
    open_hi: bool = False,
    why: str = "",
) -> float:
    """``value`` as a finite float in the interval from ``lo`` to ``hi`` (see :func:`real`).

    ``open_lo`` / ``open_hi`` exclude the ends; ``why`` (optional) is appended
    to the message to say what the range means. A one-sided interval (an
    infinite end) is said as ``must be > lo`` (``>=``, ``<``, ``<=``).
    """
    value = real(value, name)
    above = value > lo if open_lo else value >= lo
    below = value < hi if open_hi else value <= hi
    if not (above and below):
        if math.isinf(hi) and not math.isinf(lo):
            rule = f"be {'>' if open_lo else '>='} {lo:g}"
        elif math.isinf(lo) and not math.isinf(hi):
            rule = f"be {'<' if open_hi else '<='} {hi:g}"
        else:
            left = "(" if open_lo else "["
            right = ")" if open_hi else "]"
            rule = f"lie in {left}{lo:g}, {hi:g}{right}"
        reason = f" ({why})" if why else ""
        raise ValueError(f"{name} must {rule}{reason}, got {value!r}")
    return value


def positive(value: object, name: str) -> float:
    """``value`` as a finite float ``> 0`` (see :func:`real`)."""
    value = real(value, name)
    if not value > 0:
        raise ValueError(f"{name} must be > 0, got {value}")
    return value


def nonnegative(value: object, name: str) -> float:
    """``value`` as a finite float ``>= 0`` (see :func:`real`)."""
    value = real(value, name)
    if not value >= 0:
        raise ValueError(f"{name} must be >= 0, got {value}")
    return value


def tolerance(value: object, name: str = "tol") -> float:
    """A relative tolerance in ``(0, 1)`` (see :func:`real`; ``numpy.float32`` accepted)."""
    value = real(value, name)
    if not 0 < value < 1:
        raise ValueError(f"{name} must lie in (0, 1), got {value}")
    return value


def integer(value: object, name: str, lo: int | None = None, hi: int | None = None) -> int:
    """``value`` as an int in ``[lo, hi]`` (numpy integers accepted; ``bool``, floats refused)."""
    value = _scalar(value)
    if isinstance(value, bool | np.bool_) or not isinstance(value, int | np.integer):
        raise TypeError(f"{name} must be an integer, got {type(value).__name__} {value!r}")
    if lo is not None and hi is not None and not lo <= value <= hi:
        raise ValueError(f"{name} must be an integer in [{lo}, {hi}], got {value}")
    if lo is not None and value < lo:
        raise ValueError(f"{name} must be an integer >= {lo}, got {value}")
    if hi is not None and value > hi:
        raise ValueError(f"{name} must be an integer <= {hi}, got {value}")
    return int(value)


def boolean(value: object, name: str) -> bool:
    """``value`` as a bool (``numpy.bool_`` accepted; numbers and strings refused)."""
    value = _scalar(value)
    if not isinstance(value, bool | np.bool_):
        raise TypeError(f"{name} must be True or False, got {type(value).__name__} {value!r}")
    return bool(value)


def choice(value: object, name: str, options: Sequence[object]) -> object:
    """``value`` if it is one of ``options`` (compared with ``==``, strings only to strings)."""
    for option in options:
        if type(value) is type(option) and value == option:
            return value
    raise ValueError(f"{name} must be one of {tuple(options)}, got {value!r}")


def instance(value: object, name: str, types: type | tuple[type, ...]) -> object:
    """``value`` if it is an instance of ``types``, else a ``TypeError`` naming them."""
    if not isinstance(value, types):
        wanted = types if isinstance(types, tuple) else (types,)
        names = " or ".join(t.__name__ for t in wanted)
        article = "an" if names[0].lower() in "aeiou" else "a"
        raise TypeError(f"{name} must be {article} {names}, got {type(value).__name__} {value!r}")
    return value


def _holds_bool(value: object) -> bool:
    """Whether a (nested) sequence has a ``bool`` entry: ``[True, 5]`` and ``[True, 5.0]``
    convert to numeric arrays, which would pass ``True`` as the number 1."""
    if isinstance(value, np.ndarray):
        return value.dtype.kind == "b"
    if isinstance(value, bool | np.bool_):
        return True
    if isinstance(value, Sequence) and not isinstance(value, str | bytes):
        return any(_holds_bool(v) for v in value)
    return False


def real_array(
    value: object,
    name: str,
    *,
    ndim: int | None = 1,
    shape: tuple[int, ...] | None = None,
    nonempty: bool = True,
    lo: float = -math.inf,
    hi: float = math.inf,
) -> np.ndarray:
    """``value`` as a finite float array (a scalar becomes a 1-element array when ``ndim = 1``).

    Parameters
    ----------
    value : array_like
        Real numbers (a list, tuple or array; ``bool`` and string entries are refused, also
        among numbers: ``[True, 5]``).
    name : str
        Parameter name for the messages.
    ndim : int, optional
        Required number of dimensions (None: any).
    shape : tuple of int, optional
        Required shape.
    nonempty : bool
        Refuse an empty array.
    lo, hi : float
        Every entry must lie in ``[lo, hi]``.

    Raises
    ------
    TypeError
        For non-numeric, boolean or complex entries.
    ValueError
        For the wrong shape, an empty array, non-finite entries or entries out of range.
    """
    if isinstance(value, str | bytes) or value is None:
        raise TypeError(
            f"{name} must be an array of real numbers, got {type(value).__name__} {value!r}"
        )
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError) as exc:  # ragged nested sequences
        raise ValueError(f"{name} must be a rectangular array of real numbers: {exc}") from None
    if arr.dtype.kind not in "iuf" or _holds_bool(value):
        raise TypeError(
            f"{name} must hold real numbers (not bool), got an array of dtype {arr.dtype} "
            f"({value!r})"
        )
    arr = arr.astype(float)
    if ndim == 1 and arr.ndim == 0:
        arr = arr[None]
    if ndim is not None and arr.ndim != ndim:
        raise ValueError(f"{name} must be a {ndim}-D array, got shape {arr.shape}")
    if shape is not None and arr.shape != tuple(shape):
        raise ValueError(f"{name} must have shape {tuple(shape)}, got shape {arr.shape}")
    if nonempty and arr.size == 0:
        raise ValueError(f"{name} must not be empty")
    if not np.all(np.isfinite(arr)):
        bad = arr[~np.isfinite(arr)].ravel()[0]
        raise ValueError(f"{name} must be finite, got an entry {bad}")
    if arr.size and (arr.min() < lo or arr.max() > hi):
        raise ValueError(
            f"{name} must lie in [{lo:g}, {hi:g}], got entries from {arr.min():g} to {arr.max():g}"
        )
    return arr


def depths(value: object, depth: float, name: str = "z", *, nonempty: bool = True) -> np.ndarray:
    """``value`` as a finite 1-D float array of depths in ``[0, depth]`` (see :func:`real_array`).

    ``depth`` is the slab thickness, already checked (``np.inf`` for a half-space).

    Raises
    ------
    TypeError
        For non-numeric, boolean or complex entries.
    ValueError
        For a depth outside ``[0, depth]``, and as :func:`real_array` does.
    """
    z = real_array(value, name, nonempty=nonempty)
    if np.any((z < 0) | (z > depth)):
        raise ValueError(
            f"{name} must lie in [0, depth] = [0, {depth:g}], got depths from {z.min():g} to "
            f"{z.max():g}"
        )
    return z


def size_limit(
    size: float, limit: float, what: str, *, why: str, change: str, unit: str = ""
) -> None:
    """Refuse, before computing, a request whose estimated ``size`` exceeds ``limit``.

    Parameters
    ----------
    size : float
        The estimate (points, matrix order, ...), computed from the arguments alone.
    limit : float
        The largest size accepted, a measured bound (each caller documents its measurement).
    what : str
        What has that size, named in the message (``"the x grid of depth z = 1e-06"``).
    why : str
        What the limit stands for (``"measured: 34 s at 2^22 points"``).
    change : str
        Which arguments to change.
    unit : str
        Unit of ``size`` and ``limit`` in the message (``"points"``).

    Raises
    ------
    ValueError
        ``"<what> is <size> <unit>, above the limit of <limit> (<why>); <change>"``.
    """
    if size > limit:
        u = f" {unit}" if unit else ""
        raise ValueError(
            f"{what} is {_count(size)}{u}, above the limit of {_count(limit)}{u} ({why}); {change}"
        )


def _count(value: float) -> str:
    """A size for a message: an integer in full (``33554432``), anything else to 4 digits."""
    return str(int(value)) if float(value).is_integer() else f"{value:.4g}"


def writable_folder(value: object, name: str) -> Path:
    """``value`` as a folder that exists (created if needed) and accepts files.

    Checked by creating the folder and one probe file in it, so that a file in
    its place, a read-only folder or a full disk is refused before anything is
    computed into it.

    Raises
    ------
    TypeError
        If ``value`` is not a ``str`` or :class:`os.PathLike`.
    ValueError
        For an empty path (it would mean the current folder), a path that is a
        file, or a folder that cannot be created or written to.
    """
    if not isinstance(value, str | os.PathLike):
        raise TypeError(
            f"{name} must be a folder path (str or Path), got {type(value).__name__} {value!r}"
        )
    if not os.fspath(value):
        raise ValueError(f"{name} must be a folder path, got an empty one (the current folder)")
    path = Path(value)
    if path.exists() and not path.is_dir():
        raise ValueError(f"{name} must be a folder, got the file {str(path)!r}")
    try:
        path.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=path):
            pass
    except OSError as exc:
        raise ValueError(
            f"{name} must be a folder that accepts files, cannot write to {str(path)!r}: "
            f"{exc.strerror or exc}"
        ) from None
    return path
