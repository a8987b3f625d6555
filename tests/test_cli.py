"""The dfcn-response command line: an end-to-end quick report, the summary's fields, the 6-fold
closed form in its rows, subcommands, and one-line errors with exit status 2 for bad options."""

from __future__ import annotations

import csv
import dataclasses
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import fixedpoints as fx
from response import slow_modes
from response.cli import commands as cli
from response.modes.closedforms import sixfold_diffusion, sixfold_speed, sixfold_transmitted
from response.peaks import analyse_peaks
from response.peaks.fits import POWER_LAW_SPREAD
from response.report import stages as report
from response.report.catalogue import FamilySpec, default_families
from response.report.settings import quick_settings
from response.report.summary import (
    FIGURES,
    REQUIRED_MODE_FIELDS,
    REQUIRED_ROW_FIELDS,
    FamilyRow,
    SlowModesSummary,
    validate_summary,
)
from response.report.tables import WIDTH, summary_table

ENV = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "MPLBACKEND": "Agg"}


def _script() -> list[str]:
    exe = Path(sys.executable).with_name("dfcn-response")
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "response"]


def _rows(summary) -> dict[str, dict]:
    return {r["key"]: r for r in summary["families"]}


def test_console_script_runs_end_to_end(quick_report):
    out, proc, _ = quick_report
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "report written to" in proc.stdout and str(out.resolve()) in proc.stdout
    assert re.search(r"^23 families \(\d+ ok\) in [\d.]+ s$", proc.stdout, re.M)  # and how long
    assert proc.stdout.splitlines()[0].startswith("family")  # the summary table
    assert "families" in proc.stderr  # the tqdm progress bar
    assert "Traceback" not in proc.stderr


def test_every_file_is_written(quick_report):
    out, _, summary = quick_report
    assert (out / "summary.json").is_file() and (out / "summary.csv").is_file()
    rows = _rows(summary)
    assert set(rows) == {s.key for s in default_families()}
    for key, r in rows.items():
        if r["status"] == "ok":
            assert set(r["files"]) == set(FIGURES), key
        for rel in r["files"].values():  # an "error" row keeps what it could draw
            path = out / rel
            assert path.is_file() and path.stat().st_size > 1000, path
        if r["status"] == "skipped":
            assert not (out / key).exists() and not r["files"]
    # the 6-fold benchmark always draws all four figures
    assert all(set(rows[f"6f-a{a:g}"]["files"]) == set(FIGURES) for a in (1, 1.5, 2, 3))


def test_summary_json_validates(quick_report):
    _, _, summary = quick_report
    assert validate_summary(summary) == []
    assert summary["tolerance"]["sigma_zz"] == 1e-2  # the quick tolerance, stated
    for r in summary["families"]:
        assert all(f in r for f in REQUIRED_ROW_FIELDS)
        if r["status"] != "ok":
            continue
        assert r["params"]["p"] == 10.0 or r["model"] == "6-fold"
        assert isinstance(r["neutral"]["null_dim"], int) and r["neutral"]["null_dim"] >= 2
        assert r["slow_modes"]["modes"], r["key"]
        for m in r["slow_modes"]["modes"]:
            assert all(f in m for f in REQUIRED_MODE_FIELDS)
            assert m["kind"] in ("hyperbolic", "elliptic", "ill-posed")
            assert isinstance(m["converged"], bool)
        assert 0 < r["transmitted"]["value"] <= 1
        assert isinstance(r["transmitted"]["converged"], bool)
        assert "width_exponent" in r["exponents"] and "position_exponent" in r["exponents"]
        if r["model"] == "6-fold":
            assert r["exponents"]["width_exponent"] > 0, r["key"]
        assert r["truncation"]["tol"] == 1e-2 and len(r["truncation"]["window"]) == 2
        assert r["errors"]["kernel_force_balance"] < 1e-8
        assert set(r["convergence"]) >= {"slow_modes", "transmitted", "kernel", "exponents"}


