"""The examples run as scripts (``--quick``), write their figures and print their tables.

Each quick run takes a few seconds; the full-size numbers are quoted in the
examples' docstrings and in ``tests/test_benchmark_sixfold.py``.
"""

from __future__ import annotations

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
