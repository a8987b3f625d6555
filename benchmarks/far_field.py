"""Cost of :func:`response.far_field` after its slow-mode call, and of both at a weak-chain cutoff.

Two tables, two targets:

* the default table: for a few members (6-fold, 8-fold ``j = 1``, 8-fold
  isotropic, 12-fold ``j = 1``) the slow modes are computed once (timed once,
  for reference), then ``far_field(fp, z, modes=S)`` is timed ``--runs`` times
  on the default x grid for two depth sets: 100 depths ``100 .. 1000``
  (geometric: the far field is for large depths) and the single depth 1000.
  Target: the far field under 1 s. A far field that is refused (no force reaching
  it: the 8-fold isotropic member) is that row's result, with the time to the refusal.
* ``--cutoff``: the 40-fold members (``--N 10``) ``j = 1`` at ``K = 0.5``
  (``FamilySpec(4N, j=1, K=0.5).build(1e-4)``), the isotropic state and the
  ``j = 2`` and ``j = 3`` normal-form members at ``p = 10`` (``j = 3`` reaches
  ``K`` in ``[1, 2.66]`` only), at the cutoffs ``--cutoffs`` (default ``1e-4,
  1e-6, 1e-8``): ``slow_modes(fp, cutoff=f_min)`` (``window="converge"``, the
  window policy moving the strong end) timed ``--runs`` times, then
  ``far_field(fp, z, modes=S, cutoff=f_min)`` on 100 depths ``1e3 .. 1e5``.
  Targets: the slow modes under 60 s, the far field under 1 s beyond that. A far
  field that does not exist (an ill-posed top-controlled mode, no transmission)
  is that row's result, printed with its reason.

Each table gives the median, the fastest and the slowest run and ``ok``/``fail``
against its target (the script measures, it does not judge: it exits 0). Run
``python benchmarks/far_field.py [--runs N]`` and
``python benchmarks/far_field.py --cutoff [--runs N] [--N N] [--cutoffs F,..]
[--members NAME,..] [--no-far]`` (the cutoff table also gives the CPU time of the
slow modes).
"""

from __future__ import annotations

import argparse
import statistics
import time
import warnings
from collections import Counter
from collections.abc import Callable

import numpy as np

import fixedpoints as fx
from fixedpoints.fixedpoint import FixedPoint
from response import NoTransmissionError, SlowModes, far_field, slow_modes
from response.kernels import farfield
from response.report.catalogue import FamilySpec

TARGET_S = 1.0
MODES_TARGET_S = 60.0

MEMBERS = {
    "6-fold a=2": lambda: fx.sixfold(2.0),
    "8-fold j=1": lambda: fx.anisotropic(2, 1, 10.0),
    "8-fold iso": lambda: fx.isotropic(2, 10.0),
    "12-fold j=1": lambda: fx.anisotropic(3, 1, 10.0),
}

DEPTHS = {"100 z in 100..1000": np.geomspace(100.0, 1000.0, 100), "z = 1000": np.array([1000.0])}

#: The cutoff table's depths: 100 geometric depths 1e3 .. 1e5.
CUTOFF_DEPTHS = np.geomspace(1e3, 1e5, 100)
CUTOFFS = (1e-4, 1e-6, 1e-8)


def cutoff_members(N: int) -> dict[str, Callable[[], FixedPoint]]:
    """The cutoff table's members of the ``4N``-fold model, on their ``tol = 1e-4`` windows."""
    n = 4 * N
    return {
        f"{n}f-j1 K=0.5": lambda: FamilySpec(n, j=1, K=0.5, key="x").build(1e-4),
        f"{n}f-iso p=10": lambda: FamilySpec(n, p=10.0).build(1e-4),
        f"{n}f-j2 p=10": lambda: FamilySpec(n, j=2, p=10.0).build(1e-4),
        f"{n}f-j3 p=10": lambda: FamilySpec(n, j=3, p=10.0).build(1e-4),
    }


def _timed(
    fn: Callable[[], object], runs: int, cpu: list[float] | None = None
) -> tuple[object, list[float]]:
    """The last result of ``runs`` calls of ``fn`` and their wall times (their CPU
    times, ``time.process_time``, appended to ``cpu`` where given)."""
    times, out = [], None
    for _ in range(runs):
        c0, t0 = time.process_time(), time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
        if cpu is not None:
            cpu.append(time.process_time() - c0)
    return out, times


def _stats(times: list[float], target: float) -> str:
    med = statistics.median(times)
    return f"{med:9.3f} {min(times):7.3f} {max(times):7.3f}  {'ok' if med < target else 'fail':<4}"


def _kinds(S: SlowModes) -> str:
    """The top-controlled modes' kinds with their counts, and the bottom-controlled count."""
    top = Counter(m.kind for m in S.top)
    text = " ".join(f"{kind[:4]} {n}" for kind, n in sorted(top.items())) or "none"
    return f"top: {text}; bottom {len(S) - len(S.top)}"


def _at_once(S: SlowModes, z: np.ndarray, x: np.ndarray, w0: float = 1.0) -> np.ndarray:
    """The far field's profiles evaluated on all depths at once (before the blocks of
    :data:`response.kernels.farfield.BLOCK_POINTS`): the reference of the ``ratio`` column."""
    terms = farfield._terms(S)
    fields = np.zeros((3, z.size, x.size))
    for t in terms:
        farfield._add_profile(fields, t, x[None, :], z[:, None], w0)
    return fields / sum(t.amplitude for t in terms)


