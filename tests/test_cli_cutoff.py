"""``--cutoff F_MIN``: the weak-chain cutoff on the command line (report, family, modes,
kernel, sweep), passed to the API as ``cutoff=`` and written to every output that records
the settings; absent, nothing changes."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import xarray as xr

from fixedpoints.cutoff import cutoff_level
from response.cli import commands as cli
from response.cli import resolve
from response.cli.commands import build_parser
from response.report import stages
from response.report.catalogue import FamilySpec
from response.report.settings import quick_settings
from response.report.summary import validate_summary

#: 8-fold j = 1 at p = 10 on its --quick window m = -11..3: xi = sqrt 2, so f_min = 1/4 =
#: xi^-4 keeps the eight levels m = -4..3 (a cheap window), and the strongest cutoff it
#: takes is xi^(3 - 1) = 2.
J1 = ["--N", "2", "--j", "1", "--quick", "--no-progress"]
SMALL = ["--depth", "4", "--depths", "2,4", "--nz", "2"]


def _j1():
    return FamilySpec(8, j=1, p=10.0).build(quick_settings().tol)


@pytest.mark.parametrize("sub", ["report", "family", "modes", "kernel", "sweep"])
def test_every_subcommand_of_slow_modes_or_kernels_takes_cutoff(sub, capsys):
    with pytest.raises(SystemExit):
        cli.main([sub, "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "--cutoff F_MIN" in text
    assert "the weakest strength level kept, in units of f0" in text
    assert "units of f0, > 0 and at most the second strongest level xi^(m_hi - 1)" in text


@pytest.mark.parametrize(
    ("argv", "says"),
    [
        ([*J1, "--cutoff", "0"], "must be a number > 0, got 0"),
        ([*J1, "--cutoff=-1e-4"], "must be a number > 0, got -1e-4"),
        ([*J1, "--cutoff", "nan"], "must be a finite number > 0, got nan"),
        ([*J1, "--cutoff", "inf"], "must be a finite number > 0, got inf"),
        ([*J1, "--cutoff", "tiny"], "must be a number > 0, got 'tiny'"),
        ([*J1, "--cutoff", "2.1"], "8f-j1-p10: cutoff must lie in (0, 2]"),
        (["--a", "2", "--quick", "--cutoff", "1e-4"], "6f-a2: applies to the 4N-fold models"),
    ],
)
@pytest.mark.parametrize("sub", ["family", "modes", "kernel"])
def test_a_bad_cutoff_is_one_line_and_status_2(sub, argv, says, capsys, tmp_path):
    argv = [sub, *argv] + (["--npz", str(tmp_path / "k.npz")] if sub == "kernel" else [])
    _refused(argv, says, capsys, tmp_path)


@pytest.mark.parametrize(
    ("only", "cutoff", "says"),
    [
        ("6f-a2", "1e-4", "applies to the 4N-fold families, and --only selects none"),
        ("6f-a2,8f-j1", "3", "8f-j1: cutoff must lie in (0, 2]"),
    ],
)
def test_the_report_checks_the_cutoff_on_its_families(only, cutoff, says, capsys, tmp_path):
    argv = ["report", "--only", only, "--quick", "--cutoff", cutoff, "--out", str(tmp_path / "r")]
    _refused(argv, says, capsys, tmp_path)


def _refused(argv: list[str], says: str, capsys, tmp_path) -> None:
    """``argv`` is one line on stderr naming --cutoff, exit status 2, nothing written."""
    with pytest.raises(SystemExit) as info:
        cli.main(argv)
    err = capsys.readouterr().err
    assert info.value.code == 2 and len(err.strip().splitlines()) == 1
    assert "argument --cutoff: " in err and says in err and "Traceback" not in err
    assert not (tmp_path / "r").exists() and not (tmp_path / "k.npz").exists()


def test_the_cutoff_range_is_the_members_own():
    """The upper end is the second strongest level of the member's window, xi^(m_hi - 1)
    (fixedpoints.cutoff): 2 for 8-fold j = 1 at --quick, taken; 2 (1 + 1e-6) is refused."""
    fp = _j1()
    top = float(fp.star.xi ** (int(fp.m[-1]) - 1))
    assert top == pytest.approx(2.0, rel=1e-12)
    parser = build_parser()
    sub = parser._subparsers._group_actions[0].choices["kernel"]  # noqa: SLF001
    for value, ok in ((top, True), (2.0 * (1 + 1e-6), False), (1e-30, True)):
        args = parser.parse_args(["kernel", *J1, "--cutoff", repr(value)])
        settings = resolve.run_settings(args, sub)
        assert settings.cutoff == value
        if ok:
            assert resolve.one_family(args, sub, settings).key == "8f-j1-p10"
        else:
            with pytest.raises(SystemExit):
                resolve.one_family(args, sub, settings)


def test_without_cutoff_the_settings_and_calls_are_those_before_it(monkeypatch):
    """No --cutoff: the settings are the presets (no cutoff key in summary.json's
    settings), and the report calls slow_modes and kernel as before the option existed
    (cutoff None); the kernel runs its own two-ended window check, as every report kernel does."""
    parser = build_parser()
    for argv, preset in ((["kernel", *J1], resolve.QUICK), (["report"], resolve.DEFAULTS)):
        args = parser.parse_args(argv)
        assert args.cutoff is None
        settings = resolve.run_settings(args, parser)
        assert settings == preset and "cutoff" not in settings.to_dict()
    calls = _calls(monkeypatch, quick_settings())
    fp = _j1()
    assert calls["slow_modes"]["cutoff"] is None
    assert calls["kernel"]["cutoff"] is None and calls["kernel"].get("check_window", True) is True
    assert calls["kernel"]["fp"].m[0] == fp.m[0] and calls["extended"] is not None


def test_with_cutoff_every_stage_runs_on_the_cutoffs_window(monkeypatch):
    """--cutoff 0.25: the fixed point of every stage keeps m = -4..3 (ceil(log 0.25 / log
    sqrt 2) = -4), nothing is extended at its weak end, the kernel checks its strong end."""
    settings = quick_settings(cutoff=0.25)
    calls = _calls(monkeypatch, settings)
    assert cutoff_level(_j1(), 0.25, 3) == round(math.log(0.25) / math.log(math.sqrt(2))) == -4
    assert calls["slow_modes"]["cutoff"] == 0.25
    assert calls["kernel"]["cutoff"] == 0.25 and calls["kernel"].get("check_window", True) is True
    assert [int(calls["kernel"]["fp"].m[i]) for i in (0, -1)] == [-4, 3]
    assert calls["extended"] is None
    row = calls["row"]
    assert row.truncation.window == (-4, 3) and row.truncation.n_levels == 8
    assert "cutoff f_min = 0.25" in row.truncation.rule and "window_check" not in row.timings_s
    assert settings.to_dict()["cutoff"] == 0.25


def test_the_sixfold_families_of_a_report_run_without_the_cutoff(monkeypatch):
    """A report's --cutoff is the 4N-fold families': a 6-fold one (a single level) is called
    as without it."""
    calls = _calls(monkeypatch, quick_settings(cutoff=0.25), FamilySpec(6, a=2.0))
    assert calls["slow_modes"]["cutoff"] is None
    assert calls["kernel"]["cutoff"] is None and calls["kernel"].get("check_window", True) is True


def _calls(monkeypatch, settings, spec: FamilySpec | None = None) -> dict:
    """What run_family passes to slow_modes and the kernel (default: for 8-fold j = 1), both
    stubbed to record their arguments and raise, so that nothing is solved."""
    calls: dict = {}

    def fake_slow_modes(fp, **kwargs):
        calls["slow_modes"] = {"fp": fp, **kwargs}
        raise RuntimeError("recorded")

    def fake_kernel(fp, depth, **kwargs):
        calls["kernel"] = {"fp": fp, **kwargs}
        raise RuntimeError("recorded")

    monkeypatch.setattr(stages, "slow_modes", fake_slow_modes)
    spec = spec or FamilySpec(8, j=1, p=10.0)
    res = stages.run_family(spec, settings, kernel_fn=fake_kernel)
    assert set(res.row.stage_errors) == {"slow_modes", "kernel"}
    calls["extended"], calls["row"] = res.extended, res.row
    return calls


def test_family_with_cutoff_writes_it_to_every_output(tmp_path, capsys):
    """family --cutoff 0.25 --npz: summary.json's settings and the row's window and kernel
    settings, the .npz metadata and the printed settings line say which cutoff made it;
    the kernel on the window m = -4..3 conserves the vertical force."""
    npz = tmp_path / "k.npz"
    out = tmp_path / "r"
    argv = ["family", *J1, *SMALL, "--cutoff", "0.25", "--out", str(out), "--npz", str(npz)]
    assert cli.main(argv) == 0
    printed = capsys.readouterr().out
    assert "cutoff f_min = 0.25 f0 (4N-fold)" in printed and "kernel written to" in printed
    summary = json.loads((out / "summary.json").read_text())
    assert validate_summary(summary) == []
    assert summary["settings"]["cutoff"] == 0.25
    (row,) = summary["families"]
    assert row["status"] == "ok" and row["truncation"]["window"] == [-4, 3]
    assert row["kernel"]["settings"]["cutoff"] == 0.25
    assert row["kernel"]["settings"]["window"] == [-4, 3]
    # the weak end is the model's (nothing to compare), the strong end measured by the kernel
    assert row["errors"]["kernel_window"] == 0.0 and row["errors"]["kernel_window_strong"] >= 0
    assert "window_check" not in row["stage_errors"] and "kernel_check" not in row["truncation"]
    with np.load(npz) as data:
        meta = json.loads(str(data["metadata"]))
        dx = data["x"][1] - data["x"][0]
        balance = data["sigma_zz"].sum(axis=1) * dx
    assert meta["settings"]["cutoff"] == 0.25 and meta["window"] == [-4, 3]
    np.testing.assert_allclose(balance, 1.0, atol=1e-2)  # --quick: tol 1e-2


def test_sweep_with_cutoff_records_it_and_flags_a_case_beyond_its_range(tmp_path, capsys):
    """sweep --cutoff: passed to response.sweep, in sweep.nc's attributes and the last line;
    a cutoff above a case's strongest levels is that case's error (the sweep's policy:
    a case it cannot compute is flagged, not refused)."""
    base = ["sweep", "--N", "2", "--j", "1", "--p", "10", "--quick", "--workers", "1"]
    for cutoff, status in (("0.25", "ok"), ("3", "error")):
        out = tmp_path / cutoff
        argv = [*base, "--cutoff", cutoff, "--out", str(out), "--no-progress"]
        assert cli.main(argv) == 0
        assert f"cutoff f_min = {cutoff} f0" in capsys.readouterr().out
        with xr.open_dataset(out / "sweep.nc") as ds:
            assert ds.attrs["cutoff"] == float(cutoff)
            case = ds.sel(N=2, j=1, p=10.0)
            assert str(case.status.values) == status
            if status == "error":
                assert "cutoff must lie in (0, 2]" in str(case.reason.values)


def test_modes_of_every_default_family_check_the_cutoff_on_each(capsys):
    """modes without a family runs the default families: the cutoff is checked on each 4N-fold
    one before anything is computed (the 8-fold isotropic point, first, keeps m <= 2 at
    --quick: at most xi^(2 - 1) = sqrt 2)."""
    with pytest.raises(SystemExit) as info:
        cli.main(["modes", "--quick", "--cutoff", "1.5", "--no-progress"])
    err = capsys.readouterr().err
    fp = FamilySpec(8, p=10.0).build(quick_settings().tol)
    top = fp.star.xi ** (int(fp.m[-1]) - 1)
    assert info.value.code == 2 and len(err.strip().splitlines()) == 1
    assert f"argument --cutoff: 8f-iso: cutoff must lie in (0, {top:.6g}]" in err
    assert top == pytest.approx(math.sqrt(2), rel=1e-12)


def test_modes_with_cutoff_say_what_their_windows_compare(capsys):
    """modes --cutoff: the windows are compared at the strong end only (the weak end is the
    model's), and the footer says so and names the cutoff."""
    assert cli.main(["modes", *J1, "--cutoff", "0.25"]) == 0
    out = " ".join(capsys.readouterr().out.split())
    assert "8f-j1-p10" in out and "hyperbolic" in out
    assert (
        "on windows extended by one strong level (in the 4N-fold families the weak end is the "
        "cutoff's, f_min = 0.25 f0)" in out
    )