def test_sixfold_rows_carry_the_closed_form(quick_report):
    _, _, summary = quick_report
    rows = _rows(summary)
    for a in (1.5, 2.0, 3.0):
        r = rows[f"6f-a{a:g}"]
        assert r["status"] == "ok" and r["slow_modes"]["classification"] == "hyperbolic"
        assert r["benchmark"]["c"] == pytest.approx(sixfold_speed(), rel=1e-15)
        assert r["benchmark"]["D"] == pytest.approx(sixfold_diffusion(a), rel=1e-15)
        modes = r["slow_modes"]["modes"]
        assert len(modes) == 2
        assert sorted(m["c"] for m in modes) == pytest.approx(
            [-sixfold_speed(), sixfold_speed()], abs=1e-7
        )
        for m in modes:
            assert m["D"] == pytest.approx(sixfold_diffusion(a), rel=1e-7)
            assert (m["kind"], m["side"], m["converged"]) == ("hyperbolic", "top", True)
        assert r["benchmark"]["D_rel_error"] < 1e-7
        # 1 - a^-2 is the deep-slab value; the quick slab (depth 8) is within a few 1e-3.
        assert r["transmitted"]["value"] == pytest.approx(sixfold_transmitted(a), abs=5e-3)
    iso = rows["6f-a1"]
    assert iso["slow_modes"]["classification"] == "elliptic" and iso["benchmark"]["D"] is None


def test_degenerate_families_are_listed_with_their_reason(quick_report):
    _, _, summary = quick_report
    rows = _rows(summary)
    skipped = {
        "8f-j2": "zeta_j = 0",
        "8f-j6": "zeta_j = 0",
        "8f-j4": "|zeta_j| = 2",
        "12f-j3": "zeta_j = 0",
        "12f-j9": "zeta_j = 0",
        "12f-j6": "|zeta_j| = 2",
    }
    for key, why in skipped.items():
        assert rows[key]["status"] == "skipped"
        assert why in rows[key]["reason"] and rows[key]["issues"]
    assert {k for k, r in rows.items() if r["status"] == "skipped"} == set(skipped)


