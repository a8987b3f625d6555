"""Real-slab kernel benchmark: 8-fold BC1 (mirror bottom), tol = 1e-4, the nonlinear solve excluded.

Run from the repository root::

    python benchmarks/realslab.py                        # d = 100: per-k table, grid counts
    python benchmarks/realslab.py --depth 50 --full      # and the whole default kernel, timed
    python benchmarks/realslab.py --depth 100 --full --nz 100

The slab is ``nonlinear_slab(fourfold_star(2), d, preset("BC1"), "mirror")`` with its
default window and mesh, without the mesh, window and relaxation checks (solved first,
not timed). Printed, medians over ``--runs`` of the CPU time with one BLAS thread
(``time.process_time``; the shared machine's wall clock varies threefold), all in the
same run:

* per wavenumber, one factorised sub-network (the 8-fold slab's two sub-networks are
  mirror images, one LU serves both): the LU fill and time of SuperLU in natural order
  (the solver before this benchmark's change), SuperLU with COLAMD, and the staircase
  elimination (:func:`response.bvp.boxlinear.staircase_solve`, dense blocks node by
  node), with the ratios to natural order; and the whole wavenumber as the kernel solves
  it (:func:`response.bvp.boxlinear.box_spectrum`: assembly, solve, residuals, stresses);
* the wavenumbers the per-depth grids need for ``--nz`` depths ``d/nz .. d`` (needle
  load), counted on the homogeneous kernel of the fixed point the slab's bulk selects on
  the slab's window (the two spectra differ by the boundary layers only), with a leaking
  coarse band collapsed to one fine uniform band (the homogeneous kernel's default)
  and with its period doubled (the real-slab kernel's), and the two kernels' largest
  profile difference;
* the predicted real-slab kernel time: wavenumbers times one wavenumber's cost;
* with ``--full``, the real-slab kernel itself (``response.kernel(slab, z)``), timed
  (CPU and wall), per ``--schemes`` (``extrapolated``, the default kernel;
  ``plain``, refinement on one mesh, the default before), with its refinement,
  wavenumbers, error estimates and the ratio to the first scheme's CPU time.
"""

from __future__ import annotations

import argparse
import os
import time
import warnings

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402
import scipy.sparse.linalg as spla  # noqa: E402

import fixedpoints as fx  # noqa: E402
import response  # noqa: E402
import response.kernels.planning as planning  # noqa: E402
from fixedpoints.nonlinear import nonlinear_slab, preset  # noqa: E402
from response.bvp.boxlinear import box_spectrum, staircase_solve  # noqa: E402
from response.kernels.realslab import slab_kernel, slab_load  # noqa: E402


def _median(fn, runs: int) -> float:
    """Median CPU time (``time.process_time``, one BLAS thread) of ``fn()`` over ``runs``."""
    times = []
    for _ in range(runs):
        start = time.process_time()
        fn()
        times.append(time.process_time() - start)
    return float(np.median(times))


def _homogeneous(bulk, depth: float, z: np.ndarray, leak: str):
    """The bulk's homogeneous kernel with per-depth grids planned with ``leak``; CPU s."""
    original = planning.plan_depth_grids

    def planned(*args, **kwargs):
        return original(*args, **{**kwargs, "leak": leak})

    planning.plan_depth_grids = planned
    try:
        start = time.process_time()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            K = response.kernel(bulk, depth, z, tol=1e-4, window="given", check_window=False)
        return K, time.process_time() - start
    finally:
        planning.plan_depth_grids = original


