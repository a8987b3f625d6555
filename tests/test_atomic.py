"""response.util.atomic: a failed or interrupted write leaves the old file and no temporary one.

The one writer is used by the report's summary files and the sweep's case files; both are
checked through their own functions as well.
"""

from __future__ import annotations

import json
import os

import pytest

from response.report.folder import prepare_report_folder, report_entries
from response.report.settings import quick_settings
from response.report.summary import SCHEMA, write_summary
from response.sweeps import store as sweep_store
from response.util import atomic


def _full_disk(fh):
    fh.write("new, half")
    raise OSError(28, "No space left on device")


def _interrupted(fh):
    fh.write("new, half")
    raise KeyboardInterrupt


@pytest.mark.parametrize("write", [_full_disk, _interrupted])
def test_failed_write_keeps_the_old_file_and_leaves_no_temporary_file(write, tmp_path):
    path = tmp_path / "summary.json"
    path.write_text("old")
    with pytest.raises((OSError, KeyboardInterrupt)):
        atomic.write_atomically(path, write)
    assert path.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == [path.name]


def test_failed_replace_keeps_the_old_file_and_leaves_no_temporary_file(tmp_path, monkeypatch):
    path = tmp_path / "case.json"
    path.write_text("old")

    def refused(src, dst):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(atomic.os, "replace", refused)
    with pytest.raises(PermissionError):
        atomic.write_atomically(path, lambda fh: fh.write("new"))
    assert path.read_text() == "old" and [p.name for p in tmp_path.iterdir()] == [path.name]


def test_write_is_flushed_to_disk_before_it_replaces_the_file(tmp_path, monkeypatch):
    events = []
    real_fsync, real_replace = os.fsync, os.replace

    def fsync(fd):
        events.append("fsync")
        real_fsync(fd)

    def replace(src, dst):
        events.append(("replace", os.path.dirname(src) == str(tmp_path), str(src).endswith(".tmp")))
        real_replace(src, dst)

    monkeypatch.setattr(atomic.os, "fsync", fsync)
    monkeypatch.setattr(atomic.os, "replace", replace)
    path = tmp_path / "a.csv"
    assert atomic.write_atomically(path, lambda fh: fh.write("x\r\n"), newline="") == path
    assert events == ["fsync", ("replace", True, True)]  # a temporary file in the same folder
    assert path.read_bytes() == b"x\r\n"  # newline="" reached open()


def test_new_file_gets_the_permissions_of_any_new_file(tmp_path):
    plain = tmp_path / "plain"
    plain.write_text("")
    path = atomic.write_atomically(tmp_path / "new", lambda fh: fh.write("new"))
    assert path.stat().st_mode == plain.stat().st_mode  # the umask's, not mkstemp's 0600


def test_temporary_files_of_a_killed_write_are_found_and_removed_with_the_report(tmp_path):
    folder = tmp_path / "r"
    folder.mkdir()
    (folder / "summary.json").write_text(json.dumps({"schema": SCHEMA, "families": []}))
    stray = folder / "summary.json.0123456789ab.tmp"
    stray.write_text("half")
    (folder / "summary.jsonX.tmp").write_text("not ours")
    assert atomic.temporary_files(folder / "summary.json") == [stray]
    assert stray in report_entries(folder)
    prepare_report_folder(folder, overwrite=True)
    assert sorted(p.name for p in folder.iterdir()) == ["summary.jsonX.tmp"]


def test_store_write_that_fails_keeps_the_previous_case(tmp_path, monkeypatch):
    case = tmp_path / "8f-j1-p10.0123.json"
    sweep_store.save_case(case, {"status": "ok"})
    monkeypatch.setattr(sweep_store.json, "dump", lambda obj, fh: _full_disk(fh))
    with pytest.raises(OSError, match="No space left"):
        sweep_store.save_case(case, {"status": "error"})
    assert sweep_store.load_case(case, dict) == {"status": "ok"}
    assert [p.name for p in tmp_path.iterdir()] == [case.name]


def test_summary_write_that_fails_keeps_the_previous_summary(tmp_path, monkeypatch):
    paths = write_summary(tmp_path, [], quick_settings(), 1.0, "first", status="running")
    before = {k: p.read_text() for k, p in paths.items()}

    def full_disk(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(atomic.os, "replace", full_disk)
    with pytest.raises(OSError, match="No space left"):
        write_summary(tmp_path, [], quick_settings(), 2.0, "second", status="complete")
    assert {k: p.read_text() for k, p in paths.items()} == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["summary.csv", "summary.json"]
