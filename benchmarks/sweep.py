"""Sweeps that scale: wall time of one sweep on one thread, on process pools, and from its store.

Run from the repository root (a few minutes on 2 cores)::

    python benchmarks/sweep.py              # 3 runs per executor
    python benchmarks/sweep.py --runs 5

The sweep is the 8-fold ``j = 1, 3`` families at ``p = 3, 10, 30`` (six
admissible cases) on the windows ``tol = 1e-3`` picks, compared with 2 more
weak levels (``window="given", extend=2``), slow modes only. Printed per
executor: the median and range of the wall time over the runs, and the
speed-up against one thread measured in the same run. ``store`` is the same
sweep read back from a complete store (nothing recomputed): the cost of
resuming. The datasets of every executor are checked to be equal.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor
from pathlib import Path

import numpy as np
import xarray as xr

from response import sweep
from response.util.workers import usable_cpus

GRID = {"N": 2, "j": [1, 3], "p": [3.0, 10.0, 30.0]}
SETTINGS = {"tol": 1e-3, "window": "given", "extend": 2}


def _timed(make_executor, store: Path | None = None) -> tuple[float, xr.Dataset]:
    with make_executor() as ex:
        start = time.perf_counter()
        ds = sweep(**GRID, **SETTINGS, executor=ex, store=store)
        return time.perf_counter() - start, ds


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3, help="runs per executor [3]")
    args = parser.parse_args(argv)
    cpus = usable_cpus()
    executors = {"1 thread": lambda: ThreadPoolExecutor(1)}
    for n in sorted({1, 2, cpus}):
        executors[f"{n} process{'es' if n > 1 else ''}"] = lambda n=n: ProcessPoolExecutor(n)
    times: dict[str, list[float]] = {name: [] for name in [*executors, "store"]}
    reference = None
    with tempfile.TemporaryDirectory() as tmp:
        store = Path(tmp)
        _timed(executors["1 thread"], store)  # fills the store
        for _ in range(args.runs):
            for name, make in executors.items():
                seconds, ds = _timed(make)
                times[name].append(seconds)
                values = ds.drop_vars("seconds")
                if reference is None:
                    reference = values
                xr.testing.assert_equal(values, reference)
            seconds, ds = _timed(executors["1 thread"], store)
            times["store"].append(seconds)
            xr.testing.assert_equal(ds.drop_vars("seconds"), reference)
    n_ok = int(reference.attrs["n_ok"])
    base = float(np.median(times["1 thread"]))
    print(f"{n_ok} admissible cases of {reference.attrs['n_cases']}, {cpus} usable CPUs")
    print("| executor | median [s] | min-max [s] | speed-up vs 1 thread |")
    print("|---|---|---|---|")
    for name, ts in times.items():
        med = float(np.median(ts))
        print(f"| {name} | {med:.2f} | {min(ts):.2f}-{max(ts):.2f} | {base / med:.2f} |")


if __name__ == "__main__":
    main()
