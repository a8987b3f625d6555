"""Real-slab kernel benchmark: 8-fold BC1 at d = 100, tol = 1e-4, the nonlinear solve excluded.

Run from the repository root::

    python benchmarks/realslab.py                # d = 100, 3 runs per wavenumber
    python benchmarks/realslab.py --nz 1 --full   # one depth, d, solved in full

The slab is ``nonlinear_slab(fourfold_star(2), d, preset("BC1"), "mirror")`` with its
default window and mesh, without the mesh, window and relaxation checks (solved first,
not timed in the table). Printed, medians over the runs of the CPU time with one BLAS
thread (``time.process_time``; the shared machine's wall clock varies threefold):

* per wavenumber and factorised sub-network of the linearised box scheme
  (:mod:`response.bvp.boxlinear`; the 8-fold slab's two sub-networks are mirror
  images, one LU serves both, ``rhs`` = 2): the assembly of ``A(k) = R'(P) + i k M S``
  and its sparse LU (SuperLU, natural order: scipy offers no refactorisation on a
  stored symbolic structure, so this is the whole factorisation every ``k``); and the
  whole wavenumber as the kernel solves it (assembly, LU, solves, residuals, stresses
  at the nodes), at ``k = 0`` (real) and three complex ``k``;
* the wavenumbers the default per-depth grids need for ``--nz`` depths ``d/nz .. d``
  (default 100) and the needle load, counted on the homogeneous kernel of the fixed
  point the slab's bulk selects, on the slab's window (the two spectra differ by the
  boundary layers only), and that kernel's time;
* the predicted real-slab kernel time: wavenumbers times the cost of one, plus the
  mesh check (``WINDOW_SAMPLE + 1`` solves on half the nodes);
* with ``--full``, the real-slab kernel itself on those depths, timed (an hour of CPU
  at d = 100 with 100 depths).
"""

from __future__ import annotations

import argparse
import os
import time
import warnings

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

import fixedpoints as fx  # noqa: E402
import response  # noqa: E402
from fixedpoints.nonlinear import nonlinear_slab, preset  # noqa: E402
from response.bvp.boxlinear import box_spectrum  # noqa: E402
from response.kernels.build import WINDOW_SAMPLE  # noqa: E402
from response.kernels.realslab import slab_load  # noqa: E402


def _median(fn, runs: int) -> float:
    """Median CPU time (``time.process_time``, one BLAS thread) of ``fn()`` over ``runs``."""
    times = []
    for _ in range(runs):
        start = time.process_time()
        fn()
        times.append(time.process_time() - start)
    return float(np.median(times))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--depth", type=float, default=100.0)
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--nz", type=int, default=100, help="depths d/nz .. d (default 100)")
    parser.add_argument("--full", action="store_true", help="also time the whole kernel")
    args = parser.parse_args()
    import scipy.sparse.linalg as spla

    start = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        slab = nonlinear_slab(
            fx.fourfold_star(2), args.depth, preset("BC1"), "mirror", check=False, relax_check=False
        )
    solve_time = time.perf_counter() - start
    problem = slab_load(slab, "needle")
    boxes = problem.boxes(*problem.mesh(1))
    print(
        f"{slab.label}: status {slab.status}, window m = {slab.m[0]}..{slab.m[-1]}, "
        f"{slab.z.size} nodes, sub-networks of {[b.chains.size for b in boxes]} chains "
        f"(nonlinear solve {solve_time:.1f} s, not counted)"
    )
    print(
        f"{'k':>6} {'box':>4} {'unknowns':>9} {'rhs':>4} {'assembly s':>11} {'LU s':>8} "
        f"{'whole k s':>10}"
    )
    per_k = []
    z_nodes = boxes[0].z
    for k in (0.0, 0.25, 1.0, 4.0):
        for i, box in enumerate(boxes):
            A = box.matrix(k)
            t_a = _median(lambda box=box, k=k: box.matrix(k), args.runs)
            t_lu = _median(lambda A=A: spla.splu(A, permc_spec="NATURAL"), args.runs)
            print(
                f"{k:6.2f} {i:4d} {A.shape[0]:9d} {box.rhs.shape[1]:4d} {t_a:11.3f} {t_lu:8.3f}",
                end="",
            )
        # the whole wavenumber as the kernel solves it: every box, the residuals, the stresses
        whole = _median(
            lambda k=k: box_spectrum(boxes, np.array([k]), problem.load.footprint, z_nodes),
            args.runs,
        )
        print(f" {whole:10.3f}")
        if k > 0:
            per_k.append(whole)
    one_k = float(np.median(per_k))
    z = np.linspace(args.depth / args.nz, args.depth, args.nz)
    print(f"one complex wavenumber, all sub-networks: {one_k:.2f} s CPU (median)")
    if slab.unique:
        start = time.process_time()
        bulk = slab.bulk_fixed_point().with_window(int(slab.m[0]), int(slab.m[-1]))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            H = response.kernel(bulk, args.depth, z, tol=1e-4, window="given", check_window=False)
        homogeneous = time.process_time() - start
        n_k = H.settings.n_k_solved
        predicted = n_k * one_k + (WINDOW_SAMPLE + 1) * one_k / 2
        print(
            f"wavenumbers of the default grids ({args.nz} depths, needle, tol 1e-4): {n_k} "
            f"(homogeneous kernel of {bulk.label}: {homogeneous:.1f} s CPU)"
        )
        print(f"predicted real-slab kernel, refine = 1: {predicted:.0f} s CPU")
    else:
        print(f"the slab is {slab.status!r}: no bulk fixed point to count the wavenumbers on")
    if args.full:
        start = time.process_time()
        K = response.kernel(slab, z)
        print(
            f"real-slab kernel: {time.process_time() - start:.1f} s CPU, refine "
            f"{K.settings.refine}, {K.settings.n_k_solved} wavenumbers, errors "
            f"{K.errors.to_dict()}"
        )


if __name__ == "__main__":
    main()
