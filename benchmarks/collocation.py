"""Collocation benchmark: CPU time of one deep 6-fold slab solve per wavenumber.

Run from the repository root::

    python benchmarks/collocation.py            # 7 runs per wavenumber
    python benchmarks/collocation.py --runs 21

The case is the 6-fold ``a = 2`` point, depth 200, 21 output depths, needle
load, at ``k = 0, 0.3, 1, 3`` (the test ``test_sixfold_deep_slab_conserves_force``
checks the same solves for accuracy). Printed: the median and the spread of
the CPU time (``time.process_time``) over the runs, and the mode-matching
solver's median on the same problem, measured in the same run, with their
ratio. On the project's 2-core machine the collocation solve took about 0.1 s
when this was a timed unit test (which failed on a loaded machine).
"""

from __future__ import annotations

import argparse
import os
import time

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

import fixedpoints as fx  # noqa: E402
from fixedpoints.linear import transport  # noqa: E402
from response.bvp.collocation import solve_collocation  # noqa: E402
from response.bvp.loads import make_load  # noqa: E402
from response.bvp.slab import solve_slab  # noqa: E402


def _cpu_times(fn, runs: int) -> np.ndarray:
    out = np.empty(runs)
    for i in range(runs):
        start = time.process_time()
        fn()
        out[i] = time.process_time() - start
    return out


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=7, help="runs per wavenumber [7]")
    args = parser.parse_args(argv)
    T = transport(fx.sixfold(2.0))
    g = make_load(T, "needle", w0=0.0).g
    depth = 200.0
    z = np.linspace(0.0, depth, 21)
    print("| k | collocation median [s] | min-max [s] | modal median [s] | ratio |")
    print("|---|---|---|---|---|")
    for k in (0.0, 0.3, 1.0, 3.0):
        M = T.matrix(k)
        col = _cpu_times(
            lambda M=M: solve_collocation(M, depth, z, top=T.down, g_top=g, bottom=T.up),
            args.runs,
        )
        modal = _cpu_times(
            lambda M=M: solve_slab(M, depth, z, top=T.down, g_top=g, bottom=T.up), args.runs
        )
        ratio = np.median(col) / np.median(modal)
        print(
            f"| {k:g} | {np.median(col):.3f} | {col.min():.3f}-{col.max():.3f} | "
            f"{np.median(modal):.4f} | {ratio:.0f} |"
        )


if __name__ == "__main__":
    main()
