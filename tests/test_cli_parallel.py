"""dfcn-response report --processes P: the families in worker processes give the same rows, in
the same order, as one after the other; SIGINT, SIGTERM, an error in a worker and a killed
worker stop the run as in the sequential path (families in flight marked and their folders
removed, exit statuses 130, 143, 1) and leave no worker process behind; a command killed with
SIGKILL leaves no worker computing either."""

from __future__ import annotations

import json
import os
import signal
import sys
import time
from pathlib import Path

import pytest
from procs import alive, children, start_cli

from response.cli import commands as cli
from response.report import runner
from response.report.catalogue import default_families
from response.report.summary import validate_summary
from response.util.workers import n_workers

ENV = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "MPLBACKEND": "Agg"}
QUICK = ["--quick", "--no-progress"]
# Submitted as 12f-j8, 8f-iso, 6f-a2 (largest model first): two dear ones in flight together.
THREE = "6f-a2,8f-iso,12f-j8"

# Row fields that differ between runs by construction: wall-clock times, and the kernel's
# thread count (solver_stats.workers, checked on its own).
VARYING = {"timings_s", "elapsed_s", "workers"}


def _script() -> list[str]:
    exe = Path(sys.executable).with_name("dfcn-response")
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "response"]


def _comparable(obj):
    if isinstance(obj, dict):
        return {k: _comparable(v) for k, v in obj.items() if k not in VARYING}
    if isinstance(obj, list):
        return [_comparable(v) for v in obj]
    return obj


def test_submission_order_is_largest_model_first():
    specs = default_families()
    order = runner._submission_order(specs)
    assert sorted(order) == list(range(len(specs)))
    models = [specs[i].model for i in order]
    assert models == sorted(models, reverse=True) and models[0] == 12 and models[-1] == 6
    for n in (6, 8, 12):  # the spec order within a model
        within = [i for i in order if specs[i].model == n]
        assert within == sorted(within)


def test_processes_give_the_sequential_rows(quick_report, tmp_path, capsys):
    # Same families, same numbers, same row order (the spec order, not the finishing order):
    # three families one after the other against the session's quick report, every default
    # family in its default worker processes (tests/conftest.py).
    _, proc, parallel = quick_report
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert [r["key"] for r in parallel["families"]] == [s.key for s in default_families()]
    out = tmp_path / "P1"
    argv = [*QUICK, "--only", "6f-a3,8f-iso,12f-j1", "--processes", "1", "--out", str(out)]
    assert cli.main(argv) == 0, capsys.readouterr().err
    sequential = json.loads((out / "summary.json").read_text())
    for summary in (sequential, parallel):
        assert validate_summary(summary) == []
        assert summary["status"] == "complete"
        assert summary["settings"]["workers"] is None  # the user's settings, not 1
    rows1 = sequential["families"]
    rows2 = [r for r in parallel["families"] if r["key"] in ("6f-a3", "8f-iso", "12f-j1")]
    assert [r["key"] for r in rows2] == ["6f-a3", "8f-iso", "12f-j1"]
    assert [r["status"] for r in rows1] == ["ok", "ok", "ok"]
    # Bit for bit: the kernel's sums do not depend on its thread count (measured: 0
    # differences at rtol 0 on the full 23-family report, --processes 1 against 2).
    assert _comparable(rows2) == _comparable(rows1)
    # One kernel thread per worker process; the sequential run uses up to one per usable CPU
    # (the kernel takes fewer for few wavenumbers).
    assert {
        r["kernel"]["solver_stats"]["workers"] for r in parallel["families"] if r["kernel"]
    } == {1}
    assert max(r["kernel"]["solver_stats"]["workers"] for r in rows1) == n_workers()
    for r in rows1:
        assert all((out / f).is_file() for f in r["files"].values())


