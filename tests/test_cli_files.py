"""dfcn-response and its files: one run per output folder (a lock), --overwrite removing only
what the earlier run's record lists, select under the report's folder rules, a full disk as
one line and no partial file, worker counts capped, and a --help that needs no matplotlib."""

from __future__ import annotations

import errno
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
from procs import alive, children

from response.cli import commands as cli
from response.cli import select as select_cli
from response.cli import sweep as sweep_cli
from response.report import runner
from response.report.catalogue import FamilySpec
from response.report.figures import figure_paths
from response.report.folder import (
    ReportFolderError,
    prepare_report_folder,
    remove_family,
    report_entries,
)
from response.report.summary import SCHEMA, FamilyRow
from response.util import atomic
from response.util.folders import LOCK_NAME, FolderInUse, folder_lock
from response.util.workers import pool_size, usable_cpus

ENV = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "MPLBACKEND": "Agg"}
QUICK = ["--quick", "--no-progress", "--processes", "1"]
# The cheapest select run: a 6-fold slab 8 deep, Newton only (0.4 s).
SELECT = ["select", "--a", "2", "--bottom", "absorbing", "--depth", "8", "--no-check"]
SELECT += ["--no-relax", "--no-progress"]
# A sweep whose only case is refused at once (j = 9 > 4N - 1): the whole machinery, no solve.
SWEEP = ["sweep", "--N", "2", "--j", "9", "--p", "3", "--no-progress"]


def _skipped(spec, settings, **kwargs):
    """A family that 'finishes' at once (no computation)."""
    res = runner.FamilyResult(spec=spec, row=FamilyRow.empty(spec))
    res.row.status, res.row.reason = "skipped", "test double"
    return res


def _one_line(capsys) -> str:
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


def _usage_error(argv, capsys) -> str:
    with pytest.raises(SystemExit) as info:
        cli.main(argv)
    assert info.value.code == 2
    return _one_line(capsys)


# ------------------------------------------------------------------- the folder lock


def test_the_lock_refuses_a_second_holder_and_is_taken_over_after_a_kill(tmp_path):
    with folder_lock(tmp_path) as path:
        assert path == tmp_path / LOCK_NAME and path.read_text() == f"{os.getpid()}\n"
        with pytest.raises(FolderInUse, match=rf"in use by another .* \(process {os.getpid()}\)"):
            with folder_lock(tmp_path):
                pass
    assert not path.exists()  # removed when the run ends
    path.write_text("99999999\n")  # left by a run killed with SIGKILL: unlocked
    with folder_lock(tmp_path):
        assert path.read_text() == f"{os.getpid()}\n"


def _hold_lock(folder: Path) -> subprocess.Popen:
    """Another process holding ``folder``'s lock until its stdin closes."""
    code = textwrap.dedent(
        f"""
        import sys
        from response.util.folders import folder_lock
        with folder_lock({str(folder)!r}):
            print("held", flush=True)
            sys.stdin.read()
        """
    )
    proc = subprocess.Popen(
        [sys.executable, "-c", code], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True
    )
    assert proc.stdout.readline() == "held\n"
    return proc


def test_a_report_into_a_folder_in_use_is_refused(tmp_path, monkeypatch, capsys):
    # Report A (here: a process holding the lock) runs in r; report B --overwrite into r
    # deleted A's finished families and both exited 0. Now B is refused, nothing is touched.
    out = tmp_path / "r"
    monkeypatch.setattr(cli, "default_families", lambda p=10.0: [FamilySpec(6, a=2.0)])
    monkeypatch.setattr(runner, "run_family", _skipped)
    assert cli.main([*QUICK, "--out", str(out)]) == 0
    before = sorted(p.name for p in out.iterdir())
    summary = (out / "summary.json").read_text()
    holder = _hold_lock(out)
    try:
        for argv in (
            [*QUICK, "--out", str(out), "--overwrite"],
            ["family", "--a", "2", *QUICK[:2], "--out", str(out), "--overwrite"],
            [*SELECT, "--out", str(out), "--overwrite"],
            [*SWEEP, "--out", str(out)],
        ):
            line = _usage_error(argv, capsys)
            in_use = f"in use by another dfcn-response run (process {holder.pid})"
            assert "argument --out:" in line and in_use in line, line
        assert (out / "summary.json").read_text() == summary
        assert sorted(p.name for p in out.iterdir()) == sorted([*before, LOCK_NAME])
    finally:
        holder.communicate("")
    assert cli.main([*QUICK, "--out", str(out), "--overwrite"]) == 0  # free again
    assert not (out / LOCK_NAME).exists()


