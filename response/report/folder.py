"""The report folder: recognised by its summary.json, locked for the run, refused or replaced.

The rules are those of every output folder of the command line
(:mod:`response.util.folders`): :func:`claim_report_folder` creates the
folder, holds its lock for the whole run (a second run on it is refused) and
accepts a new or empty folder; an earlier report's folder only with
``overwrite=True``, and then it removes what that report wrote
(:func:`report_entries`) before the new run starts, so that two runs never
mix; any other non-empty folder (say ``.`` or a home folder) is refused,
with or without ``overwrite``.

A report folder is one that holds a ``summary.json`` that the report wrote
(it writes one before the first family starts, see
:mod:`response.report.summary`): a JSON object whose ``schema`` starts with
:data:`response.report.summary.SCHEMA_PREFIX` and whose ``families`` is a
list of objects, each row's ``files`` (if given) an object of file names.
Anything else is not taken for a report.

What a report wrote, and so what ``--overwrite`` removes: its summary files
(with the temporary files a killed write of them left), and for each family
its summary lists (a plain folder name, right inside the report folder) the
files its row lists; a row that lists none (a family whose run was stopped,
or whose figures stage failed) stands for the figures the report writes there
(:func:`response.report.figures.figure_paths`). The family folder goes once
it is empty: a file of the user's in it stays, and the folder with it.
"""

from __future__ import annotations

import json
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path, PurePath

from response.util.atomic import TMP_SUFFIX, temporary_files
from response.util.folders import FolderError, claim_folder, prepare_folder, remove_entries

from .figures import figure_paths
from .summary import SCHEMA_PREFIX

__all__ = [
    "ReportFolderError",
    "claim_report_folder",
    "family_entries",
    "prepare_report_folder",
    "remove_family",
    "report_entries",
]

_SUMMARY_FILES = ("summary.json", "summary.csv")


class ReportFolderError(FolderError):
    """A report folder that cannot be used (the message names the folder and why)."""


#: How :mod:`response.util.folders` handles a report folder.
_RULES = {"what": "report", "record": "summary.json", "error": ReportFolderError}


def _summary(folder: Path) -> dict | None:
    """The folder's summary.json if a report wrote it (see the module notes), else None."""
    try:
        obj = json.loads((folder / "summary.json").read_text())
    except (OSError, ValueError):
        return None
    if not (isinstance(obj, dict) and str(obj.get("schema", "")).startswith(SCHEMA_PREFIX)):
        return None
    rows = obj.get("families")
    if not (isinstance(rows, list) and all(isinstance(r, dict) for r in rows)):
        return None
    for row in rows:
        files = row.get("files")
        if files is not None and not (
            isinstance(files, dict) and all(isinstance(f, str) for f in files.values())
        ):
            return None
    return obj


def family_entries(
    folder: str | Path, key: str, files: Mapping[str, str] | None = None
) -> list[Path]:
    """What the report wrote for family ``key`` in ``folder``, files before their folder.

    Parameters
    ----------
    folder : path
        The report folder.
    key : str
        The family's key, a plain folder name (anything else gives nothing).
    files : mapping, optional
        Its row's ``files`` (figure name to path relative to ``folder``);
        only those right inside the family's folder count. Empty or None: the
        figures the report writes there (:func:`response.report.figures.figure_paths`).

    Returns
    -------
    list of Path
        Those that exist, then the family folder (removed once empty by
        :func:`response.util.folders.remove_entries`); a link or a file where
        the folder should be is listed alone (removed, not followed).
    """
    folder = Path(folder)
    if key in ("", ".", "..") or Path(key).name != key:
        return []
    home = folder / key
    if home.is_symlink() or not home.is_dir():
        return [home] if home.exists() or home.is_symlink() else []
    listed = (files or figure_paths(key)).values()
    names = [p.name for p in map(PurePath, listed) if p.parts == (key, p.name)]
    return [home / n for n in names if (home / n).exists() or (home / n).is_symlink()] + [home]


def report_entries(folder: str | Path) -> list[Path] | None:
    """What an earlier report wrote into ``folder``, or None if it is not a report folder.

    Returns
    -------
    list of Path or None
        The summary files (and the temporary files a killed write of them
        left, :func:`response.util.atomic.temporary_files`, or the fixed
        ``<name>.tmp`` of earlier versions), then for each family the summary
        lists its entries (:func:`family_entries`); those that exist. None when
        ``folder`` holds no summary.json that a report wrote (module notes).
    """
    folder = Path(folder)
    obj = _summary(folder)
    if obj is None:
        return None
    names = [*_SUMMARY_FILES, *(n + TMP_SUFFIX for n in _SUMMARY_FILES)]
    names += [p.name for n in _SUMMARY_FILES for p in temporary_files(folder / n)]
    out = [folder / n for n in names if (folder / n).exists() or (folder / n).is_symlink()]
    for row in obj["families"]:
        key = row.get("key")
        if isinstance(key, str):
            out += family_entries(folder, key, row.get("files"))
    return out


def remove_family(folder: str | Path, key: str) -> None:
    """Remove what a stopped run wrote for family ``key`` (:func:`family_entries`), if anything.

    Raises
    ------
    OSError
        If a file cannot be removed.
    """
    remove_entries(family_entries(folder, key))


def prepare_report_folder(folder: str | Path, *, overwrite: bool = False) -> Path:
    """Check that the report can write ``folder`` and make it ready for a new run.

    Call it holding the folder's lock (:func:`claim_report_folder` does).

    Parameters
    ----------
    folder : path
        The report folder (``--out``); created with its parents if missing.
    overwrite : bool
        Replace an earlier report in ``folder`` (remove what it wrote:
        :func:`report_entries`).

    Returns
    -------
    Path
        ``folder``, existing, writable and free of any earlier report.

    Raises
    ------
    ReportFolderError
        If ``folder`` is a file, a non-empty folder that is not a report
        folder, an earlier report's folder without ``overwrite``, or not
        writable (checked by creating and removing a file in it).
    """
    return prepare_folder(folder, report_entries, overwrite=overwrite, **_RULES)


@contextmanager
def claim_report_folder(folder: str | Path, *, overwrite: bool = False) -> Iterator[Path]:
    """:func:`prepare_report_folder` holding the folder's lock until the block ends.

    Raises
    ------
    response.util.folders.FolderError
        :class:`ReportFolderError` as :func:`prepare_report_folder`;
        :class:`response.util.folders.FolderInUse` if another run holds the folder.
    """
    with claim_folder(folder, report_entries, overwrite=overwrite, **_RULES) as out:
        yield out
