"""Atomic file writes: a reader sees the previous file or the new one, never half of one.

:func:`write_atomically` writes to a new temporary file in the target's own
folder (a unique name, so two writers of one target never share it), flushes
it to disk with :func:`os.fsync` and moves it over the target with
:func:`os.replace` (atomic on POSIX). A write that raises, or is interrupted,
removes the temporary file and leaves the previous target as it was; only a
process killed between the two can leave one behind, which
:func:`temporary_files` finds. The report's summary files
(:mod:`response.report.summary`) and the sweep's case files
(:mod:`response.sweeps.store`) are written this way.
"""

from __future__ import annotations

import glob
import os
import uuid
from collections.abc import Callable
from pathlib import Path
from typing import IO

__all__ = ["TMP_SUFFIX", "temporary_files", "write_atomically"]

#: Suffix of the temporary files: ``<name>.<random hex>.tmp`` beside the target ``<name>``.
TMP_SUFFIX = ".tmp"


def write_atomically(path: str | Path, write: Callable[[IO[str]], object], **open_args) -> Path:
    """Replace ``path`` by what ``write(fh)`` writes to an open text file.

    Parameters
    ----------
    path : path
        The target; its folder must exist.
    write : callable
        Called once with the temporary file open for writing.
    **open_args
        Passed to :func:`open` (``newline=""`` for csv, ``encoding=...``).

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    OSError
        If the file cannot be written or moved into place; anything ``write``
        raises. The previous ``path`` is then unchanged and no temporary file
        is left behind.

    Notes
    -----
    The temporary file is created like any new file (permissions from the
    umask, not the owner-only ones of :func:`tempfile.mkstemp`).
    """
    path = Path(path)
    while True:
        tmp = path.with_name(f"{path.name}.{uuid.uuid4().hex[:12]}{TMP_SUFFIX}")
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
            break
        except FileExistsError:  # pragma: no cover - a 48-bit collision
            continue
    try:
        with open(fd, "w", **open_args) as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def temporary_files(path: str | Path) -> list[Path]:
    """The temporary files of :func:`write_atomically` for ``path`` that are still there.

    Only a process killed mid-write leaves one; they are safe to remove once no
    writer of ``path`` runs.
    """
    path = Path(path)
    pattern = glob.escape(path.name) + ".*" + TMP_SUFFIX
    return sorted(p for p in path.parent.glob(pattern) if p.is_file() or p.is_symlink())