def test_the_lock_is_held_for_the_whole_run(tmp_path, monkeypatch):
    seen = []

    def run_family(spec, settings, **kwargs):
        with pytest.raises(FolderInUse):
            with folder_lock(kwargs["out_dir"]):
                pass
        seen.append(spec.key)
        return _skipped(spec, settings)

    monkeypatch.setattr(runner, "run_family", run_family)
    assert cli.main([*QUICK, "--only", "6f-a2,6f-a3", "--out", str(tmp_path / "r")]) == 0
    assert seen == ["6f-a2", "6f-a3"]


# ------------------------------------------------- what --overwrite removes, and nothing else


def _report_folder(out: Path, rows: list[dict]) -> None:
    out.mkdir(parents=True, exist_ok=True)
    (out / "summary.json").write_text(json.dumps({"schema": SCHEMA, "families": rows}))
    (out / "summary.csv").write_text("key\n")


def test_overwrite_removes_the_listed_files_and_keeps_a_users_file(tmp_path):
    out = tmp_path / "r"
    ok = {"key": "6f-a2", "status": "ok", "files": figure_paths("6f-a2")}
    running = {"key": "8f-iso", "status": "running"}  # a killed run: no files listed
    _report_folder(out, [ok, running, {"key": "12f-j1", "status": "not-run"}])
    for key in ("6f-a2", "8f-iso"):
        for rel in figure_paths(key).values():
            (out / rel).parent.mkdir(exist_ok=True)
            (out / rel).write_bytes(b"png")
    (out / "6f-a2" / "notes.txt").write_text("the user's own file")
    (out / "8f-iso" / "heatmap.png").unlink()  # killed before all four figures were drawn
    prepare_report_folder(out, overwrite=True)
    assert sorted(p.relative_to(out).as_posix() for p in out.rglob("*")) == [
        "6f-a2",
        "6f-a2/notes.txt",
    ]


def test_an_interrupted_family_keeps_a_users_file(tmp_path):
    out = tmp_path / "r"
    (out / "6f-a2").mkdir(parents=True)
    (out / "6f-a2" / "profiles.png").write_bytes(b"half")
    (out / "6f-a2" / "mine.txt").write_text("x")
    (out / "8f-iso").mkdir()
    (out / "8f-iso" / "heatmap.png").write_bytes(b"half")
    remove_family(out, "6f-a2")
    remove_family(out, "8f-iso")
    assert sorted(p.relative_to(out).as_posix() for p in out.rglob("*")) == [
        "6f-a2",
        "6f-a2/mine.txt",
    ]


@pytest.mark.parametrize(
    "families",
    ["6f-a2", {"6f-a2": {}}, None, ["6f-a2"], [{"key": "6f-a2", "files": ["6f-a2/x.png"]}]],
    ids=["string", "object", "null", "list-of-strings", "files-not-an-object"],
)
def test_a_summary_that_no_report_wrote_is_not_taken_for_one(families, tmp_path):
    # families = "6f-a2" was taken as a report: --overwrite deleted its summary.json.
    out = tmp_path / "r"
    out.mkdir()
    text = json.dumps({"schema": SCHEMA, "families": families})
    (out / "summary.json").write_text(text)
    assert report_entries(out) is None
    with pytest.raises(ReportFolderError, match="holds no report"):
        prepare_report_folder(out, overwrite=True)
    assert (out / "summary.json").read_text() == text


# ---------------------------------------------------------- select under the same rules


def test_select_refuses_a_folder_that_holds_no_select_output(tmp_path, capsys):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "densities_vs_z.png").write_bytes(b"the user's picture")
    for extra in ([], ["--overwrite"]):
        line = _usage_error([*SELECT, "--out", str(out), *extra], capsys)
        assert "is not empty and holds no select output" in line
    assert (out / "densities_vs_z.png").read_bytes() == b"the user's picture"


