"""The examples run as scripts (``--quick``), write their figures and print their tables.

Each quick run takes a few seconds; the full-size numbers are quoted in the
examples' docstrings and in ``tests/test_benchmark_sixfold.py``.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def run_example(name: str, out: Path) -> list[str]:
    """Run ``examples/name --quick --out out``; return its stdout lines."""
    proc = subprocess.run(
        [sys.executable, str(EXAMPLES / name), "--quick", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    return proc.stdout.splitlines()


def assert_png(path: Path) -> None:
    """``path`` is a non-trivial PNG file."""
    assert path.is_file()
    data = path.read_bytes()
    assert data[:8] == PNG_MAGIC and len(data) > 10_000


def test_sixfold_benchmark(tmp_path):
    lines = run_example("sixfold_benchmark.py", tmp_path)
    assert_png(tmp_path / "sixfold_crossover.png")
    assert lines[0].split()[:3] == ["a", "c", "D"]
    rows = {line.split()[0]: line.split() for line in lines[2:7]}
    assert list(rows) == ["1.2", "1.5", "2", "3", "5"]
    for fields in rows.values():
        assert len(fields) == 13
        assert fields[1] == "0.5774"  # c = 1/sqrt3 from the spectrum
        assert fields[2] == fields[3]  # D from the spectrum = the closed form
    assert any(line.startswith("run time") for line in lines)


@pytest.fixture(scope="module")
def peak_widths(peak_widths_run):
    """``peak_widths_vs_depth.py --quick``: run once per session, in the background while the
    rest of the suite runs (``tests/conftest.py``)."""
    out, proc = peak_widths_run
    assert proc.returncode == 0, proc.stderr
    return out, proc.stdout.splitlines()


def rows_of(lines: list[str], family: str) -> list[str]:
    """Table lines of ``family`` (the label followed by a space)."""
    return [line for line in lines if line.startswith(family + " ")]


def test_peak_widths_figures(peak_widths):
    out, _ = peak_widths
    assert_png(out / "peak_widths_sixfold.png")
    assert_png(out / "peak_widths_eightfold.png")


@pytest.mark.parametrize(
    ("family", "kind", "track"),
    [
        ("6-fold a=1", "elliptic", "central"),
        ("6-fold a=1.2", "hyperbolic", None),
        ("6-fold a=1.5", "hyperbolic", "right"),
        ("6-fold a=2", "hyperbolic", "right"),
        ("6-fold a=3", "hyperbolic", "right"),
        ("6-fold a=5", "hyperbolic", "right"),
        ("8-fold isotropic p=10", "elliptic", "central"),
        ("8-fold j=1 (symmetric) p=10", "hyperbolic", "central"),
        ("8-fold j=3 (symmetric) p=10", "hyperbolic", "right"),
        ("8-fold j=5 (antisymmetric) p=10", "hyperbolic", None),
        ("8-fold j=7 (antisymmetric) p=10", "hyperbolic", "right"),
    ],
)
def test_peak_widths_table_rows(peak_widths, family, kind, track):
    _, lines = peak_widths
    rows = rows_of(lines, family)
    assert rows, f"no row for {family}"
    assert all(row[len(family) :].split()[0] == kind for row in rows)
    if track is not None:
        assert any(f" {track} " in row for row in rows)


@pytest.mark.parametrize("j", [2, 4, 6])
def test_peak_widths_lists_skipped_families(peak_widths, j):
    _, lines = peak_widths
    (row,) = [line for line in lines if line.startswith(f"8-fold j={j} (") and "skipped:" in line]
    assert ("zeta_j = 0" in row) if j != 4 else ("do not decay" in row)


def test_asymptotic_study_quick_writes_records_and_resumes(tmp_path):
    lines = run_example("asymptotic_study.py", tmp_path)
    assert "j1 cutoff 0.0001: 2 cases (0 from the store), 2 new rows" in lines[0]
    rows = [json.loads(line) for line in (tmp_path / "asymptotic.jsonl").read_text().splitlines()]
    by_k = {r["K_requested"]: r for r in rows}
    assert sorted(by_k) == [0.1, 0.5]
    for r in rows:
        for name in ("N", "j", "K", "cutoff", "kind", "n_peaks", "width_exponent", "converged"):
            assert name in r
    low, mid = by_k[0.1], by_k[0.5]
    assert low["status"] == "inadmissible" and "ratio must lie between 0.17" in low["reason"]
    assert mid["status"] == "ok" and mid["kind"] == "hyperbolic" and mid["ff_ok"]
    assert mid["N"] == 2 and mid["j"] == 1 and mid["cutoff"] == 1e-4
    assert abs(mid["K_achieved"] - 0.5) < 1e-3
    # Drifting Gaussians: width exponent 1/2 within 1 / (4 D z_min) (z_min = 1e3).
    D_min = min(m["D"] for m in mid["top_modes"])
    assert abs(mid["width_exponent"] - 0.5) < 1 / (4 * D_min * 1e3)
    # One maximum per positive-amplitude pair direction: directions are among the modes' c.
    cs = [m["c"] for m in mid["top_modes"]]
    assert mid["n_peaks"] == len(mid["peak_x_over_z"]) >= 1
    assert all(min(abs(x - c) for c in cs) < 0.01 for x in mid["peak_x_over_z"])
    assert_png(tmp_path / "asymptotic_phase_0.0001.png")
    table = (tmp_path / "asymptotic_table.md").read_text()
    assert "| 0.0001 | j1 | 2 | 0.5 |" in table and "| inadmissible |" in table
    again = run_example("asymptotic_study.py", tmp_path)
    assert "2 cases (2 from the store), 0 new rows" in again[0]
    assert len((tmp_path / "asymptotic.jsonl").read_text().splitlines()) == 2
    # A row that differs from its case's (as after a store entry recomputed with changed code)
    # is superseded by an appended row; the other is not appended again.
    stale = {**mid, "n_peaks": -1}
    (tmp_path / "asymptotic.jsonl").write_text(json.dumps(low) + "\n" + json.dumps(stale) + "\n")
    third = run_example("asymptotic_study.py", tmp_path)
    assert "2 cases (2 from the store), 1 new rows" in third[0]
    last = json.loads((tmp_path / "asymptotic.jsonl").read_text().splitlines()[-1])
    assert last["key"] == mid["key"] and last["n_peaks"] == mid["n_peaks"]
