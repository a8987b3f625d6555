"""The on-disk store of a sweep: one small JSON file per finished case, written atomically.

A case file is named ``<key>.<digest>.json``, where ``digest`` hashes the
case's family, the sweep settings and the store format, so that a sweep
re-run with other settings never picks up a stale result. Each file is
written atomically (:func:`response.util.atomic.write_atomically`): a sweep killed
mid-write leaves no half-written case behind, at most a stray
``<key>.<digest>.json.<hex>.tmp`` that no ``*.json`` pattern reads. A case
file that cannot be read back (not JSON, not an object, fields the record does
not have) is *corrupted*: a :class:`StoreWarning` names it and the case is
computed again, which rewrites the file.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

from response.util.atomic import write_atomically

__all__ = ["FORMAT", "StoreWarning", "case_path", "load_case", "save_case"]

_Record = TypeVar("_Record")


class StoreWarning(RuntimeWarning):
    """A case file of a sweep's store is corrupted; the case is computed again."""


#: Store format; part of every digest, so a change of the record invalidates old files
#: (2: the records gained ``K``, ``x0`` and ``normal_p``).
FORMAT = 2


def _plain(obj: Any) -> Any:
    """JSON-ready copy of a dataclass tree (tuples as lists; NaN stays JSON ``NaN``; a field
    with ``metadata["omit_none"]`` is left out while None)."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {
            f.name: _plain(getattr(obj, f.name))
            for f in dataclasses.fields(obj)
            if not (f.metadata.get("omit_none") and getattr(obj, f.name) is None)
        }
    if isinstance(obj, list | tuple):
        return [_plain(v) for v in obj]
    return obj


def case_path(store: Path, key: str, identity: Any) -> Path:
    """Where the case ``identity`` (a dataclass tree: family and settings) is kept."""
    text = json.dumps({"format": FORMAT, "case": _plain(identity)}, sort_keys=True)
    digest = hashlib.sha256(text.encode()).hexdigest()[:16]
    return store / f"{key}.{digest}.json"


def save_case(path: Path, fields: dict[str, Any]) -> None:
    """Write a case's JSON-ready ``fields`` (:meth:`response.sweeps.records.SweepRecord.to_dict`)
    to ``path`` atomically."""
    path.parent.mkdir(parents=True, exist_ok=True)
    write_atomically(path, lambda fh: json.dump(fields, fh))


def load_case(path: Path, convert: Callable[[dict[str, Any]], _Record]) -> _Record | None:
    """The case stored at ``path``, as ``convert`` makes it from the file's fields.

    Returns None where there is no file, and also, with a :class:`StoreWarning`
    naming the file and what is wrong, where the file is corrupted: not JSON, not
    a JSON object, or fields that ``convert`` refuses (it raises ``TypeError``,
    ``ValueError`` or ``KeyError``, as a dataclass does for a missing or unknown
    field).
    """
    try:
        with open(path) as fh:
            fields = json.load(fh)
        if not isinstance(fields, dict):
            raise TypeError(f"it holds a JSON {type(fields).__name__}, not an object")
        return convert(fields)
    except FileNotFoundError:
        return None
    except (OSError, TypeError, ValueError, KeyError) as exc:
        warnings.warn(
            f"case file {str(path)!r} is corrupted ({type(exc).__name__}: {exc}); the case is "
            "computed again",
            StoreWarning,
            stacklevel=2,
        )
        return None
