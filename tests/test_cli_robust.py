"""dfcn-response at the edges: every bad option refused at the door (by class: type,
finiteness, range, consistency, output path), no lost results when a run is interrupted or
fails (summary.json written after every family, atomically), and report folders that are
refused or replaced, never mixed."""

from __future__ import annotations

import json
import os
import signal
import sys
import time
from pathlib import Path

import pytest
from procs import start_cli

from response.cli import commands as cli
from response.cli.options import RANGES, Range, add_options, numeric, option, switch
from response.report import runner
from response.report.catalogue import FamilySpec
from response.report.folder import ReportFolderError, prepare_report_folder, report_entries
from response.report.settings import quick_settings
from response.report.stages import FamilyResult, run_family
from response.report.summary import SCHEMA, FamilyRow, summary_dict, validate_summary

ENV = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "MPLBACKEND": "Agg"}
QUICK = ["--quick", "--no-progress"]
# The runs whose test doubles count calls or writes in this process (tests/test_cli_parallel.py
# has the worker processes).
SEQUENTIAL = [*QUICK, "--processes", "1"]
QUICK_SETTINGS = quick_settings()


def _fail_if_run(*args, **kwargs):
    raise AssertionError("a family was computed although the options were refused")


def _refused(argv, capsys, monkeypatch) -> str:
    """Run ``argv``; assert exit status 2, one line on stderr, nothing computed; the line."""
    monkeypatch.setattr(runner, "run_family", _fail_if_run)
    with pytest.raises(SystemExit) as info:
        cli.main(argv)
    assert info.value.code == 2
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and err.startswith("dfcn-response"), err
    assert "Traceback" not in err
    return lines[0]


# ------------------------------------------------------------- bad options, by class

# (argv, option named, value quoted): a number option given no number, an integer option
# given a non-integer.
TYPE_CASES = [
    (["--tol", "abc"], "--tol", "abc"),
    (["--tol", "1e-4x"], "--tol", "1e-4x"),
    (["--depth", "deep"], "--depth", "deep"),
    (["--depths", "5,ten"], "--depths", "ten"),
    (["--nz", "2.5"], "--nz", "2.5"),
    (["--nz", "1e3"], "--nz", "1e3"),
    (["--grids", "uniform", "--max-doublings", "one"], "--max-doublings", "one"),
    (["--workers", "1.5"], "--workers", "1.5"),
    (["--processes", "two"], "--processes", "two"),
    (["--w0", "wide"], "--w0", "wide"),
    (["--load", "tilted", "--angle", "10deg"], "--angle", "10deg"),
    (["--level", "-3.5"], "--level", "-3.5"),
    (["--p", "ten"], "--p", "ten"),
    (["family", "--a", "two"], "--a", "two"),
    (["family", "--a", "True"], "--a", "True"),
    (["family", "--N", "2.0"], "--N", "2.0"),
    (["family", "--N", "2", "--j", "1.0"], "--j", "1.0"),
    (["kernel", "--N", "x"], "--N", "x"),
    (["modes", "--a", ""], "--a", "''"),
]

FINITENESS_CASES = [
    (["--tol", "nan"], "--tol", "nan"),
    (["--depth", "inf"], "--depth", "inf"),
    (["--depth", "1e400"], "--depth", "1e400"),
    (["--depths", "5,nan"], "--depths", "nan"),
    (["--w0=-inf"], "--w0", "-inf"),  # a leading '-' needs '=' (argparse)
    (["--load", "tilted", "--angle", "nan"], "--angle", "nan"),
    (["--p", "inf"], "--p", "inf"),
    (["family", "--a", "nan"], "--a", "nan"),
    (["family", "--a", "inf"], "--a", "inf"),
    (["kernel", "--N", "2", "--p", "nan"], "--p", "nan"),
]

