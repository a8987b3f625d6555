"""The report folder: recognised by its summary.json, refused or replaced, never mixed.

A report folder is one that holds a ``summary.json`` whose ``schema`` starts
with :data:`response.report.summary.SCHEMA_PREFIX` (the report writes it before the
first family starts, see :mod:`response.report.summary`). :func:`prepare_report_folder`
accepts a new or empty folder; an earlier report's folder only with
``overwrite=True``, and then it removes everything that report wrote (its
summary files and the folder of every family its summary lists) before the
new run starts, so that two runs never mix; any other non-empty folder (say
``.`` or a home folder) is refused, with or without ``overwrite``.
"""

from __future__ import annotations

import json
import shutil
import tempfile
from pathlib import Path

from response.util.atomic import TMP_SUFFIX, temporary_files

from .summary import SCHEMA_PREFIX

__all__ = ["ReportFolderError", "report_entries", "prepare_report_folder"]

_SUMMARY_FILES = ("summary.json", "summary.csv")


class ReportFolderError(ValueError):
    """A report folder that cannot be used (the message names the folder and why)."""


def report_entries(folder: str | Path) -> list[Path] | None:
    """What an earlier report wrote into ``folder``, or None if it is not a report folder.

    Returns
    -------
    list of Path or None
        The summary files (and the temporary files a killed write of them
        left, :func:`response.util.atomic.temporary_files`, or the fixed
        ``<name>.tmp`` of earlier versions) and the folders of the families
        the summary lists, those that exist; None when ``folder``
        holds no readable summary.json of this schema.
    """
    folder = Path(folder)
    try:
        obj = json.loads((folder / "summary.json").read_text())
    except (OSError, ValueError):
        return None
    if not (isinstance(obj, dict) and str(obj.get("schema", "")).startswith(SCHEMA_PREFIX)):
        return None
    names = [*_SUMMARY_FILES, *(n + TMP_SUFFIX for n in _SUMMARY_FILES)]
    names += [p.name for n in _SUMMARY_FILES for p in temporary_files(folder / n)]
    for row in obj.get("families") or []:
        key = row.get("key") if isinstance(row, dict) else None
        # Only plain names: a key is a family's folder right inside this one.
        if isinstance(key, str) and key not in ("", ".", "..") and Path(key).name == key:
            names.append(key)
    return [folder / n for n in names if (folder / n).exists() or (folder / n).is_symlink()]


def prepare_report_folder(folder: str | Path, *, overwrite: bool = False) -> Path:
    """Check that the report can write ``folder`` and make it ready for a new run.

    Parameters
    ----------
    folder : path
        The report folder (``--out``); created with its parents if missing.
    overwrite : bool
        Replace an earlier report in ``folder`` (remove what it wrote).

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
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise ReportFolderError(f"{str(folder)!r} exists and is not a folder")
    if folder.is_dir() and _non_empty(folder):
        entries = report_entries(folder)
        if entries is None:
            raise ReportFolderError(
                f"{str(folder)!r} is not empty and holds no report (no summary.json written "
                "by dfcn-response): choose a new or empty folder"
            )
        if not overwrite:
            raise ReportFolderError(
                f"{str(folder)!r} holds an earlier report: pass --overwrite to replace it, "
                "or choose another folder"
            )
        try:
            for path in entries:
                if path.is_dir() and not path.is_symlink():
                    shutil.rmtree(path)
                else:
                    path.unlink()
        except OSError as exc:
            raise ReportFolderError(
                f"cannot remove the earlier report's {str(path)!r}: {exc.strerror or exc}"
            ) from None
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as exc:
        raise ReportFolderError(f"cannot write to {str(folder)!r}: {exc.strerror or exc}") from None
    return folder


def _non_empty(folder: Path) -> bool:
    try:
        return any(folder.iterdir())
    except OSError as exc:
        raise ReportFolderError(f"cannot read {str(folder)!r}: {exc.strerror or exc}") from None