def far_table(runs: int) -> None:
    """The far field after one slow-mode call, on the small members (the 1 s target).

    ``at once s`` is the median time of the same profiles evaluated on all depths at
    once, as far_field did before its blocks of depths (the profiles only, without
    far_field's fixed costs: the modes' terms, the operator, the load, the force
    integral, which dominate on small grids); ``ratio`` is far_field's median over it,
    and ``max diff`` the largest difference between the two, relative to the largest
    value of each stress (0: identical).
    """
    print(
        f"{'member':<12} {'depths':<19} {'modes s':>8} {'n_x':>8} {'median s':>9} "
        f"{'min s':>7} {'max s':>7}  target {'at once s':>9} {'ratio':>6} {'max diff':>9}"
    )
    for name, build in MEMBERS.items():
        fp = build()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            S, (t_modes,) = _timed(lambda fp=fp: slow_modes(fp), 1)
            for label, z in DEPTHS.items():
                t0 = time.perf_counter()
                try:
                    F, times = _timed(lambda fp=fp, z=z, S=S: far_field(fp, z, modes=S), runs)
                except ValueError as exc:  # a refusal (size, no force reaching the far field)
                    took = time.perf_counter() - t0
                    print(f"{name:<12} {label:<19} refused after {took:.2f} s: {str(exc)[:70]}")
                    continue
                ref, t_ref = _timed(lambda S=S, z=z, x=F.x: _at_once(S, z, x), runs)
                new = (F.sigma_zz, F.sigma_xz, F.sigma_xx)
                diff = max(
                    float(np.max(np.abs(n - o)) / np.max(np.abs(o)))
                    for n, o in zip(new, ref, strict=True)
                )
                ratio = statistics.median(times) / statistics.median(t_ref)
                print(
                    f"{name:<12} {label:<19} {t_modes:8.2f} {F.x.size:8d} "
                    f"{_stats(times, TARGET_S)}   {statistics.median(t_ref):9.3f} {ratio:6.2f} "
                    f"{diff:9.1e}"
                )


def cutoff_table(
    N: int,
    cutoffs: tuple[float, ...],
    runs: int,
    members: tuple[str, ...] = (),
    far: bool = True,
) -> None:
    """Slow modes at each cutoff (the 60 s target), then the far field (the 1 s target).

    ``cpu s`` is the median CPU time (``time.process_time``) of the slow-mode calls,
    which run on one BLAS thread: on a loaded machine it is the time they would take
    on an idle one, where the wall times are not. ``members`` keeps the members whose
    name contains one of its strings (all where empty); ``far=False`` times the slow
    modes only. A call that raises (a cutoff
    the member refuses, a window search that stops at ``max_levels``, an ill-posed
    mode, a size refusal) is timed once and its row gives the reason on the line
    below it.
    """
    print(
        f"{'member':<15} {'cutoff':>7} {'window':>9}  slow_modes: {'cpu s':>7} {'median s':>9} "
        f"{'min s':>7} {'max s':>7}  target conv  far_field: {'n_x':>6} {'median s':>9} "
        f"{'min s':>7} {'max s':>7}  target  modes"
    )
    for name, build in cutoff_members(N).items():
        if members and not any(m in name for m in members):
            continue
        fp = build()
        for f_min in cutoffs:
            head = f"{name:<15} {f_min:7.0e}"
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                t0 = time.perf_counter()
                cpu: list[float] = []
                try:
                    S, t_modes = _timed(lambda fp=fp, f=f_min: slow_modes(fp, cutoff=f), runs, cpu)
                except ValueError as exc:  # no slow modes at this cutoff: the row's result
                    took = time.perf_counter() - t0
                    print(f"{head} {'-':>9}  slow_modes raised after {took:.1f} s\n    {exc}")
                    continue
                lo, hi = S.windows[0]
                modes = (
                    f"{head} {f'{lo}..{hi}':>9}  {'':12}{statistics.median(cpu):7.2f} "
                    f"{_stats(t_modes, MODES_TARGET_S)} "
                    f"{'yes' if S.converged else 'no':<4}"
                )
                if not far:
                    print(f"{modes}  {'':11}{'-':>6}  {_kinds(S)}")
                    continue
                t0 = time.perf_counter()
                try:
                    F, t_far = _timed(
                        lambda fp=fp, f=f_min, S=S: far_field(fp, CUTOFF_DEPTHS, modes=S, cutoff=f),
                        runs,
                    )
                except (ValueError, NoTransmissionError) as exc:  # no far field: the result
                    took = time.perf_counter() - t0
                    print(f"{modes}  far_field: raised after {took:.2f} s  {_kinds(S)}\n    {exc}")
                    continue
            print(f"{modes}  {'':11}{F.x.size:6d} {_stats(t_far, TARGET_S)}  {_kinds(S)}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=7, help="timed runs per row [default 7]")
    parser.add_argument(
        "--cutoff", action="store_true", help="the cutoff table instead of the default one"
    )
    parser.add_argument("--N", type=int, default=10, help="cutoff table: the 4N-fold model")
    parser.add_argument(
        "--cutoffs",
        type=lambda s: tuple(float(v) for v in s.split(",")),
        default=CUTOFFS,
        help="cutoff table: the cutoffs f_min [default 1e-4,1e-6,1e-8]",
    )
    parser.add_argument(
        "--members",
        type=lambda s: tuple(s.split(",")),
        default=(),
        help="cutoff table: only the members whose name contains one of these (e.g. iso,j2)",
    )
    parser.add_argument(
        "--no-far", action="store_true", help="cutoff table: the slow modes only, no far field"
    )
    args = parser.parse_args()
    if args.cutoff:
        cutoff_table(args.N, args.cutoffs, args.runs, args.members, not args.no_far)
    else:
        far_table(args.runs)


if __name__ == "__main__":
    main()