def test_select_overwrite_replaces_only_what_its_select_json_lists(tmp_path, capsys):
    out = tmp_path / "sel"
    assert cli.main([*SELECT, "--out", str(out)]) == 0
    record = json.loads((out / "select.json").read_text())
    assert record["schema"] == select_cli.SCHEMA and record["status"] == "complete"
    assert record["files"] == list(select_cli.FIGURES)
    (out / "mine.png").write_bytes(b"the user's picture")
    line = _usage_error([*SELECT, "--out", str(out)], capsys)
    assert "holds an earlier select output: pass --overwrite" in line
    assert cli.main([*SELECT, "--out", str(out), "--overwrite"]) == 0
    assert sorted(p.name for p in out.iterdir()) == sorted(
        ["mine.png", "select.json", *select_cli.FIGURES]
    )
    assert (out / "mine.png").read_bytes() == b"the user's picture"
    # An earlier version's select.json (no schema, no files list) stands for the figures.
    old = {"model": 6, "results": []}
    (out / "select.json").write_text(json.dumps(old))
    entries = select_cli.select_entries(out)
    assert sorted(p.name for p in entries) == sorted(["select.json", *select_cli.FIGURES])


# ------------------------------------------------------- a full disk: one line, no file


class _FullDisk:
    """``os.fsync`` of the atomic writer failing with ENOSPC from call ``after`` + 1 on."""

    def __init__(self, after: int = 0) -> None:
        self.after, self.calls = after, 0

    def __call__(self, fd: int) -> None:
        self.calls += 1
        if self.calls > self.after:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


def test_a_full_disk_under_kernel_npz(tmp_path, monkeypatch, capsys):
    # It left a 0-byte k.npz (measured on a full 100 kB tmpfs).
    monkeypatch.setattr(atomic.os, "fsync", _FullDisk())
    npz = tmp_path / "k.npz"
    rc = cli.main(["kernel", "--a", "2", "--quick", "--no-progress", "--npz", str(npz)])
    line = _one_line(capsys)
    assert rc == 1 and "--npz" in line and "No space left on device" in line
    assert list(tmp_path.iterdir()) == []  # no partial file, no temporary one


def test_a_full_disk_under_select_out(tmp_path, monkeypatch, capsys):
    # It was a traceback (PIL's savefig) and a 0-byte densities_vs_z.png.
    out = tmp_path / "sel"
    monkeypatch.setattr(atomic.os, "fsync", _FullDisk(after=1))  # select.json (running) only
    assert cli.main([*SELECT, "--out", str(out)]) == 1
    line = _one_line(capsys)
    png = str(out / "densities_vs_z.png")
    assert line == f"dfcn-response select: cannot write {png!r}: No space left on device"
    assert [p.name for p in out.iterdir()] == ["select.json"]
    assert json.loads((out / "select.json").read_text())["status"] == "running"
    # The folder is still recognised as select's: --overwrite replaces it.
    monkeypatch.setattr(atomic.os, "fsync", lambda fd: None)
    assert cli.main([*SELECT, "--out", str(out), "--overwrite"]) == 0


@pytest.mark.parametrize(("after", "name"), [(0, "cases"), (1, "sweep.nc"), (2, "sweep.png")])
def test_a_full_disk_under_sweep_out(after, name, tmp_path, monkeypatch, capsys):
    # It was a traceback (from the case store, or a partial sweep.nc or sweep.png).
    monkeypatch.setattr(atomic.os, "fsync", _FullDisk(after))
    assert cli.main([*SWEEP, "--workers", "1", "--out", str(tmp_path)]) == 1
    line = _one_line(capsys)
    assert line.startswith("dfcn-response sweep: failed: No space left on device: ")
    assert name in line and "the same command resumes" in line
    left = sorted(p.relative_to(tmp_path).as_posix() for p in tmp_path.rglob("*"))
    assert not any(n.endswith(".tmp") for n in left)
    assert ("sweep.nc" in left) == (after > 1) and "sweep.png" not in left
    assert (len(list((tmp_path / "cases").iterdir())) == 1) == (after > 0)


# ------------------------------------------------------------------ worker processes


