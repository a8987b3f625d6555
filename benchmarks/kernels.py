"""Kernel benchmark: wall time against the eigen-decomposition floor and a straightforward loop.

Run from the repository root (takes a few minutes; the machine is shared, so
BLAS is single-threaded unless ``--threads`` says otherwise)::

    python benchmarks/kernels.py                 # all cases, two depth counts each
    python benchmarks/kernels.py --cases 1 2     # a subset
    python benchmarks/kernels.py --quick         # one run each, small samples

Cases (see the performance issue):

1. 6-fold ``a = 2``, depth 200, 4097 wavenumbers (``L = 3200``, ``n_x = 8192``),
   200 depths (and 100), through :func:`response.kernels.build.kernel`.
2. 8-fold symmetric ``j = 1``, ``p = 10``, depth 250, needle at ``m = 0`` with
   footprint 1, depths 1, 5, 10, 20, 50, 100, 200 (and 14 depths), at
   tolerances 1e-4 and 1e-6, through :func:`response.kernels.build.kernel` with
   ``grid=PerDepthGrid(tol)`` (one adaptively refined grid per depth) on a window chosen per
   tolerance, slab residuals checked at ``rtol = tol``.
3. 12-fold ``j = 1``, ``p = 10``, depths 1, 5, 10, 20, 50 (and 10 depths),
   tolerance 1e-4 (``rtol = tol``), on the window ``tol = 1e-4`` gives; its window does not
   converge (see the printed check), so its accuracy is stated against a
   finer grid on the same window and, separately, against deeper windows.

Every kernel row is timed twice, with one worker thread (the same resources as
the floor) and with the default (one per CPU). For each row, in the same run:
the kernel's median wall time over ``--runs``
runs; the size and number of the eigen-decompositions it used; the floor,
the median time of that many real ``numpy.linalg.eig`` calls on random
matrices of that size; their ratio; and the speed-up over a straightforward
implementation (a Python loop over one uniform grid that resolves every
requested depth, calling complex ``numpy.linalg.eig`` and
``numpy.linalg.solve`` on the full matrix, same window). The straightforward
loop costs the same for every wavenumber, so by default it is timed on an
evenly spaced sample of its grid (``--baseline-sample``) and scaled to the
full grid (stated in the table); ``--full-baseline`` runs all of it. Its
amplitudes are checked against the fast solver's on the sampled wavenumbers.

Accuracy: the largest ``max_x |sigma_zz - sigma_ref| / max_x |sigma_ref|`` over
the depths, ``sigma_ref`` a converged reference (deeper window, much finer
grid; stated in the output), evaluated at the kernel's own x points; the
reference's largest value outside the kernel's period counts as error too.
References are cached under ``--cache`` (default ``/tmp/dfcn-bench-cache``).
"""

from __future__ import annotations

import argparse
import os

# Single-threaded BLAS unless asked otherwise: the machine is shared, and the
# floor and the kernel are timed under the same setting either way.
_pre = argparse.ArgumentParser(add_help=False)
_pre.add_argument("--threads", type=int, default=1)
_threads = _pre.parse_known_args()[0].threads
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = str(_threads)

import hashlib  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

import fixedpoints as fx  # noqa: E402
from fixedpoints.linear import transport  # noqa: E402
from response import kernel  # noqa: E402
from response.bvp.loads import make_load  # noqa: E402
from response.bvp.wavenumbers import solve_wavenumbers  # noqa: E402
from response.kernels.convergence import window_changes  # noqa: E402
from response.kernels.grids import PerDepthGrid, UniformGrid  # noqa: E402
from response.kernels.planning import plan_depth_grids  # noqa: E402
from response.kernels.spectra import SpectrumCache  # noqa: E402
from response.util.workers import n_workers  # noqa: E402

# --------------------------------------------------------------------------- timing helpers


def median_time(fn, runs: int) -> tuple[float, object]:
    times, out = [], None
    for _ in range(runs):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return float(np.median(times)), out


def eig_floor(
    n: int, count: int, runs: int, rng: np.random.Generator, complex_: bool = False
) -> float:
    """Median time of ``count`` real (or complex) ``numpy.linalg.eig`` calls on random n x n."""
    A = rng.standard_normal((min(count, 64), n, n))
    if complex_:
        A = A + 1j * rng.standard_normal(A.shape)

    def calls():
        for i in range(count):
            np.linalg.eig(A[i % A.shape[0]])

    return median_time(calls, runs)[0]