RANGE_CASES = [
    (["--tol", "0"], "tol", "0"),
    (["--tol", "2"], "tol", "2"),
    (["--tol", "1e-300"], "tol", "1e-300"),
    (["--depth", "-1"], "depth", "-1"),
    (["--depth", "0"], "depth", "0"),
    (["--depth", "1e6"], "depth", "1e6"),
    (["--depths", "5,-5"], "depth", "-5"),
    (["--nz", "1"], "nz", "1"),
    (["--nz", "1000000"], "nz", "1000000"),
    (["--grids", "uniform", "--max-doublings", "-1"], "max-doublings", "-1"),
    (["--grids", "uniform", "--max-doublings", "9"], "max-doublings", "9"),
    (["--workers", "0"], "workers", "0"),
    (["--processes", "0"], "processes", "0"),
    (["--processes", "65"], "processes", "65"),
    (["--w0", "-1"], "w0", "-1"),
    (["--w0", "1e300"], "w0", "1e300"),
    (["--load", "tilted", "--angle", "100"], "angle", "100"),
    (["--level", "99999"], "level", "99999"),
    (["--p", "0.5"], "p", "0.5"),
    (["--p", "1"], "p", "1"),
    (["--p", "1e300"], "p", "1e300"),
    (["family", "--a", "1e300"], "a", "1e300"),  # was an OverflowError traceback
    (["family", "--a", "-1"], "a", "-1"),
    (["family", "--a", "0"], "a", "0"),
    (["family", "--N", "1"], "N", "1"),
    (["family", "--N", "1000"], "N", "1000"),
    (["family", "--N", "2", "--j", "-1"], "j", "-1"),
    (["modes", "--N", "1"], "N", "1"),
]

# (argv, words the message must hold)
CONSISTENCY_CASES = [
    (["--depth", "10", "--depths", "5,50"], ["--depths", "--depth = 10", "50"]),
    (["--quick", "--depths", "5,9"], ["--depths", "--depth = 8", "9"]),
    (["family", "--N", "2", "--j", "8"], ["--j", "[0, 7]", "8"]),
    (["kernel", "--N", "3", "--j", "12"], ["--j", "[0, 11]", "12"]),
    (["family", "--a", "2", "--N", "2"], ["--a", "--N"]),
    (["family", "--a", "2", "--j", "1"], ["--a", "--j"]),
    (["family", "--a", "2", "--p", "3"], ["--a", "--p"]),
    (["family", "--a", "2", "--symmetric"], ["--a", "--symmetric"]),
    (["family", "--j", "1"], ["--j", "--N"]),
    (["modes", "--antisymmetric"], ["--symmetric/--antisymmetric", "--N"]),
    (["family", "--N", "2", "--symmetric"], ["--symmetric", "--j >= 1"]),
    (["family"], ["--a", "--N"]),
    (["kernel"], ["--a", "--N"]),
    (["--angle", "10"], ["--angle", "--load tilted", "10"]),
    (["family", "--a", "2", "--angle", "5"], ["--angle", "tilted", "5"]),
    (["family", "--a", "2", "--load", "tilted", "--angle", "31"], ["--angle", "30", "31"]),
    (["family", "--N", "2", "--load", "tilted", "--angle", "23"], ["--angle", "22.5", "23"]),
    (["--load", "tilted", "--angle", "40"], ["--angle", "30", "40"]),
    (["family", "--a", "2", "--level", "3"], ["--level", "[0, 0]", "3"]),
    (["--load", "proportional", "--level", "0"], ["--level", "proportional"]),
    (["--max-doublings", "2"], ["--max-doublings", "--grids uniform", "2"]),
    (["--only", "8f-j99"], ["--only", "8f-j99", "known"]),
    (["--only", ","], ["--only", "at least one"]),
]


@pytest.mark.parametrize(("argv", "option", "value"), TYPE_CASES)
def test_type_errors(argv, option, value, capsys, monkeypatch):
    line = _refused(argv, capsys, monkeypatch)
    assert f"argument {option}" in line and value in line, line
    assert "must be a number" in line or "must be an integer" in line or "each depth" in line


@pytest.mark.parametrize(("argv", "option", "value"), FINITENESS_CASES)
def test_finiteness_errors(argv, option, value, capsys, monkeypatch):
    line = _refused(argv, capsys, monkeypatch)
    assert f"argument {option}" in line and f"got {value}" in line, line
    assert "finite" in line or "number in" in line  # 1e400 parses as inf: out of range