def test_an_error_in_a_worker_fails_the_run(tmp_path, monkeypatch, capsys):
    # The test double reaches the forked workers; it raises in the 8-fold one only.
    real = runner.run_family

    def run_family(spec, settings, **kwargs):
        if spec.model == 8:
            raise RuntimeError("solver on fire")
        return real(spec, settings, **kwargs)

    monkeypatch.setattr(runner, "run_family", run_family)
    out = tmp_path / "r"
    rc = cli.main([*QUICK, "--only", "6f-a2,8f-iso", "--processes", "2", "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 1 and len(err.strip().splitlines()) == 1, err
    assert "RuntimeError: solver on fire" in err and "Traceback" not in err
    summary = json.loads((out / "summary.json").read_text())
    assert validate_summary(summary) == [] and summary["status"] == "failed"
    rows = {r["key"]: r for r in summary["families"]}
    assert rows["8f-iso"]["status"] == "failed"
    assert "solver on fire" in rows["8f-iso"]["reason"] and "8f-iso" in summary["reason"]
    assert rows["6f-a2"]["status"] in ("ok", "failed")  # finished first, or stopped with it
    assert not (out / "8f-iso").exists()


def _start_and_wait_for_two_in_flight(out: Path):
    """The console script on THREE with two processes, once two families are running."""
    cmd = [*_script(), *QUICK, "--only", THREE, "--processes", "2", "--out", str(out)]
    proc = start_cli(cmd, ENV)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        try:
            rows = json.loads((out / "summary.json").read_text())["families"]
            running = [r["key"] for r in rows if r["status"] == "running"]
        except (OSError, ValueError, KeyError):
            running = []
        workers = children(proc.pid)
        if len(running) == 2 and len(workers) == 2:
            return proc, running, workers
        time.sleep(0.02)
    proc.kill()
    raise AssertionError("two families never ran together")


def _assert_stopped(out: Path, running, workers, proc, err, status: str, why: str):
    assert "Traceback" not in err and why in err, err[-2000:]
    summary = json.loads((out / "summary.json").read_text())
    assert validate_summary(summary) == [] and summary["status"] == status
    assert why in summary["reason"]
    rows = {r["key"]: r for r in summary["families"]}
    assert [r["key"] for r in summary["families"]] == THREE.split(",")  # the spec order
    for key in running:
        assert rows[key]["status"] == status, rows[key]
        assert not (out / key).exists()  # its half-written folder is removed
    assert rows["6f-a2"]["status"] == "not-run"  # submitted last
    assert not any(alive(pid) for pid in workers)  # reaped before the command exited


@pytest.mark.parametrize(
    ("sig", "code", "why"),
    [(signal.SIGINT, 130, "interrupted by SIGINT"), (signal.SIGTERM, 143, "terminated by SIGTERM")],
    ids=["sigint", "sigterm"],
)
def test_a_signal_with_two_families_in_flight(sig, code, why, tmp_path):
    out = tmp_path / "r"
    proc, running, workers = _start_and_wait_for_two_in_flight(out)
    assert sorted(running) == ["12f-j8", "8f-iso"]
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == code, err[-2000:]
    _assert_stopped(out, running, workers, proc, err, "interrupted", why)


def test_a_killed_worker_fails_its_family_and_the_run(tmp_path):
    out = tmp_path / "r"
    proc, running, workers = _start_and_wait_for_two_in_flight(out)
    os.kill(min(workers), signal.SIGKILL)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 1, err[-2000:]
    _assert_stopped(out, running, workers, proc, err, "failed", "died (killed by SIGKILL)")
    reason = json.loads((out / "summary.json").read_text())["reason"]
    assert any(f"computing {key} died" in reason for key in running), reason


def test_a_killed_parent_leaves_no_worker_computing(tmp_path):
    # After a SIGKILL of the command its workers computed on (over 12 minutes on the full
    # report) and wrote their families into the folder: now they die with it.
    out = tmp_path / "r"
    proc, running, workers = _start_and_wait_for_two_in_flight(out)
    t0 = time.monotonic()
    proc.kill()
    proc.communicate(timeout=60)
    while any(alive(pid) for pid in workers) and time.monotonic() - t0 < 5:
        time.sleep(0.05)
    assert not any(alive(pid) for pid in workers), "a worker outlived its parent by 5 s"
    written = sorted(p.relative_to(out).as_posix() for p in out.rglob("*"))
    time.sleep(1)
    assert sorted(p.relative_to(out).as_posix() for p in out.rglob("*")) == written
    summary = json.loads((out / "summary.json").read_text())  # what a killed run leaves
    assert validate_summary(summary) == [] and summary["status"] == "running"
    in_flight = sorted(r["key"] for r in summary["families"] if r["status"] == "running")
    assert in_flight == sorted(running)


@pytest.mark.parametrize("asked", ["64", None])
def test_report_processes_are_capped_at_the_families_and_the_cpus(tmp_path, monkeypatch, asked):
    """``--processes 64`` (its largest value) would start one process per family, 24 on the
    default report, on a machine with 2 CPUs; the report takes at most the usable CPUs."""
    seen = []

    def record(specs, settings, **kwargs):
        seen.append((len(specs), kwargs["processes"]))
        raise SystemExit(0)  # stop before computing

    monkeypatch.setattr(cli, "run_families", record)
    monkeypatch.setattr("response.util.workers.usable_cpus", lambda: 2)
    argv = [*QUICK, "--out", str(tmp_path / "r")] + (["--processes", asked] if asked else [])
    with pytest.raises(SystemExit):
        cli.main(argv)
    ((families, processes),) = seen
    assert families > 2 and processes == 2
