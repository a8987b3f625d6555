"""The on-disk store of a sweep: one small JSON file per finished case, written atomically.

A case file is named ``<key>.<digest>.json``, where ``digest`` hashes the
case's family, the sweep settings and the store format, so that a sweep
re-run with other settings never picks up a stale result. Each file is
written to a temporary name in the same folder and moved into place with
:func:`os.replace` (atomic on POSIX): a sweep killed mid-write leaves no
half-written case behind, only a stray ``*.tmp`` that the next write of the
same case replaces.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import tempfile
from pathlib import Path
from typing import Any

__all__ = ["FORMAT", "case_path", "load_case", "save_case"]

#: Store format; part of every digest, so a change of the record invalidates old files
#: (2: the records gained ``K``, ``x0`` and ``normal_p``).
FORMAT = 2


def _plain(obj: Any) -> Any:
    """JSON-ready copy of a dataclass tree (tuples as lists; NaN stays JSON ``NaN``)."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: _plain(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, list | tuple):
        return [_plain(v) for v in obj]
    return obj


def case_path(store: Path, key: str, identity: Any) -> Path:
    """Where the case ``identity`` (a dataclass tree: family and settings) is kept."""
    text = json.dumps({"format": FORMAT, "case": _plain(identity)}, sort_keys=True)
    digest = hashlib.sha256(text.encode()).hexdigest()[:16]
    return store / f"{key}.{digest}.json"


def save_case(path: Path, record: Any) -> None:
    """Write ``record`` (a dataclass tree) to ``path`` atomically."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name + ".", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as fh:
            json.dump(_plain(record), fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def load_case(path: Path) -> dict[str, Any] | None:
    """The stored fields of a case, or None if there is no readable file."""
    try:
        with open(path) as fh:
            return json.load(fh)
    except (OSError, ValueError):
        return None