@pytest.mark.parametrize(("argv", "name", "value"), RANGE_CASES)
def test_range_errors(argv, name, value, capsys, monkeypatch):
    line = _refused(argv, capsys, monkeypatch)
    option = "--depths" if argv[-2] == "--depths" else f"--{name}"
    assert f"argument {option}" in line, line
    assert str(RANGES[name]) in line and value in line, line


@pytest.mark.parametrize(("argv", "words"), CONSISTENCY_CASES)
def test_consistency_errors(argv, words, capsys, monkeypatch):
    line = _refused(argv, capsys, monkeypatch)
    for w in words:
        assert w in line, (w, line)


def test_ranges_admit_the_defaults():
    # The presets and the default report's families lie inside the ranges they are checked by.
    for s in (cli.DEFAULTS, cli.QUICK):
        assert s.tol in RANGES["tol"] and s.depth in RANGES["depth"]
        assert s.w0 in RANGES["w0"] and s.p in RANGES["p"]
        assert s.n_z in RANGES["nz"] and s.max_doublings in RANGES["max-doublings"]
        assert all(z in RANGES["depth"] for z in s.depths)
    for a in (1.0, 1.5, 2.0, 3.0):
        assert a in RANGES["a"]
    assert 3 in RANGES["N"] and 1 not in RANGES["N"]


def test_range_text():
    assert str(Range(0.0, 1e4, lo_open=True)) == "in (0, 10000]"
    assert str(Range(1, None)) == ">= 1" and str(Range(None, 2, hi_open=True)) == "< 2"
    r = Range(1.0, 2.0, lo_open=True, hi_open=True)
    assert 1.5 in r and 1.0 not in r and 2.0 not in r


def test_an_option_table_is_added_as_declared(capsys):
    # The mechanism of every subcommand's options: the groups in the table's order (None: the
    # parser's own), a tuple a mutually exclusive group, and a numeric option checked against
    # the range its key names, its values named after its flag in the errors of a list.
    parser = cli._Parser(prog="t")
    table = {
        "cases": (numeric("--N", key="sweep-N", integer=True, many=True), switch("--x", "x")),
        None: ((option("--u"), option("--v")),),
    }
    add_options(parser, table)
    assert [g.title for g in parser._action_groups][-1] == "cases"
    assert [a.dest for a in parser._action_groups[-1]._group_actions] == ["N", "x"]
    args = parser.parse_args(["--N", "3,2", "--x", "--u", "a"])
    assert (args.N, args.x, args.u, args.v) == ((3, 2), True, "a", None)
    for argv, line in [
        (["--N", "1"], f"argument --N: each N must be an integer {RANGES['sweep-N']}, got 1"),
        (["--u", "a", "--v", "b"], "argument --v: not allowed with argument --u"),
    ]:
        with pytest.raises(SystemExit) as exc:
            parser.parse_args(argv)
        assert exc.value.code == 2
        assert line in capsys.readouterr().err


def _a_file(tmp_path: Path) -> Path:
    (tmp_path / "a-file").write_text("x")
    return tmp_path / "a-file"


def _non_report_folder(tmp_path: Path) -> Path:
    d = tmp_path / "mine"
    d.mkdir()
    (d / "notes.txt").write_text("mine")
    return d


def _foreign_summary_folder(tmp_path: Path) -> Path:
    d = tmp_path / "foreign"
    d.mkdir()
    (d / "summary.json").write_text(json.dumps({"schema": "someone-else/1", "families": []}))
    return d


def _earlier_report(tmp_path: Path) -> Path:
    d = tmp_path / "earlier"
    (d / "6f-a2").mkdir(parents=True)
    (d / "6f-a2" / "heatmap.png").write_bytes(b"png")
    (d / "summary.json").write_text(json.dumps({"schema": SCHEMA, "families": [{"key": "6f-a2"}]}))
    return d


