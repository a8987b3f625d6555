"""What writing summary.json after every family costs a report run.

Run from the repository root on a finished report folder (seconds)::

    python benchmarks/summary_writes.py REPORT_DIR            # 20 writes per case
    python benchmarks/summary_writes.py REPORT_DIR --runs 50

The report rewrites summary.json and summary.csv (atomically) before and
after every family: ``2 n + 1`` one-line writes while it runs and one
indented write at the end (:mod:`response.report.runner`). This script writes the
folder's rows into a temporary folder the same ways and prints, per way, the
median and range of the wall time of one write, and the cost of a whole run's
writes against the run time the folder's summary records.
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
from pathlib import Path

from response.report.settings import default_settings
from response.report.summary import write_summary


def time_writes(rows: list[dict], indent: int | None, runs: int) -> list[float]:
    """Wall times of ``runs`` calls of :func:`write_summary` with ``indent``."""
    settings = default_settings()
    times = []
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(runs):
            t0 = time.perf_counter()
            write_summary(tmp, rows, settings, 0.0, "benchmark", status="running", indent=indent)
            times.append(time.perf_counter() - t0)
    return times


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("report", type=Path, help="a finished report folder (its summary.json)")
    ap.add_argument("--runs", type=int, default=20, help="writes per case [default 20]")
    args = ap.parse_args()
    obj = json.loads((args.report / "summary.json").read_text())
    rows, elapsed = obj["families"], obj["elapsed_s"]
    n = len(rows)
    size = len(json.dumps(obj, indent=1))
    print(f"{args.report}/summary.json: {n} families, {size / 1e3:.0f} kB, run {elapsed:.1f} s")
    head = f"{'write':<26}{'median':>10}{'min':>10}{'max':>10}{'per run':>10}{'of run':>9}"
    print(head)
    print("-" * len(head))
    total = 0.0
    for label, indent, count in (
        (f"one line (x {2 * n + 1})", None, 2 * n + 1),
        ("indented, final (x 1)", 1, 1),
    ):
        t = time_writes(rows, indent, args.runs)
        med = statistics.median(t)
        total += count * med
        print(
            f"{label:<26}{med * 1e3:>8.1f}ms{min(t) * 1e3:>8.1f}ms{max(t) * 1e3:>8.1f}ms"
            f"{count * med:>9.2f}s{count * med / elapsed:>9.2%}"
        )
    print(f"{'all writes of a run':<56}{total:>9.2f}s{total / elapsed:>9.2%}")


if __name__ == "__main__":
    main()
