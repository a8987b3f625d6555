"""Cost of the kernel's built-in window check: ``kernel(..., check_window=True)`` against False.

Run from the repository root (a few minutes on a 2-core machine)::

    python benchmarks/window_check.py            # 3 runs per case and setting
    python benchmarks/window_check.py --runs 1

The two settings of each case run alternately in the same process, so the
ratio compares like with like. Printed per case: the median wall time without
and with the check, their ratio, the wavenumbers the kernel solved and the
``errors.window`` the check reports (0 for the 6-fold model, which has a single
level and is not recomputed).
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np

import fixedpoints as fx
from response import KernelWarning, kernel

CASES = [
    ("kernel(sixfold(2.0), 20.0, z=[5, 20])",
     lambda cw: kernel(fx.sixfold(2.0), 20.0, z=[5.0, 20.0], check_window=cw)),
    ("kernel(isotropic(2, 10.0), 20.0, z=[5, 20])",
     lambda cw: kernel(fx.isotropic(2, 10.0), 20.0, z=[5.0, 20.0], check_window=cw)),
    ("kernel(anisotropic(2, 1, 10.0), 250.0, z=[200.0])",
     lambda cw: kernel(fx.anisotropic(2, 1, 10.0), 250.0, z=[200.0], check_window=cw)),
    ("kernel(anisotropic(3, 1, 10.0), 100.0, z=[10, 100])",
     lambda cw: kernel(fx.anisotropic(3, 1, 10.0), 100.0, z=[10.0, 100.0], check_window=cw)),
]  # fmt: skip


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3, help="runs per case and setting [3]")
    args = parser.parse_args(argv)
    print("| call | without [s] | with [s] | ratio | wavenumbers | errors.window |")
    print("|---|---|---|---|---|---|")
    for name, call in CASES:
        times: dict[bool, list[float]] = {False: [], True: []}
        for _ in range(args.runs):
            for cw in (False, True):
                start = time.perf_counter()
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", KernelWarning)  # unconverged windows
                    K = call(cw)
                times[cw].append(time.perf_counter() - start)
                if cw:
                    window = K.errors.window
        off, on = (float(np.median(times[cw])) for cw in (False, True))
        print(
            f"| `{name}` | {off:.2f} | {on:.2f} | {on / off:.2f} | {K.settings.n_k_solved} | "
            f"{window:.1e} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