# --------------------------------------------------------------------------- straightforward


def straightforward_spectrum(T, load, k: np.ndarray, z: np.ndarray, depth: float) -> np.ndarray:
    """sigma_hat_zz(k, z) by a Python loop: full matrix, complex eig, np.linalg.solve."""
    w = T.f * T.cos**2
    phi = load.footprint(k)
    down, up = T.down, T.up
    g = np.zeros(T.size)
    out = np.zeros((k.size, z.size), dtype=complex)
    for i, kk in enumerate(k):
        if phi[i] < 1e-17:
            continue
        M = T.matrix(kk).astype(complex)
        lam, V = np.linalg.eig(M)
        grow = lam.real > 0
        with np.errstate(under="ignore"):
            e = np.exp(np.where(grow, -lam, lam) * depth)
            Et, Eb = np.where(grow, e, 1.0), np.where(grow, 1.0, e)
            Mm = np.vstack([V[down] * Et, V[up] * Eb])
            g[: down.size] = load.g * phi[i]
            c = np.linalg.solve(Mm, g.astype(complex))
            a = np.where(grow, depth, 0.0)
            u = V @ (c[:, None] * np.exp(lam[:, None] * (z[None, :] - a[:, None])))
        u_full = T.rebuild(kk, u) if T.horizontal.size else u
        out[i] = w @ u_full
    return out