def _full(slab, z: np.ndarray, schemes: list[str]) -> None:
    """Time the whole default kernel (``response.kernel(slab, z)``) per scheme; print a table."""
    rows = []
    for scheme in schemes:
        options = {"extrapolated": {}, "plain": {"extrapolate": False}}[scheme]
        start, wall = time.process_time(), time.perf_counter()
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            K = slab_kernel(slab, z, progress=True, **options)
        cpu, wall = time.process_time() - start, time.perf_counter() - wall
        rows.append((scheme, cpu, wall, K))
        for w in caught:
            print(f"  {scheme}: warning: {str(w.message)[:200]}")
    print(
        f"{'scheme':>13} {'CPU s':>8} {'wall s':>8} {'refine':>6} {'n_k':>5} "
        f"{'mesh est':>9} {'k tail':>9} {'images':>9} {'CPU / first':>11}"
    )
    for scheme, cpu, wall, K in rows:
        e = K.errors
        print(
            f"{scheme:>13} {cpu:8.1f} {wall:8.1f} {K.settings.refine:6d} "
            f"{K.settings.n_k_solved:5d} {e.mesh:9.2e} {e.k_tail:9.2e} "
            f"{e.periodic_images:9.2e} {cpu / rows[0][1]:11.2f}"
        )
    if len(rows) > 1:
        a, b = rows[0][3], rows[1][3]
        if a.sigma_zz.shape == b.sigma_zz.shape:
            diff = np.abs(a.sigma_zz - b.sigma_zz).max(axis=1) / np.abs(b.sigma_zz).max(axis=1)
            print(f"largest profile difference {rows[0][0]} - {rows[1][0]}: {diff.max():.2e}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--depth", type=float, default=100.0)
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--nz", type=int, default=100, help="depths d/nz .. d (default 100)")
    parser.add_argument("--full", action="store_true", help="also time the whole kernel")
    parser.add_argument(
        "--schemes",
        default="extrapolated",
        help="with --full, comma-separated: extrapolated (the default kernel), plain "
        "(the default before extrapolation: refine on one mesh)",
    )
    parser.add_argument("--no-grids", action="store_true", help="skip the grid counts")
    args = parser.parse_args()

    start = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        slab = nonlinear_slab(
            fx.fourfold_star(2), args.depth, preset("BC1"), "mirror", check=False, relax_check=False
        )
    solve_time = time.perf_counter() - start
    problem = slab_load(slab, "needle")
    boxes = problem.boxes(*problem.mesh(1))
    box = boxes[0]
    print(
        f"{slab.label}: status {slab.status}, window m = {slab.m[0]}..{slab.m[-1]}, "
        f"{slab.z.size} nodes, sub-networks of {[b.chains.size for b in boxes]} chains, "
        f"{box.jacobian.shape[0]} unknowns (nonlinear solve {solve_time:.1f} s wall, not counted)"
    )
    print(f"load: {os.getloadavg()[0]:.1f} (1-minute average) at the start")
    print(
        f"{'k':>5} {'natural nnz':>12} {'s':>7} {'COLAMD nnz':>11} {'s':>7} {'staircase s':>12} "
        f"{'natural/stair':>14} {'COLAMD/stair':>13} {'whole k s':>10}"
    )
    per_k = []
    for k in (0.0, 0.25, 1.0, 4.0):
        A = box.matrix(k).astype(complex).tocsc()
        b = box.rhs.astype(complex)
        row = []
        for spec in ("NATURAL", "COLAMD"):
            lu = spla.splu(A, permc_spec=spec)
            t = _median(lambda A=A, s=spec, b=b: spla.splu(A, permc_spec=s).solve(b), args.runs)
            row += [lu.L.nnz + lu.U.nnz, t]
        t_s = _median(lambda k=k, b=b: staircase_solve(box.staircase, k, b), args.runs)
        whole = _median(
            lambda k=k: box_spectrum(boxes, np.array([k]), problem.load.footprint, box.z),
            args.runs,
        )
        print(
            f"{k:5.2f} {row[0]:12d} {row[1]:7.3f} {row[2]:11d} {row[3]:7.3f} {t_s:12.3f} "
            f"{row[1] / t_s:14.2f} {row[3] / t_s:13.2f} {whole:10.3f}"
        )
        if k > 0:
            per_k.append(whole)
    one_k = float(np.median(per_k))
    print(f"one complex wavenumber as the kernel solves it: {one_k:.3f} s CPU (median)")
    z = np.linspace(args.depth / args.nz, args.depth, args.nz)
    if not args.no_grids and slab.unique:
        bulk = slab.bulk_fixed_point().with_window(int(slab.m[0]), int(slab.m[-1]))
        counts = {}
        for leak in ("collapse", "double"):
            K, seconds = _homogeneous(bulk, args.depth, z, leak)
            counts[leak] = (K, seconds)
            print(
                f"per-depth grids, {args.nz} depths, leak {leak!r}: {K.settings.n_k_solved} "
                f"wavenumbers (homogeneous kernel {seconds:.1f} s CPU); predicted real-slab "
                f"kernel at refine 1: {K.settings.n_k_solved * one_k:.0f} s CPU"
            )
        a, b_ = counts["collapse"][0], counts["double"][0]
        other = np.array(
            [np.interp(a.x, b_.x, b_.sigma_zz[i], period=b_.period) for i in range(z.size)]
        )
        diff = np.abs(other - a.sigma_zz).max(axis=1) / np.abs(a.sigma_zz).max(axis=1)
        print(f"largest profile difference between the two grids: {diff.max():.2e} of the peak")
    elif not args.no_grids:
        print(f"the slab is {slab.status!r}: no bulk fixed point to count the wavenumbers on")
    if args.full:
        _full(slab, z, args.schemes.split(","))
    print(f"load: {os.getloadavg()[0]:.1f} (1-minute average) at the end")


if __name__ == "__main__":
    main()