def test_pool_size_is_capped_by_cases_and_cpus():
    cpus = usable_cpus()
    assert pool_size(None, 100) == min(cpus, 100)
    assert pool_size(1_000_000, 3) == min(3, cpus)
    assert pool_size(1_000_000, 1_000_000) == cpus
    assert pool_size(2, 0) == 1
    with pytest.raises(ValueError, match="workers must be"):
        pool_size(0, 3)
    with pytest.raises(TypeError, match="workers must be"):
        pool_size(1.5, 3)


def test_sweep_starts_at_most_one_worker_per_case_and_cpu(tmp_path, monkeypatch, capsys):
    # --workers 1000000 started 3541 processes (15.5 GB) that survived a kill.
    started = []
    real = sweep_cli.ProcessPoolExecutor

    def pool(max_workers, **kwargs):
        started.append(max_workers)
        return real(max_workers, **kwargs)

    monkeypatch.setattr(sweep_cli, "ProcessPoolExecutor", pool)
    assert cli.main([*SWEEP, "--workers", "1000000", "--out", str(tmp_path)]) == 0
    assert started == [1]  # one case
    with pytest.raises(SystemExit):
        cli.main(["sweep", "--help"])
    assert "min(W, cases, CPUs)" in capsys.readouterr().out


# ----------------------------------------------------------------- matplotlib backend


def test_help_imports_no_matplotlib_and_a_bad_backend_is_overridden(tmp_path):
    # MPLBACKEND=nonexistent made even --help a traceback.
    code = textwrap.dedent(
        """
        import sys
        from response.cli.commands import SUBCOMMANDS, main
        for sub in ([], *([c] for c in SUBCOMMANDS)):
            try:
                main([*sub, "--help"])
            except SystemExit as exc:
                assert exc.code == 0, (sub, exc.code)
        print("matplotlib" in sys.modules)
        """
    )
    env = {**ENV, "MPLBACKEND": "nonexistent"}
    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120
    )
    assert proc.returncode == 0 and proc.stdout.splitlines()[-1] == "False", proc.stderr
    out = tmp_path / "sel"
    proc = subprocess.run(
        [sys.executable, "-m", "response", *SELECT, "--out", str(out)],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
    )
    assert proc.returncode == 0 and "Traceback" not in proc.stderr, proc.stderr
    assert all((out / name).stat().st_size > 1000 for name in select_cli.FIGURES)


@pytest.mark.parametrize("sig", ["SIGKILL", "SIGTERM"])
def test_a_stopped_sweep_leaves_no_worker_computing(sig, tmp_path):
    # After a SIGKILL the workers computed on (over 12 minutes) and wrote into the folder;
    # after a SIGTERM the pool waited for the cases in flight (9 s here) and dropped them.
    proc = subprocess.Popen(
        [sys.executable, "-m", "response", "sweep", "--quick", "--workers", "2", "--no-progress"]
        + ["--out", str(tmp_path)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=ENV,
    )
    workers = _wait_forchildren(proc, 2)
    time.sleep(0.5)  # computing their first cases
    t0 = time.monotonic()
    proc.send_signal(getattr(signal, sig))
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == (143 if sig == "SIGTERM" else -signal.SIGKILL), err
    while any(alive(pid) for pid in workers) and time.monotonic() - t0 < 5:
        time.sleep(0.05)
    assert not any(alive(pid) for pid in workers), f"a worker outlived its parent by 5 s ({sig})"
    assert time.monotonic() - t0 < 5


def test_without_prctl_a_worker_watches_its_parent(tmp_path):
    # The fallback where the kernel cannot signal a parent's death: the watch loop.
    code = textwrap.dedent(
        """
        import os, sys, time
        from response.util import workers
        parent = os.getpid()
        child = os.fork()
        if child == 0:
            workers._watch_parent(parent, poll=0.05)
        print(child, flush=True)
        time.sleep(60)
        """
    )
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    child = int(proc.stdout.readline())
    assert alive(child)
    proc.kill()
    proc.wait()
    t0 = time.monotonic()
    while alive(child) and time.monotonic() - t0 < 5:
        time.sleep(0.02)
    assert not alive(child)


def _wait_forchildren(proc: subprocess.Popen, n: int, timeout: float = 120) -> set[int]:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        kids = children(proc.pid)
        if len(kids) >= n:
            return kids
        time.sleep(0.05)
    proc.kill()
    raise AssertionError(f"{n} worker processes never started")
