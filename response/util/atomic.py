"""Atomic file writes: a reader sees the previous file or the new one, never half of one.

:func:`write_atomically` writes to a new temporary file in the target's own
folder (a unique name, so two writers of one target never share it), flushes
it to disk with :func:`os.fsync` and moves it over the target with
:func:`os.replace` (atomic on POSIX); :func:`write_file_atomically` does the
same for a writer that wants a file name rather than an open file (netCDF).
A write that raises, or is interrupted, removes the temporary file and
leaves the previous target as it was (a full disk leaves no partial file);
only a process killed between the two can leave one behind, which
:func:`temporary_files` finds. An :class:`OSError` names the target in its
``filename``. The report's summary files (:mod:`response.report.summary`),
the kernel's ``.npz``, the sweep's case files (:mod:`response.sweeps.store`),
dataset and figure, and select's figures and ``select.json`` are written this
way.
"""

from __future__ import annotations

import glob
import os
import uuid
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

__all__ = ["TMP_SUFFIX", "temporary_files", "write_atomically", "write_file_atomically"]

#: Suffix of the temporary files: ``<name>.<random hex>.tmp`` beside the target ``<name>``.
TMP_SUFFIX = ".tmp"


def write_atomically(
    path: str | Path,
    write: Callable[[IO[Any]], object],
    *,
    binary: bool = False,
    **open_args,
) -> Path:
    """Replace ``path`` by what ``write(fh)`` writes to an open file.

    Parameters
    ----------
    path : path
        The target; its folder must exist.
    write : callable
        Called once with the temporary file open for writing.
    binary : bool, keyword-only
        Open the file in binary mode (``"wb"``; images, ``.npz``), else text.
    **open_args
        Passed to :func:`open` (``newline=""`` for csv, ``encoding=...``).

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    OSError
        If the file cannot be written or moved into place (its ``filename``
        the target); anything ``write`` raises. The previous ``path`` is
        then unchanged and no temporary file is left behind.

    Notes
    -----
    The temporary file is created like any new file (permissions from the
    umask, not the owner-only ones of :func:`tempfile.mkstemp`).
    """
    path = Path(path)
    with _replacing(path) as (tmp, fd):
        with open(fd, "wb" if binary else "w", **open_args) as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
    return path


def write_file_atomically(path: str | Path, write: Callable[[Path], object]) -> Path:
    """Replace ``path`` by the file ``write(tmp)`` writes at the path ``tmp`` it is given.

    For writers that open the file themselves (:meth:`xarray.Dataset.to_netcdf`).
    ``tmp`` is an empty file beside ``path`` (:data:`TMP_SUFFIX`); ``write``
    may replace it. Then as :func:`write_atomically`.
    """
    path = Path(path)
    with _replacing(path) as (tmp, fd):
        os.close(fd)
        write(tmp)
        fd = os.open(tmp, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
    return path


@contextmanager
def _replacing(path: Path) -> Iterator[tuple[Path, int]]:
    """A new temporary file beside ``path`` (and its descriptor), moved over ``path`` at the end.

    The block must close the descriptor. Anything raised removes the
    temporary file; an OSError is raised again naming ``path``.
    """
    while True:
        tmp = path.with_name(f"{path.name}.{uuid.uuid4().hex[:12]}{TMP_SUFFIX}")
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
            break
        except FileExistsError:  # pragma: no cover - a 48-bit collision
            continue
        except OSError as exc:
            raise _naming(exc, path) from exc
    try:
        yield tmp, fd
        os.replace(tmp, path)
    except BaseException as exc:
        tmp.unlink(missing_ok=True)
        if isinstance(exc, OSError):
            raise _naming(exc, path) from exc
        raise


def _naming(exc: OSError, path: Path) -> OSError:
    """``exc`` with ``path`` as its file name (:class:`OSError` picks the subclass of its errno)."""
    if exc.errno is None:
        return exc
    return OSError(exc.errno, exc.strerror, str(path))


def temporary_files(path: str | Path) -> list[Path]:
    """The temporary files of :func:`write_atomically` for ``path`` that are still there.

    Only a process killed mid-write leaves one; they are safe to remove once no
    writer of ``path`` runs.
    """
    path = Path(path)
    pattern = glob.escape(path.name) + ".*" + TMP_SUFFIX
    return sorted(p for p in path.parent.glob(pattern) if p.is_file() or p.is_symlink())