# (argv builder from tmp_path, words of the message)
OUTPUT_CASES = [
    (lambda t: ["kernel", "--a", "2", "--npz", "/proc/x.npz"], ["--npz", "/proc/x.npz"]),
    (lambda t: ["kernel", "--a", "2", "--npz", str(t / "no" / "k.npz")], ["--npz", "not exist"]),
    (lambda t: ["kernel", "--a", "2", "--npz", str(t)], ["--npz", "folder"]),
    (lambda t: ["family", "--a", "2", "--npz", "/proc/k"], ["--npz", "/proc/k"]),
    (lambda t: ["--out", "/proc/report"], ["--out", "/proc/report"]),
    (lambda t: ["family", "--a", "2", "--out", "/proc/r"], ["--out", "/proc/r"]),
    (lambda t: ["--out", str(_a_file(t))], ["--out", "not a folder"]),
    (lambda t: ["--out", str(_non_report_folder(t))], ["--out", "holds no report"]),
    (
        lambda t: ["--out", str(_non_report_folder(t)), "--overwrite"],
        ["--out", "holds no report"],
    ),
    (
        lambda t: ["--overwrite", "--out", str(_foreign_summary_folder(t))],
        ["--out", "holds no report"],
    ),
    (lambda t: ["--out", str(_earlier_report(t))], ["--out", "earlier report", "--overwrite"]),
    (
        lambda t: ["family", "--a", "3", "--out", str(_earlier_report(t))],
        ["--out", "--overwrite"],
    ),
]


@pytest.mark.parametrize(("make_argv", "words"), OUTPUT_CASES)
def test_output_path_errors(make_argv, words, tmp_path, capsys, monkeypatch):
    argv = make_argv(tmp_path)
    before = sorted(str(p) for p in tmp_path.rglob("*"))
    line = _refused([*argv, "--quick", "--no-progress"], capsys, monkeypatch)
    for w in words:
        assert w in line, (w, line)
    assert sorted(str(p) for p in tmp_path.rglob("*")) == before  # nothing touched


def test_bad_input_case_counts():
    # The counts the closing note reports, by class.
    counts = {
        "type": len(TYPE_CASES),
        "finiteness": len(FINITENESS_CASES),
        "range": len(RANGE_CASES),
        "consistency": len(CONSISTENCY_CASES),
        "output path": len(OUTPUT_CASES),
    }
    assert min(counts.values()) >= 10 and sum(counts.values()) >= 80, counts


# ------------------------------------------------------------------ runs that stop


@pytest.fixture
def three_families(monkeypatch):
    """The report limited to three cheap 6-fold families (--quick)."""
    specs = [FamilySpec(6, a=a) for a in (2.0, 3.0, 1.5)]
    monkeypatch.setattr(cli, "default_families", lambda p=10.0: list(specs))
    return [s.key for s in specs]


def _stopping_run_family(monkeypatch, out: Path, exc_on_second, seen: dict):
    """run_family that computes the first family, and on the second writes half a folder,
    reads the summary as it stands, then raises ``exc_on_second()``."""
    real = runner.run_family
    calls = []

    def run_family(spec, settings, **kwargs):
        calls.append(spec.key)
        if len(calls) == 2:
            (out / spec.key).mkdir()
            (out / spec.key / "heatmap.png").write_bytes(b"half")
            seen["running"] = json.loads((out / "summary.json").read_text())
            exc_on_second()
        return real(spec, settings, **kwargs)

    monkeypatch.setattr(runner, "run_family", run_family)
    return calls


def _raise(exc):
    def go():
        raise exc

    return go


def _sigterm():
    os.kill(os.getpid(), signal.SIGTERM)
    time.sleep(5)  # the handler raises before this ends


@pytest.mark.parametrize(
    ("stop", "code", "status", "why"),
    [
        (_raise(KeyboardInterrupt()), 130, "interrupted", "interrupted by SIGINT"),
        (_sigterm, 143, "interrupted", "terminated by SIGTERM"),
        (_raise(RuntimeError("solver on fire")), 1, "failed", "RuntimeError: solver on fire"),
    ],
    ids=["sigint", "sigterm", "failure"],
)
def test_a_stopped_report_keeps_what_finished(
    stop, code, status, why, three_families, tmp_path, monkeypatch, capsys
):
    out = tmp_path / "r"
    seen = {}
    calls = _stopping_run_family(monkeypatch, out, stop, seen)
    rc = cli.main([*SEQUENTIAL, "--out", str(out)])
    assert rc == code and calls == three_families[:2]
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and why in err and "1 of 3 families" in err
    summary = json.loads((out / "summary.json").read_text())
    assert validate_summary(summary) == []
    assert summary["status"] == status and why in summary["reason"]
    assert (summary["finished"], summary["planned"]) == (1, 3)
    first, second, third = summary["families"]
    assert first["key"] == three_families[0] and first["status"] == "ok"
    assert all((out / f).is_file() for f in first["files"].values())
    assert second["status"] == status and three_families[1] in summary["reason"]
    assert not (out / three_families[1]).exists()  # the half-written folder is removed
    assert third["status"] == "not-run" and status in third["reason"]
    csv_keys = [line.split(",")[0] for line in (out / "summary.csv").read_text().splitlines()]
    assert csv_keys == ["key", *three_families]
    # What a SIGKILL at that moment would have left: a valid summary, status running, the
    # first family finished, the second marked running (its folder half-written).
    running = seen["running"]
    assert validate_summary(running) == [] and running["status"] == "running"
    assert [r["status"] for r in running["families"]] == ["ok", "running", "not-run"]
    assert running["families"][0] == first
    assert not list(out.glob("*.tmp"))


