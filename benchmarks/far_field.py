"""Cost of :func:`response.far_field` after its slow-mode call: the target is under 1 s.

For a few members (6-fold, 8-fold ``j = 1``, 8-fold isotropic, 12-fold ``j = 1``)
the slow modes are computed once (timed once, for reference), then
``far_field(fp, z, modes=S)`` is timed ``--runs`` times on the default x grid for
two depth sets: 100 depths ``100 .. 1000`` (geometric: the far field is for large
depths) and the single depth 1000.
The table gives the median, the fastest and the slowest run, the x points, and
``ok``/``fail`` against the 1 s target (the script measures, it does not judge:
it exits 0). Run ``python benchmarks/far_field.py [--runs N]``.
"""

from __future__ import annotations

import argparse
import statistics
import time
import warnings

import numpy as np

import fixedpoints as fx
from response import far_field, slow_modes

TARGET_S = 1.0

MEMBERS = {
    "6-fold a=2": lambda: fx.sixfold(2.0),
    "8-fold j=1": lambda: fx.anisotropic(2, 1, 10.0),
    "8-fold iso": lambda: fx.isotropic(2, 10.0),
    "12-fold j=1": lambda: fx.anisotropic(3, 1, 10.0),
}

DEPTHS = {"100 z in 100..1000": np.geomspace(100.0, 1000.0, 100), "z = 1000": np.array([1000.0])}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=7)
    runs = parser.parse_args().runs
    print(
        f"{'member':<12} {'depths':<19} {'modes s':>8} {'n_x':>8} {'median s':>9} "
        f"{'min s':>7} {'max s':>7}  target"
    )
    for name, build in MEMBERS.items():
        fp = build()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            t0 = time.perf_counter()
            S = slow_modes(fp)
            t_modes = time.perf_counter() - t0
        for label, z in DEPTHS.items():
            times = []
            try:
                for _ in range(runs):
                    t0 = time.perf_counter()
                    F = far_field(fp, z, modes=S)
                    times.append(time.perf_counter() - t0)
            except ValueError as exc:  # a size refusal: say so in the table
                print(f"{name:<12} {label:<19} refused: {str(exc)[:70]}")
                continue
            med = statistics.median(times)
            print(
                f"{name:<12} {label:<19} {t_modes:8.2f} {F.x.size:8d} {med:9.3f} "
                f"{min(times):7.3f} {max(times):7.3f}  {'ok' if med < TARGET_S else 'fail'}"
            )


if __name__ == "__main__":
    main()
