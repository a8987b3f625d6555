"""Defaults that finish: wall time of the first calls a user writes, at their default accuracy.

Run from the repository root (about a minute)::

    python benchmarks/api_defaults.py            # 3 runs per case
    python benchmarks/api_defaults.py --runs 5

Every fixed point is built with its constructor's defaults (``tol = 1e-13``:
the 8-fold ``j = 1`` member has 89 levels, 712 unknowns), and every call uses
its own default tolerance, so the library chooses the window, the grids and
the solver tolerances. Printed per case: the median and the range of the wall
time over the runs, the target, the window and grid the call chose, and its
largest error estimate (kernels) or convergence (slow modes).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import fixedpoints as fx
from response import kernel, slow_modes

CASES = [
    ("kernel(anisotropic(2, 1, 10.0), 250.0, z=[200.0])", 10.0,
     lambda: kernel(fx.anisotropic(2, 1, 10.0), 250.0, z=[200.0])),
    ("slow_modes(anisotropic(2, 1, 10.0))", 10.0,
     lambda: slow_modes(fx.anisotropic(2, 1, 10.0))),
    ("kernel(anisotropic(3, 1, 10.0), 100.0, z=[10, 100])", 30.0,
     lambda: kernel(fx.anisotropic(3, 1, 10.0), 100.0, z=[10, 100])),
]  # fmt: skip


def describe(result) -> str:
    """What the call chose, and how accurate it says it is."""
    if hasattr(result, "errors"):
        s = result.settings
        return (
            f"window {s.window[0]}..{s.window[1]}, {s.n_k_solved} wavenumbers, "
            f"largest error {result.errors.largest():.1e}"
        )
    return f"windows {result.windows}, converged {result.converged}"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3, help="runs per case [3]")
    args = parser.parse_args(argv)
    print("| call | median [s] | min-max [s] | target [s] | chose |")
    print("|---|---|---|---|---|")
    for name, target, call in CASES:
        times = []
        for _ in range(args.runs):
            start = time.perf_counter()
            result = call()
            times.append(time.perf_counter() - start)
        t = np.array(times)
        print(
            f"| `{name}` | {np.median(t):.2f} | {t.min():.2f}-{t.max():.2f} | < {target:g} | "
            f"{describe(result)} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