def test_a_complete_report_says_so(three_families, tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(runner, "run_family", _fake_run_family)
    assert cli.main([*SEQUENTIAL, "--out", str(tmp_path / "r")]) == 0
    summary = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert validate_summary(summary) == []
    assert (summary["status"], summary["reason"], summary["finished"]) == ("complete", None, 3)
    assert "3 families (0 ok)" in capsys.readouterr().out


def _fake_run_family(spec, settings, **kwargs):
    """A family that 'finishes' at once: a skipped row (no computation)."""
    res = FamilyResult(spec=spec, row=FamilyRow.empty(spec))
    res.row.status, res.row.reason = "skipped", "test double"
    return res


def test_a_summary_that_cannot_be_written_fails_the_run(
    three_families, tmp_path, monkeypatch, capsys
):
    monkeypatch.setattr(runner, "run_family", _fake_run_family)
    real = runner.write_summary
    n = []

    def write_summary(*args, **kwargs):
        n.append(kwargs["status"])
        if len(n) >= 4:  # the first family's summary was written; then the disk is full
            raise OSError(28, "No space left on device")
        return real(*args, **kwargs)

    monkeypatch.setattr(runner, "write_summary", write_summary)
    rc = cli.main([*SEQUENTIAL, "--out", str(tmp_path / "r")])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 1 and len(err) == 1
    assert "cannot write the summary" in err[0] and "No space left on device" in err[0]
    summary = json.loads((tmp_path / "r" / "summary.json").read_text())  # the last good one
    assert validate_summary(summary) == [] and summary["status"] == "running"
    assert [r["status"] for r in summary["families"]] == ["skipped", "not-run", "not-run"]


def test_npz_write_error_after_the_computation(tmp_path, monkeypatch, capsys):
    def full_disk(K, path):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(cli, "save_kernel_npz", full_disk)
    rc = cli.main(["kernel", "--a", "2", *QUICK, "--npz", str(tmp_path / "k.npz")])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 1 and len(err) == 1 and "--npz" in err[0] and "No space left" in err[0]
    out = tmp_path / "r"
    rc = cli.main(["family", "--a", "2", *QUICK, "--out", str(out), "--npz", str(tmp_path / "k")])
    summary = json.loads((out / "summary.json").read_text())
    assert rc == 1 and summary["status"] == "failed" and "--npz" in summary["reason"]
    assert summary["families"][0]["status"] == "ok"  # the family itself is kept
    assert validate_summary(summary) == []


# ------------------------------------------------------------------ report folders


def test_rerun_refuses_then_overwrite_replaces(tmp_path, monkeypatch, capsys):
    out = tmp_path / "r"
    monkeypatch.setattr(cli, "default_families", lambda p=10.0: [FamilySpec(6, a=2.0)])
    assert cli.main([*QUICK, "--out", str(out)]) == 0
    first = (out / "summary.json").read_text()
    (out / "notes.txt").write_text("the user's own file")
    with pytest.raises(SystemExit) as info:
        cli.main([*QUICK, "--out", str(out)])
    assert info.value.code == 2 and "--overwrite" in capsys.readouterr().err
    assert (out / "summary.json").read_text() == first and (out / "6f-a2").is_dir()
    # --overwrite with another family: nothing of the first run is left, the user's file is.
    monkeypatch.setattr(cli, "default_families", lambda p=10.0: [FamilySpec(6, a=3.0)])
    assert cli.main([*QUICK, "--out", str(out), "--overwrite"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert [r["key"] for r in summary["families"]] == ["6f-a3"]
    assert sorted(p.name for p in out.iterdir()) == [
        "6f-a3",
        "notes.txt",
        "summary.csv",
        "summary.json",
    ]


def test_overwrite_removes_only_what_the_report_wrote(tmp_path):
    root = tmp_path / "root"
    (root / "victim").mkdir(parents=True)
    (root / "victim" / "keep.txt").write_text("x")
    out = root / "r"
    (out / "6f-a2").mkdir(parents=True)
    (out / "data").mkdir()
    (out / "link").symlink_to(root / "victim")
    rows = [{"key": k} for k in ("6f-a2", "../victim", "/etc", ".", "", "link", None)]
    (out / "summary.json").write_text(
        json.dumps({"schema": "dfcn-response-summary/1", "families": rows})
    )
    entries = report_entries(out)
    assert sorted(p.name for p in entries) == ["6f-a2", "link", "summary.json"]
    assert prepare_report_folder(out, overwrite=True) == out
    assert sorted(p.name for p in out.iterdir()) == ["data"]
    assert (root / "victim" / "keep.txt").is_file()  # a link is removed, not followed


def test_report_folder_rules(tmp_path):
    assert prepare_report_folder(tmp_path / "new" / "deeper").is_dir()  # created
    assert prepare_report_folder(tmp_path / "new" / "deeper") == tmp_path / "new" / "deeper"
    assert report_entries(tmp_path) is None
    (tmp_path / "summary.json").write_text("{not json")
    assert report_entries(tmp_path) is None
    with pytest.raises(ReportFolderError, match="holds no report"):
        prepare_report_folder(tmp_path, overwrite=True)
    assert (tmp_path / "summary.json").is_file()


def test_subprocess_sigint_leaves_a_summary(tmp_path):
    # The console script, interrupted by a real SIGINT while its second family runs.
    out = tmp_path / "r"
    exe = Path(sys.executable).with_name("dfcn-response")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "response"]
    cmd += [*SEQUENTIAL, "--only", "6f-a2,8f-iso,6f-a3", "--workers", "1", "--out", str(out)]
    proc = start_cli(cmd, ENV)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:  # until the second family is being computed
        try:
            if json.loads((out / "summary.json").read_text())["families"][1]["status"] == "running":
                break
        except (OSError, ValueError, KeyError):
            pass
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    summary = json.loads((out / "summary.json").read_text())
    assert proc.returncode == 130, err[-2000:]
    assert "Traceback" not in err and "interrupted by SIGINT" in err
    assert validate_summary(summary) == [] and summary["status"] == "interrupted"
    statuses = [r["status"] for r in summary["families"]]
    assert statuses == ["ok", "interrupted", "not-run"], statuses
    assert not (out / "8f-iso").exists()


def test_validate_summary_catches_inconsistent_run_status(tmp_path):
    spec = FamilySpec(6, a=2.0)
    rows = [FamilyRow.unfinished(spec, "not-run", "not started")]
    obj = summary_dict(rows, QUICK_SETTINGS, 0.0, status="interrupted", reason="SIGINT")
    assert validate_summary(obj) == []
    assert any("complete" in p for p in validate_summary({**obj, "status": "complete"}))
    assert any("without a reason" in p for p in validate_summary({**obj, "reason": None}))
    assert any("finished/planned" in p for p in validate_summary({**obj, "finished": 1}))
    with pytest.raises(ValueError, match="status must be one of"):
        summary_dict(rows, QUICK_SETTINGS, 0.0, status="done")
    with pytest.raises(ValueError, match="status must be one of"):
        FamilyRow.unfinished(spec, "ok", "")


def test_run_family_records_a_refused_fixed_point():
    # sixfold(1e300) overflowed once; the fixed point now refuses it, and the row records why.
    res = run_family(FamilySpec(6, a=1e300), QUICK_SETTINGS, compute_kernel=False)
    assert res.row.status == "error"
    assert res.row.reason.startswith("fixed point:") and "1e+300" in res.row.reason
