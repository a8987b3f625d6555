"""Cost of the "more directions" study: sparse against dense slow modes, and a 6-fold-N kernel.

Run from the repository root::

    python benchmarks/directions.py             # 3 runs of each case
    python benchmarks/directions.py --runs 1

Cases (members matched at stress ratio ``K = sigma_xx/sigma_zz = 0.5``,
:func:`fixedpoints.matching.stress_ratio_member`; the normal form
``q0 = x0 = 1`` of the ``j = 1`` family at ``N = 10`` sits on a single level
and is no test of anything):

* ``slow modes N``: :func:`response.slow_modes` with its window check
  (``window="converge"``), ``solver="sparse"`` against ``solver="dense"``,
  on the ladder that the study uses (:func:`response.modes.k_ladder` of the
  spectral gap of ``M(0)``, :func:`response.modes.spectral_gap`, on the
  ``tol = 1e-4`` window: ``k_max = 1e-2 min(1, gap/0.05)``); the values of
  the two are compared too;
* ``kernel N = 6``: :func:`response.kernel` at depth 100, ``tol = 1e-4``
  (the kernel needs every eigenpair at each ``k``: there is no sparse path).

* ``crossover`` (``--crossover``): :func:`response.slow_modes` with
  ``window="given"``, ``extend=[1]`` on 8- and 12-fold windows of growing
  size, dense against sparse: where the sparse path starts to pay
  (:data:`response.modes.SPARSE_MIN_SIZE`).

Printed: median and min-max wall time over the runs, and the dense/sparse
ratio from the same run.
"""

from __future__ import annotations

import argparse
import math
import os
import time
import warnings

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

import fixedpoints as fx  # noqa: E402
from fixedpoints.linear import transport  # noqa: E402
from fixedpoints.matching import stress_ratio_member  # noqa: E402
from response import kernel, slow_modes  # noqa: E402
from response.modes import SPARSE_MIN_SIZE, k_ladder, spectral_gap  # noqa: E402


def _times(fn, runs: int) -> tuple[np.ndarray, object]:
    out, value = np.empty(runs), None
    for i in range(runs):
        start = time.perf_counter()
        value = fn()
        out[i] = time.perf_counter() - start
    return out, value


def _ladder(fp) -> dict:
    """The study's ladder: the default one, scaled down where the spectral gap of the
    ``tol = 1e-4`` window is small (:func:`response.modes.k_ladder`)."""
    return k_ladder(spectral_gap(fp.windowed(1e-4)))


def _spread(S, R) -> tuple[float, float]:
    """Largest ``|dc|`` and relative ``|dD|`` or ``|db|`` between two SlowModes."""
    dc = dr = 0.0
    for a, b in zip(S.modes, R.modes, strict=True):
        dc = max(dc, abs(a.c - b.c))
        for x, y in ((a.D, b.D), (a.b, b.b)):
            if not (math.isnan(x) or math.isnan(y)):
                dr = max(dr, abs(x - y) / abs(x))
    return dc, dr


#: Windows of the crossover table: (label, fixed point).
CROSSOVER = (
    ("8-fold iso p=10", lambda lo: fx.isotropic(2, 10.0).with_window(lo, 2), (-8, -16, -24)),
    ("8-fold j=1 p=10", lambda lo: fx.anisotropic(2, 1, 10.0).with_window(lo, 3), (-14, -22)),
    ("12-fold j=1 p=10", lambda lo: fx.anisotropic(3, 1, 10.0).with_window(lo, 3), (-6, -10, -20)),
)


def crossover(runs: int) -> None:
    """Dense against sparse slow modes on windows of growing sub-network order."""
    print(f"\nSPARSE_MIN_SIZE = {SPARSE_MIN_SIZE}")
    print("| member | window | sub-network order | dense [s] | sparse [s] | dense/sparse |")
    print("|---|---|---|---|---|---|")
    for label, make, los in CROSSOVER:
        for lo in los:
            fp = make(lo)
            n = max(s.size for s in transport(fp).subnetworks)
            med = {}
            for solver in ("dense", "sparse"):
                t, _ = _times(
                    lambda s=solver, f=fp: slow_modes(f, window="given", extend=[1], solver=s),
                    runs,
                )
                med[solver] = float(np.median(t))
            print(
                f"| {label} | {lo}..{int(fp.m[-1])} | {n} | {med['dense']:.2f} | "
                f"{med['sparse']:.2f} | {med['dense'] / med['sparse']:.2f} |",
                flush=True,
            )


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3, help="runs of each case [3]")
    parser.add_argument("--N", default="6,10", help="N of the slow-mode cases [6,10]")
    parser.add_argument("--no-kernel", action="store_true", help="skip the kernel case")
    parser.add_argument("--crossover", action="store_true", help="only the crossover table")
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")
    if args.crossover:
        crossover(args.runs)
        return
    print("| case | path | median [s] | min-max [s] | dense/sparse | agreement |")
    print("|---|---|---|---|---|---|")
    for N in [int(n) for n in args.N.split(",")]:
        fp = stress_ratio_member(N, 1, 0.5)
        ladder = _ladder(fp)
        res = {}
        for solver in ("sparse", "dense"):
            t, S = _times(
                lambda s=solver, f=fp, lad=ladder: slow_modes(f, solver=s, **lad), args.runs
            )
            res[solver] = (t, S)
        (ts, Ss), (td, Sd) = res["sparse"], res["dense"]
        same = Ss.windows == Sd.windows and len(Ss) == len(Sd)
        dc, dr = _spread(Sd, Ss) if same else (math.nan, math.nan)
        agree = f"|dc| {dc:.1e}, |dD|/D {dr:.1e}" if same else "different windows"
        case = f"slow modes N={N} j=1 K=0.5 (windows {Ss.windows[0]} vs {Ss.windows[-1]})"
        for name, t in (("sparse", ts), ("dense", td)):
            ratio = f"{np.median(td) / np.median(ts):.2f}" if name == "dense" else ""
            print(
                f"| {case} | {name} | {np.median(t):.1f} | {t.min():.1f}-{t.max():.1f} | "
                f"{ratio} | {agree if name == 'dense' else ''} |",
                flush=True,
            )
    if not args.no_kernel:
        fp = stress_ratio_member(6, 1, 0.5)
        z = list(np.geomspace(5.0, 100.0, 10))
        t, K = _times(lambda: kernel(fp, 100.0, z=z, tol=1e-4), args.runs)
        print(
            f"| kernel N=6 j=1 K=0.5, depth 100, tol 1e-4 (window {K.settings.window}) | dense "
            f"| {np.median(t):.1f} | {t.min():.1f}-{t.max():.1f} | | max error "
            f"{K.errors.largest():.1e} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
