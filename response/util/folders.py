"""Output folders of the command line: one run per folder, refused or replaced, never mixed.

A command that writes a folder (the report, ``select``, ``sweep``) claims it
with :func:`claim_folder` for the whole run:

1. the folder is created if missing (a file of that name is refused);
2. it is locked (:func:`folder_lock`): an exclusive :func:`fcntl.flock` on
   :data:`LOCK_NAME` inside it, held until the run ends, so that a second run
   on the same folder is refused at once instead of deleting or overwriting
   what the first one writes;
3. holding the lock, a non-empty folder is checked (:func:`prepare_folder`):
   it must hold an earlier run's output of the same command, which its record
   file (``summary.json``, ``select.json``) lists, and that is replaced only
   with ``overwrite=True``, by removing exactly the entries the record lists
   (a user's file beside them, or inside a family folder, stays); any other
   non-empty folder is refused, with or without ``overwrite``.

The lock file holds the pid of the run that holds it (quoted when a second
run is refused) and is removed when the run ends; a run killed with SIGKILL
leaves it behind, unlocked (the kernel drops a dead process's locks), and the
next run takes it over. It is never counted as content. Worker processes
forked by the run share the lock and keep it while they live (they die with
their parent: :func:`response.util.workers.die_with_parent`). Where
:mod:`fcntl` is missing (Windows) no lock is taken.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None  # type: ignore[assignment]

__all__ = [
    "LOCK_NAME",
    "FolderError",
    "FolderInUse",
    "claim_folder",
    "folder_lock",
    "prepare_folder",
    "remove_entries",
]

#: The lock file a run holds in its output folder (not content: see the module notes).
LOCK_NAME = ".dfcn-response.lock"

#: ``entries(folder)``: what an earlier run of the command wrote into ``folder``, as
#: :func:`remove_entries` takes it, or None when the folder holds no output of it.
Entries = Callable[[Path], list[Path] | None]


class FolderError(ValueError):
    """An output folder that cannot be used (the message names the folder and why)."""


class FolderInUse(FolderError):
    """The output folder is locked by another run."""


@contextmanager
def folder_lock(folder: str | Path) -> Iterator[Path]:
    """Hold the exclusive lock of ``folder`` (an existing folder) while the block runs.

    Yields
    ------
    Path
        The lock file, ``folder / LOCK_NAME``, holding this process's pid.

    Raises
    ------
    FolderInUse
        If another run holds the lock (the message quotes its pid when it can
        be read).
    FolderError
        If the lock file cannot be created or locked.

    Notes
    -----
    The lock file is removed, still locked, when the block ends. A run that
    opened it just before and locks it just after would hold a lock on a
    removed file, so a lock is kept only when the path still names the file
    that was locked; otherwise the file is opened again.
    """
    path = Path(folder) / LOCK_NAME
    if fcntl is None:  # pragma: no cover - Windows
        yield path
        return
    while True:
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
        except OSError as exc:
            raise FolderError(_cannot("write to", Path(folder), exc)) from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = _holder(fd)
            os.close(fd)
            raise FolderInUse(
                f"{str(folder)!r} is in use by another dfcn-response run{holder}: wait for it "
                "to finish, or choose another folder"
            ) from None
        except OSError as exc:
            os.close(fd)
            raise FolderError(_cannot("lock", path, exc)) from None
        try:
            same = os.path.samestat(os.fstat(fd), os.stat(path))
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)
    try:
        try:  # for the message of a run refused; the lock holds without it (a full disk)
            os.ftruncate(fd, 0)
            os.write(fd, f"{os.getpid()}\n".encode())
        except OSError:
            pass
        yield path
    finally:
        path.unlink(missing_ok=True)
        os.close(fd)


def _holder(fd: int) -> str:
    """`` (process PID)`` from the lock file, or nothing if it holds no pid."""
    try:
        text = os.pread(fd, 32, 0).decode("ascii", "replace").strip()
    except OSError:
        return ""
    return f" (process {text})" if text.isdigit() else ""


def _cannot(what: str, path: Path, exc: OSError) -> str:
    return f"cannot {what} {str(path)!r}: {exc.strerror or exc}"


def remove_entries(entries: Sequence[Path]) -> None:
    """Remove ``entries`` in order: files and links unlinked, folders removed once empty.

    A folder that still holds something (a file that no record lists) is
    kept, so list a folder after the files in it. A link is removed, never
    followed.

    Raises
    ------
    OSError
        If an entry cannot be removed (a folder that is not empty is not an error).
    """
    for path in entries:
        if path.is_symlink() or not path.is_dir():
            path.unlink(missing_ok=True)
        elif not any(path.iterdir()):
            path.rmdir()


def prepare_folder(
    folder: str | Path,
    entries: Entries,
    *,
    overwrite: bool,
    what: str,
    record: str,
    error: type[FolderError] = FolderError,
) -> Path:
    """Check that a run can write ``folder`` and clear an earlier run's output from it.

    Call it holding the folder's lock (:func:`claim_folder` does).

    Parameters
    ----------
    folder : path
        The output folder; created with its parents if missing.
    entries : callable
        ``entries(folder)``: the paths an earlier run wrote (files before
        their folders), or None when ``folder`` holds no output of this
        command.
    overwrite : bool
        Replace an earlier run's output (remove what ``entries`` lists).
    what, record : str
        What the output is called in the messages ("report") and the name of
        its record file ("summary.json").
    error : type
        The :class:`FolderError` subclass raised.

    Returns
    -------
    Path
        ``folder``, existing, writable and free of any earlier output.

    Raises
    ------
    FolderError
        (``error``) If ``folder`` is a file, a non-empty folder without an
        earlier output, an earlier output's folder without ``overwrite``, or
        not writable (checked by creating and removing a file in it).
    """
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise error(f"{str(folder)!r} exists and is not a folder")
    if folder.is_dir() and _has_content(folder, error):
        earlier = entries(folder)
        if earlier is None:
            raise error(
                f"{str(folder)!r} is not empty and holds no {what} (no {record} written by "
                "dfcn-response): choose a new or empty folder"
            )
        if not overwrite:
            raise error(
                f"{str(folder)!r} holds an earlier {what}: pass --overwrite to replace it, "
                "or choose another folder"
            )
        try:
            remove_entries(earlier)
        except OSError as exc:
            where = Path(exc.filename) if exc.filename else folder
            raise error(_cannot(f"remove the earlier {what}'s", where, exc)) from None
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as exc:
        raise error(_cannot("write to", folder, exc)) from None
    return folder


@contextmanager
def claim_folder(
    folder: str | Path,
    entries: Entries,
    *,
    overwrite: bool,
    what: str,
    record: str,
    error: type[FolderError] = FolderError,
) -> Iterator[Path]:
    """Create, lock and prepare ``folder`` for one run (see the module notes).

    The arguments are those of :func:`prepare_folder`; the lock
    (:func:`folder_lock`) is held until the block ends.

    Raises
    ------
    FolderError
        (``error``) As :func:`prepare_folder`; :class:`FolderInUse` if another
        run holds the folder, a :class:`FolderError` if it cannot be locked.
    """
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise error(f"{str(folder)!r} exists and is not a folder")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise error(_cannot("create", folder, exc)) from None
    with folder_lock(folder):
        yield prepare_folder(
            folder, entries, overwrite=overwrite, what=what, record=record, error=error
        )


def _has_content(folder: Path, error: type[FolderError]) -> bool:
    """Whether ``folder`` holds anything but the lock file."""
    try:
        return any(p.name != LOCK_NAME for p in folder.iterdir())
    except OSError as exc:
        raise error(_cannot("read", folder, exc)) from None