def test_csv_holds_the_same_rows(quick_report):
    out, _, summary = quick_report
    with (out / "summary.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert [r["key"] for r in rows] == [r["key"] for r in summary["families"]]
    six = next(r for r in rows if r["key"] == "6f-a2")
    assert float(six["mode0_D"]) == pytest.approx(sixfold_diffusion(2.0), rel=1e-7)
    assert float(six["benchmark_c"]) == pytest.approx(sixfold_speed())
    for col in ("null_dim", "transmitted", "width_exponent", "err_force_balance", "window_lo"):
        assert col in rows[0]
    for col in ("err_window", "err_window_strong", "kernel_window_lo", "kernel_window_hi"):
        assert col in rows[0]


def test_python_m_response_help():
    proc = subprocess.run(
        [sys.executable, "-m", "response", "report", "--help"],
        capture_output=True,
        text=True,
        timeout=120,
        env=ENV,
    )
    assert proc.returncode == 0
    for text in (
        "--out",
        "--overwrite",
        "--depth",
        "[lambda, in (0, 10000]; default 100",
        "--tol",
        "default 0.0001",
        "--w0",
        "exit status:",
        "130",
    ):
        assert text in proc.stdout


@pytest.mark.parametrize("sub", [[], *([c] for c in cli.SUBCOMMANDS)], ids=repr)
def test_help_is_plain_text(sub, capsys):
    with pytest.raises(SystemExit) as info:
        cli.main([*sub, "--help"])
    assert info.value.code == 0
    text = capsys.readouterr().out
    for markup in ("``", ":mod:", ":func:", ":data:", ":class:"):
        assert markup not in text, (sub, markup)
    assert text.count("exit status") == 1
    if not sub:  # the default report, as default_families has it
        assert f"runs 'report': the {len(default_families())} default families" in text
        assert "antisymmetric j = 6..11" in text
    if sub == ["select"]:
        assert "[default ./select]" in text and "summary" not in text


def test_default_table_fits_the_terminal_and_wide_has_every_column(quick_report, tmp_path, capsys):
    _, proc, _ = quick_report
    assert proc.returncode == 0, proc.stderr[-2000:]
    table = proc.stdout.split("\nsettings:")[0].splitlines()
    assert len(table) > 25 and max(len(line) for line in table) <= WIDTH
    assert table[0].split() == "family status kind top |c| D or b T max err conv time".split()
    argv = ["family", "--a", "2", "--quick", "--no-progress", "--wide"]
    assert cli.main([*argv, "--out", str(tmp_path)]) == 0
    head = capsys.readouterr().out.splitlines()[0]
    columns = ("family", "status", "window", "ker/0", "slow modes (top side; ? = not converged)")
    columns += ("T", "width exp", "pos exp", "max err", "conv", "time")
    assert re.split(r"\s{2,}", head.strip()) == list(columns)


@pytest.mark.parametrize(
    "argv",
    [
        ["--p", "0.5"],
        ["--tol", "2"],
        ["--depth", "-1"],
        ["--bogus"],
        ["nonsense"],
        ["--depth", "10", "--depths", "5,50"],
        ["--only", "8f-j99"],
        ["family"],
        ["family", "--N", "2", "--j", "9"],
        ["family", "--a", "-1"],
        ["family", "--a", "2", "--N", "2"],
        ["family", "--N", "2", "--j", "5", "--symmetric"],
        ["family", "--a", "2", "--load", "tilted", "--angle", "80"],
        ["kernel", "--a", "2", "--npz", "/nonexistent-dir/k.npz"],
        ["modes", "--N", "1"],
        ["--workers", "0"],
        ["--grids", "fine"],
    ],
)
def test_invalid_options_give_one_line_and_status_2(argv, capsys):
    with pytest.raises(SystemExit) as info:
        cli.main(argv)
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and err.startswith("dfcn-response")
    assert "Traceback" not in err


def test_family_subcommand_writes_report_and_npz(tmp_path, capsys):
    npz = tmp_path / "k.npz"
    rc = cli.main(
        [
            "family",
            "--a",
            "2",
            "--quick",
            "--out",
            str(tmp_path / "r"),
            "--npz",
            str(npz),
            "--no-progress",
        ]
    )
    assert rc == 0
    summary = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert validate_summary(summary) == [] and len(summary["families"]) == 1
    with np.load(npz) as data:
        nz, nx = data["sigma_zz"].shape
        assert (nz, nx) == (data["z"].size, data["x"].size)
        dx = data["x"][1] - data["x"][0]
        assert np.allclose(data["sigma_zz"].sum(axis=1) * dx, 1.0)
        assert json.loads(str(data["metadata"]))["label"] == "6-fold a=2"
    assert "kernel written to" in capsys.readouterr().out


def test_modes_subcommand_prints_only_the_table(capsys):
    assert cli.main(["modes", "--a", "3", "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "hyperbolic" in out and "0.57735" in out and "kernel" not in out.lower()


def test_no_transmission_is_reported_not_raised(tmp_path):
    # a < 1: both slow modes are controlled from the bottom; a slab 100 deep transmits nothing
    # (a thin one still passes a little through its bottom plate).
    opts = ["--a", "0.8", "--quick", "--depth", "100", "--no-progress"]
    rc = cli.main(["kernel", *opts, "--npz", str(tmp_path / "k.npz")])
    assert rc == 0 and not (tmp_path / "k.npz").exists()
    rc = cli.main(["family", *opts, "--out", str(tmp_path)])
    (row,) = json.loads((tmp_path / "summary.json").read_text())["families"]
    assert rc == 0 and row["status"] == "no-transmission"
    assert "transmits no vertical force" in row["reason"] and row["transmitted"]["value"] == 0
    assert row["slow_modes"]["classification"] == "bottom-controlled"
    assert validate_summary(json.loads((tmp_path / "summary.json").read_text())) == []


def test_a_failing_family_does_not_stop_the_run(tmp_path, monkeypatch):
    real = report.kernel

    def flaky(fp, *args, **kwargs):
        if fp.params.get("a") == 2.0:
            raise RuntimeError("solver exploded")
        return real(fp, *args, **kwargs)

    monkeypatch.setattr(report, "kernel", flaky)
    rc = cli.main(["--quick", "--only", "6f-a2,6f-a3", "--out", str(tmp_path), "--no-progress"])
    rows = _rows(json.loads((tmp_path / "summary.json").read_text()))
    assert rc == 0
    assert rows["6f-a2"]["status"] == "error" and "solver exploded" in rows["6f-a2"]["reason"]
    assert rows["6f-a2"]["slow_modes"] is not None  # what could be computed is kept
    assert rows["6f-a3"]["status"] == "ok"


def test_report_kernels_use_per_depth_grids_that_meet_tol(quick_report):
    _, proc, summary = quick_report
    assert proc.returncode == 0, proc.stderr[-2000:]
    tol = summary["settings"]["tol"]
    for r in summary["families"]:
        if r["status"] != "ok":
            continue
        ks = r["kernel"]["settings"]
        assert ks["tol"] == tol and len(ks["grids"]) == r["kernel"]["n_z"], r["key"]
        assert r["errors"]["kernel_k_tail"] <= tol / 4 * 1.0001, r["key"]
        assert r["errors"]["kernel_periodic_images"] <= tol / 2 * 1.0001, r["key"]


def test_report_kernels_carry_both_ends_of_the_window_check(quick_report):
    """Every computed kernel carries kernel()'s own window check at both ends (weak:
    ``kernel_window``, strong: ``kernel_window_strong``) and the transmitted fraction's
    change; the window it was solved on is the fixed point's with the strong end moved at
    most, and the kernel flag is set from both ends."""
    out, proc, summary = quick_report
    assert proc.returncode == 0, proc.stderr[-2000:]
    tol = summary["settings"]["tol"]
    with (out / "summary.csv").open() as fh:
        csv_rows = {r["key"]: r for r in csv.DictReader(fh)}
    checked = 0
    for r in summary["families"]:
        if r["kernel"] is None:
            continue
        e, (lo, hi), (k_lo, k_hi) = (
            r["errors"],
            r["truncation"]["window"],
            r["truncation"]["kernel_window"],
        )
        assert k_lo == lo and k_hi >= hi and r["kernel"]["settings"]["window"] == [k_lo, k_hi]
        for name in ("kernel_window", "kernel_window_strong", "transmitted_window"):
            assert 0 <= e[name] < 1, (r["key"], name)
        if r["model"] == "6-fold":  # a single level: no truncation
            assert e["kernel_window"] == e["kernel_window_strong"] == 0.0
        else:
            checked += e["kernel_window_strong"] > 0
        ends = ("kernel_force_balance", "kernel_periodic_images", "kernel_window")
        ends += ("kernel_window_strong",)
        assert r["convergence"]["kernel"] == all(e[k] <= tol for k in ends), r["key"]
        assert float(csv_rows[r["key"]]["err_window_strong"]) == e["kernel_window_strong"]
        assert int(csv_rows[r["key"]]["kernel_window_hi"]) == k_hi
    assert checked >= 10  # every 4N-fold kernel measured a strong-end change


def test_a_kernel_unconverged_at_either_end_is_flagged():
    """The kernel flag and ``max err`` of the summary table take both ends of the window."""
    for end in ("kernel_window", "kernel_window_strong"):
        row = FamilyRow.empty(FamilySpec(8, j=1, p=10.0))
        row.kernel = True  # a computed kernel (its summary is not read here)
        row.errors = {
            "kernel_force_balance": 1e-15,
            "kernel_periodic_images": 1e-3,
            "kernel_window": 1e-4,
            "kernel_window_strong": 1e-4,
        }
        report._convergence(row, 1e-2)
        assert row.convergence.kernel is True
        row.errors[end] = 0.05
        report._convergence(row, 1e-2)
        assert row.convergence.kernel is False and row.kernel_error == 0.05
        lines = summary_table([row]).splitlines()
        cells = re.split(r"\s{2,}", lines[2].strip())
        head = re.split(r"\s{2,}", lines[0].strip())
        assert cells[head.index("max err")] == "5.0e-02"
        assert cells[head.index("conv")] == "---n-"


def test_grids_option_selects_the_kernel_grids(tmp_path):
    # The agreement of the two kinds of grid is tested in test_wavenumbers.py
    # (per-depth grids against a fine uniform grid, to 1e-6); here the option.
    rows = {}
    for grids in ("uniform", "per-depth"):
        argv = ["family", "--a", "2", "--quick", "--grids", grids, "--no-progress"]
        argv += ["--workers", "1" if grids == "uniform" else "2"]
        assert cli.main([*argv, "--out", str(tmp_path / grids)]) == 0
        summary = json.loads((tmp_path / grids / "summary.json").read_text())
        assert summary["settings"]["grids"] == grids
        rows[grids] = summary["families"][0]
    assert "grids" not in rows["uniform"]["kernel"]["settings"]
    assert (
        len(rows["per-depth"]["kernel"]["settings"]["grids"]) == rows["per-depth"]["kernel"]["n_z"]
    )
    # The same k = 0 solve: the same transmitted fraction (1 - a^-2 up to the
    # rigid bottom's reflection at depth 8, 9.4e-6).
    t_u, t_p = (rows[g]["transmitted"]["value"] for g in ("uniform", "per-depth"))
    assert abs(t_u - t_p) < 1e-12 and abs(t_u - 0.75) < 1e-4


def test_summary_says_whether_the_exponents_are_power_laws(quick_report):
    out, _, summary = quick_report
    with (out / "summary.csv").open() as fh:
        csv_rows = {r["key"]: r for r in csv.DictReader(fh)}
    for r in summary["families"]:
        ex = r["exponents"]
        if ex is None:
            continue
        main = ex["tracks"][ex["main_track"]] if ex["main_track"] is not None else None
        for name in ("width", "position"):
            flag = ex[f"{name}_power_law"]
            if ex[f"{name}_exponent"] is None:
                assert flag is None, r["key"]
                continue
            fit = main[name]
            assert flag is fit["power_law"], r["key"]
            assert fit["power_law"] == (fit["exponent_spread"] <= POWER_LAW_SPREAD)
            lo, hi = fit["z_range"]
            assert 0 < lo < hi <= r["kernel"]["depth"] and fit["residual"] >= 0
            assert csv_rows[r["key"]][f"{name}_power_law"] == str(flag), r["key"]


def _s_shaped_row() -> FamilyRow:
    """A row whose width exponent comes from an S-shaped (no power-law) width."""
    x = 0.1 * (np.arange(3000) - 1500)
    z = np.geomspace(1.0, 100.0, 30)
    w = np.exp(2.5 / (1 + np.exp((3.45 - np.log(z)) / 0.3)))
    sigma = np.exp(-0.5 * (x[None] / w[:, None]) ** 2) / w[:, None]
    row = FamilyRow.empty(FamilySpec(6, a=2.0))
    row.exponents = analyse_peaks(x, z, sigma, symmetric=True, fit_from_depth=10.0).exponents
    return row


def test_wide_table_marks_an_exponent_that_is_no_power_law():
    row = _s_shaped_row()
    ex = row.exponents
    assert ex.width_power_law is False
    lines = summary_table([row], wide=True).splitlines()
    head = re.split(r"\s{2,}", lines[0].strip())
    cells = re.split(r"\s{2,}", lines[2].strip())
    assert (
        cells[head.index("width exp")] == f"{ex.width_exponent:.3f}+-{ex.width_exponent_error:.2g}?"
    )
    assert cells[head.index("pos exp")] == "-"  # a central track has no position exponent
    assert "? = not a power law" in "\n".join(lines[3:])
    clean = dataclasses.replace(row, exponents=dataclasses.replace(ex, width_power_law=True))
    cells = re.split(r"\s{2,}", summary_table([clean], wide=True).splitlines()[2].strip())
    assert not cells[head.index("width exp")].endswith("?")


def test_direction_flags_follow_the_directions():
    S = slow_modes(fx.sixfold(2.0))
    sm = SlowModesSummary.of(S, 1e-3, "needle")
    assert sm.direction_converged == (True, True) and len(sm.directions) == 2
    modes = tuple(
        dataclasses.replace(m, converged=m.c > 0) if m.side == "top" else m for m in sm.modes
    )
    flagged = dataclasses.replace(sm, modes=modes)
    assert [c > 0 for c in flagged.directions] == list(flagged.direction_converged)


def test_report_stage_passes_the_flags_to_the_figures(tmp_path, monkeypatch):
    passed = {}
    monkeypatch.setattr(report, "write_figures", lambda *a, **kw: passed.update(kw) or {})
    res = report.run_family(FamilySpec(6, a=2.0), quick_settings(), out_dir=tmp_path)
    row = res.row
    assert passed["directions"] == row.slow_modes.directions
    assert passed["converged"] == row.slow_modes.direction_converged == (True, True)
    assert (
        passed["kernel_error"]
        == row.kernel_error
        == max(v for k, v in row.errors.items() if k.startswith("kernel_") and "residual" not in k)
    )
    assert passed["tol"] == quick_settings().tol


def test_a_kernel_the_size_check_refuses_fails_the_kernel_command(tmp_path, capsys):
    """``kernel --depth 10000 --nz 1000`` is inside the options' ranges, but its grid (1012
    depths of 2^18 points) is refused by the kernel's size check: no npz, exit status 1 and
    one line on stderr naming the limit (it exited 0 with the reason on stdout)."""
    npz = tmp_path / "k.npz"
    opts = ["--a", "2", "--depth", "10000", "--nz", "1000", "--no-progress"]
    assert cli.main(["kernel", *opts, "--npz", str(npz)]) == cli.EXIT_FAILED
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no kernel to write to --npz" in err[0], err
    assert "above the limit of 67108864 points" in err[0] and not npz.exists()
    out = tmp_path / "family"
    rc = cli.main(["family", *opts, "--out", str(out), "--npz", str(npz)])
    assert rc == cli.EXIT_FAILED and not npz.exists()
    assert json.loads((out / "summary.json").read_text())["status"] == "failed"