def straightforward_kernel_time(T, load, L, n_k, n_x, z, depth, sample, full):
    """Time of the straightforward kernel on the uniform grid (L, n_k): measured or scaled."""
    j_all = np.arange(n_k)
    if full or n_k <= sample:
        j = j_all
    else:
        j = np.unique(np.linspace(0, n_k - 1, sample).round().astype(int))
    k = 2 * np.pi * j / L
    t = time.perf_counter()
    spec = straightforward_spectrum(T, load, k, z, depth)
    t_loop = time.perf_counter() - t
    t = time.perf_counter()
    full_spec = np.zeros((n_x // 2 + 1, z.size), dtype=complex)
    full_spec[: min(n_k, n_x // 2 + 1)] = 1.0
    np.fft.irfft(full_spec, n_x, axis=0)
    t_fft = time.perf_counter() - t
    scaled = t_loop * n_k / j.size + t_fft
    how = "measured" if j.size == n_k else f"scaled from {j.size}/{n_k} k"
    return scaled, how, k, spec


# --------------------------------------------------------------------------- accuracy


def _direct_profile(k, s, L, x):
    """sigma(x) = (1/L) [s_0 + 2 Re sum_{j>=1} s_j e^{i k_j x}] at arbitrary x (chunked)."""
    out = np.full(x.size, s[0].real / L)
    for a in range(0, x.size, 4096):
        xs = x[a : a + 4096]
        out[a : a + 4096] += 2.0 / L * (np.exp(1j * np.outer(xs, k[1:])) @ s[1:]).real
    return out


class Reference:
    """Per-depth reference spectra (normalised), with a disk cache."""

    def __init__(self, spectra, periods):
        self.spectra, self.periods = spectra, periods  # lists per depth: (k, s)

    @classmethod
    def from_grids(cls, cache, grids):
        scale = cache.get(np.array([0]))[0, 0].real.mean()
        spectra, periods = [], []
        for i, g in enumerate(grids):
            keys = g.keys()
            spectra.append((cache.k(keys), cache.get(keys)[0, :, i] / scale))
            periods.append(g.period)
        return cls(spectra, periods)

    def save(self, path):
        np.savez(
            path,
            periods=np.array(self.periods),
            **{f"k{i}": k for i, (k, _) in enumerate(self.spectra)},
            **{f"s{i}": s for i, (_, s) in enumerate(self.spectra)},
        )

    @classmethod
    def load(cls, path):
        d = np.load(path)
        n = d["periods"].size
        return cls([(d[f"k{i}"], d[f"s{i}"]) for i in range(n)], list(d["periods"]))

    def error(self, i: int, x: np.ndarray, sigma: np.ndarray) -> float:
        """max |sigma - ref| / max |ref| on x, and the reference outside [x0, x_end]."""
        k, s = self.spectra[i]
        L = self.periods[i]
        # The reference is its Fourier series inside its own period and zero
        # outside (its grid bounds sigma at the period's edge by 1e-9).
        ref = np.zeros(x.size)
        own = np.abs(x) < L / 2
        ref[own] = _direct_profile(k, s, L, x[own])
        peak = np.abs(ref).max()
        err = np.abs(sigma - ref).max()
        # Outside the kernel's x range (if the reference's period is longer):
        # the kernel is zero there, so the reference itself is the error.
        if L / 2 > x[-1]:
            xo = np.linspace(x[-1], L / 2, 2048)
            xo = np.r_[-xo[::-1], xo]
            err = max(err, np.abs(_direct_profile(k, s, L, xo)).max())
        return float(err / peak)


def cached_reference(cache_dir: Path, tag: str, build) -> Reference:
    path = cache_dir / f"{hashlib.sha1(tag.encode()).hexdigest()[:16]}.npz"
    if path.exists():
        return Reference.load(path)
    t = time.perf_counter()
    ref = build()
    print(f"    (reference {tag}: {time.perf_counter() - t:.1f} s, cached in {path})", flush=True)
    ref.save(path)
    return ref


# --------------------------------------------------------------------------- table


ROWS: list[dict] = []


def report(row: dict) -> None:
    ROWS.append(row)
    print(
        "  {case:<22} {nz:>3} depths  tol {tol:<7} err {err:.1e}  window {window:<8} "
        "eig {eig:<16} n_k {n_k:>5} n_eig {n_eig:>5}  kernel {t1:7.3f} s (1 worker) "
        "{t:7.3f} s ({workers} workers)  floor {floor:7.3f} s  ratio {ratio1:5.2f} / "
        "{ratio:5.2f}  (complex floor {floor_c:7.3f} s)  straightforward {t_sf:8.2f} s ({how})  "
        "speed-up {speedup1:6.1f} / {speedup:6.1f}".format(**row),
        flush=True,
    )


def print_table() -> None:
    head = (
        "| case | depths | tol | max error | window | eig size (kind) | n_k | n_eig | "
        "kernel, 1 worker [s] | kernel, all CPUs [s] | floor [s] | kernel/floor (1 worker) | "
        "kernel/floor (all CPUs) | complex floor [s] | straightforward [s] | "
        "speed-up (1 worker) | speed-up (all CPUs) |"
    )
    print("\n" + head)
    print("|" + "|".join(["---"] * 17) + "|")
    for r in ROWS:
        print(
            f"| {r['case']} | {r['nz']} | {r['tol']} | {r['err']:.1e} | {r['window']} | "
            f"{r['eig']} | {r['n_k']} | {r['n_eig']} | {r['t1']:.3f} | {r['t']:.3f} | "
            f"{r['floor']:.3f} | {r['ratio1']:.2f} | {r['ratio']:.2f} | {r['floor_c']:.3f} | "
            f"{r['t_sf']:.2f} ({r['how']}) | {r['speedup1']:.1f} | {r['speedup']:.1f} |"
        )


def _eig_label(eig: dict) -> tuple[str, int]:
    """Dominant decomposition 'n x n kind' and its size."""
    key = max(eig, key=lambda s: int(s.split("x")[0]) ** 3 * eig[s])
    return key, int(key.split("x")[0])


def timed_both(args, make) -> tuple[float, float, object]:
    """Median times of ``make(workers)`` with one worker and with the default count."""
    make(1)  # warm-up (FFT plans, caches)
    t1, _ = median_time(lambda: make(1), args.runs)
    make(None)
    t, K = median_time(lambda: make(None), args.runs)
    return t1, t, K


def _row(args, rng, case, nz, tol, err, window, K, t1, t, t_sf, how) -> dict:
    """A table row: the kernel's times against its floors and the straightforward loop."""
    stats = K.spectrum.stats
    label, n = _eig_label(stats["eig"])
    floor = eig_floor(n, stats["n_eig"], args.runs, rng)
    floor_c = eig_floor(n, stats["n_eig"], args.runs, rng, complex_=True)
    return dict(
        case=case,
        nz=nz,
        tol=tol,
        err=err,
        window=window,
        eig=label,
        n_k=stats["n_k"],
        n_eig=stats["n_eig"],
        t1=t1,
        t=t,
        workers=n_workers(None),
        floor=floor,
        ratio1=t1 / floor,
        ratio=t / floor,
        floor_c=floor_c,
        t_sf=t_sf,
        how=how,
        speedup1=t_sf / t1,
        speedup=t_sf / t,
    )


# --------------------------------------------------------------------------- cases


def case1(args, rng):
    print("Case 1: 6-fold a = 2, depth 200, 4097 wavenumbers (L = 3200, n_x = 8192)", flush=True)
    fp = fx.sixfold(2.0)
    T = transport(fp)
    L, n_x, depth = 3200.0, 8192, 200.0
    ld = make_load(T, "needle", w0=1.0)
    # Reference: twice the period, half the spacing (16385 wavenumbers).
    z_all = {200: np.linspace(1.0, 200.0, 200), 100: np.linspace(2.0, 200.0, 100)}
    for nz in (200, 100):
        z = z_all[nz]
        t1, t, K = timed_both(
            args,
            lambda w, z=z: kernel(
                fp, depth, z=z, grid=UniformGrid(period=L, dx=L / n_x), rtol=1e-8, workers=w
            ),
        )
        ref = kernel(fp, depth, z=z, grid=UniformGrid(period=2 * L, dx=L / n_x / 2), rtol=1e-8)
        # Our x points are every second reference point inside |x| < L/2.
        sub = ref.sigma_zz[:, n_x : 3 * n_x : 2]
        err_in = np.abs(K.sigma_zz - sub).max(axis=1) / np.abs(ref.sigma_zz).max(axis=1)
        outside = np.abs(np.r_["1", ref.sigma_zz[:, :n_x], ref.sigma_zz[:, 3 * n_x :]]).max(axis=1)
        err = float(np.max(np.maximum(err_in, outside / np.abs(ref.sigma_zz).max(axis=1))))
        # Cheap at 4 x 4: always the full loop.
        t_sf, how, ks, spec = straightforward_kernel_time(
            T, ld, L, n_x // 2 + 1, n_x, z, depth, n_x, True
        )
        idx = np.round(ks * L / (2 * np.pi)).astype(int)
        agree = np.abs(spec - K.spectrum.sigma_zz[idx]).max() / np.abs(spec).max()
        report(_row(args, rng, "1: 6-fold a=2", nz, "grid", err, "-", K, t1, t, t_sf, how))
        print(f"    straightforward vs fast sigma_hat_zz on its sample: {agree:.1e} (relative)")
    print("    reference: L = 6400, n_x = 32768 (16385 wavenumbers), same solver")


def _reference(args, tag, fp_ref, depth, z_ref, ref_tol):
    def build():
        T = transport(fp_ref)
        ld = make_load(T, "needle", w0=1.0, level=0)
        cache = SpectrumCache(T, ld, z_ref, depth)
        return Reference.from_grids(cache, plan_depth_grids(cache, tol=ref_tol, split=False))

    return cached_reference(
        Path(args.cache),
        f"{tag} ref window {fp_ref.m[0]}..{fp_ref.m[-1]} tol {ref_tol} z {list(z_ref)} d {depth}",
        build,
    )


def _per_depth_case(args, rng, name, fp_base, window, tol, depth, z, ref, z_ref):
    fp = fp_base.with_window(*window)
    kw = dict(w0=1.0, level=0, tol=tol, window="given", grid=PerDepthGrid(tol), rtol=tol)
    t1, t, K = timed_both(args, lambda w: kernel(fp, depth, z, workers=w, **kw))
    T = transport(fp)
    where = [int(np.flatnonzero(z_ref == zi)[0]) for zi in z]
    errs = [ref.error(j, K.x, K.sigma_zz[i]) for i, j in enumerate(where)]
    # Straightforward: one uniform grid that resolves every depth (largest period,
    # largest k_max of the per-depth grids), full matrix.
    L = max(g.period for g in K.grids)
    k_max = max(g.k_max for g in K.grids)
    n_k = int(np.floor(k_max * L / (2 * np.pi))) + 1
    n_x = int(2 ** np.ceil(np.log2(max(g.n_x * L / g.period for g in K.grids))))
    ld = make_load(T, "needle", w0=1.0, level=0)
    t_sf, how, ks, spec = straightforward_kernel_time(
        T, ld, L, n_k, n_x, z, depth, args.baseline_sample, args.full_baseline
    )
    fast = solve_wavenumbers(T, ld, ks, z, depth).sigma_zz
    agree = np.abs(spec - fast).max() / np.abs(spec).max()
    window_label = f"{window[0]}..{window[1]}"
    report(_row(args, rng, name, z.size, f"{tol:g}", max(errs), window_label, K, t1, t, t_sf, how))
    print(
        f"    per-depth errors {[f'{e:.1e}' for e in errs]}; grids (L, n_k): "
        f"{[[(int(b.period), b.n_k) for b in g.bands] for g in K.grids]}; uniform grid L = {L:g}, "
        f"n_k = {n_k} ({T.size}x{T.size} complex); straightforward vs fast on its sample: "
        f"{agree:.1e}; Schur fallbacks: {K.spectrum.stats['fallback']}",
        flush=True,
    )
    return K


def case2(args, rng):
    print("Case 2: 8-fold j = 1 (symmetric), p = 10, depth 250, needle m = 0, w0 = 1", flush=True)
    base = fx.anisotropic(2, 1, 10.0, tol=1e-4)
    z7 = np.array([1.0, 5, 10, 20, 50, 100, 200])
    z14 = np.sort(np.r_[z7, 2.0, 3, 7, 15, 30, 70, 150])
    ref = _reference(args, "case2", base.with_window(-40, 5), 250.0, z14, 1e-9)
    windows = {1e-4: (-14, 3), 1e-6: (-21, 3)}
    for tol in (1e-4, 1e-6):
        for z in (z7, z14):
            _per_depth_case(
                args, rng, "2: 8-fold j=1 p=10", base, windows[tol], tol, 250.0, z, ref, z14
            )
    print("    reference: window -40..5 (368 wide), per-depth grids at tol 1e-9, same solver")


def case3(args, rng):
    print("Case 3: 12-fold j = 1, p = 10, depths 1..50, tol 1e-4", flush=True)
    base = fx.anisotropic(3, 1, 10.0, tol=1e-4)
    window = (int(base.m[0]), int(base.m[-1]))
    z5 = np.array([1.0, 5, 10, 20, 50])
    z10 = np.sort(np.r_[z5, 2.0, 3, 7, 15, 30])
    ref = _reference(args, "case3", base, 250.0, z10, 1e-9)
    kernels = [
        _per_depth_case(args, rng, "3: 12-fold j=1 p=10", base, window, 1e-4, 250.0, z, ref, z10)
        for z in (z5, z10)
    ]
    print(f"    reference: same window {window[0]}..{window[1]}, per-depth grids at tol 1e-9")
    # The library's window check (docs/tolerances.rst, "Window policy"): the normalised
    # amplitudes on a sample of the kernel's wavenumbers against deeper windows (and one
    # strong level more, the same for every row).
    worst = 0.0
    for lo in (-20, -30, -40):
        check = window_changes(kernels[0], 1e-4, weak_levels=window[0] - lo, rtol=1e-4)
        worst = max(worst, check.weak, check.strong)
        print(
            f"    window check: m_lo {window[0]} -> {lo} changes normalised sigma_hat_zz by up "
            f"to {check.weak:.1e} (transmitted by {check.transmitted_weak:.1e}); one strong "
            f"level more: {check.strong:.1e}"
        )
    print(
        f"    -> the window is {'NOT ' if worst > 1e-4 else ''}converged at 1e-4 for these "
        "depths; the accuracy above is against a finer grid on the same window"
    )


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--cases", type=int, nargs="*", default=[1, 2, 3])
    p.add_argument("--runs", type=int, default=3, help="runs per median (default 3)")
    p.add_argument("--baseline-sample", type=int, default=48)
    p.add_argument("--full-baseline", action="store_true")
    p.add_argument("--cache", default="/tmp/dfcn-bench-cache")
    p.add_argument("--threads", type=int, default=1, help="BLAS threads (default 1)")
    p.add_argument("--quick", action="store_true", help="one run per median, small samples")
    args = p.parse_args()
    if args.quick:
        args.runs, args.baseline_sample = 1, 16
    Path(args.cache).mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(0)
    print(
        f"BLAS threads: {_threads}; kernel workers: 1 and {n_workers(None)}; "
        f"runs per median: {args.runs}; load: {os.getloadavg()}"
    )
    warnings.simplefilter("default")
    for c in args.cases:
        {1: case1, 2: case2, 3: case3}[c](args, rng)
    print_table()
    print(f"load at the end: {os.getloadavg()}")


if __name__ == "__main__":
    main()
