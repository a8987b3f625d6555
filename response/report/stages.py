"""The stage runner: one report family, stage by stage, into a :class:`FamilyRow`.

A *family* (:mod:`response.report.catalogue`) is one fixed point (a 6-fold member,
the 4N-fold isotropic point or an anisotropic ``j``-member) at the report's
parameters (:mod:`response.report.settings`). For each family :func:`run_family`
computes, stage by stage, and records every failure in the family's row
instead of raising:

1. the fixed point on the window that ``Settings.tol`` picks (``tol=`` of the
   :mod:`fixedpoints` constructors); an inadmissible member is *skipped* with
   its ``issues`` as the reason. With ``Settings.cutoff`` a 4N-fold window's weak
   end is the cutoff's level (:mod:`fixedpoints.cutoff`), part of the model: the
   stages below run on that window, nothing checks its weak end, and the kernel
   checks its strong end (``check_window``) in place of stage 4's check;
2. its neutral manifold (``dim ker J``, zero modes of ``M(0)``), recomputed on
   a window extended at the weak end to check the counts;
3. every slow mode (:func:`response.modes.slow.slow_modes`: ``c``, ``D`` or ``b``,
   kind, side, convergence between windows at both ends), on the report's
   window or the ``tol = 1e-4`` one where that is wider;
4. the kernel ``sigma_zz(x, z)`` (:func:`response.kernel`) on the grids the
   settings ask for (see :mod:`response.report.settings`), with its error estimates,
   the window check at both ends among them: :func:`response.kernel`'s own
   (:func:`response.kernels.convergence.window_changes`), which moves a strong end
   that fails ``Settings.tol`` and warns about a weak end that does;
5. peak tracks and power-law fits of peak positions and widths against depth
   (:func:`response.peaks.analysis.analyse_peaks`);
6. optionally, the figures (:func:`response.report.figures.write_figures`).

The 6-fold rows also carry the closed form (:mod:`response.modes.closedforms`) and
their deviations from it. Nothing here prints; :mod:`response.cli.commands` does.
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from fixedpoints.cutoff import with_cutoff
from fixedpoints.fixedpoint import FixedPoint
from fixedpoints.linear import transport
from fixedpoints.neutral import neutral_manifold
from response.kernels.build import kernel
from response.kernels.grids import PerDepthGrid, UniformGrid
from response.kernels.result import Kernel, NoTransmissionError
from response.modes import SlowModes, slow_modes
from response.modes.policy import START_TOL
from response.peaks.analysis import PeakAnalysis, analyse_peaks
from response.util.values import clean, error_line, finite

from .catalogue import FamilySpec
from .figures import write_figures
from .settings import Settings
from .summary import (
    Benchmark,
    FamilyRow,
    KernelSummary,
    NeutralSummary,
    NoTransmission,
    SlowModesSummary,
    Transmitted,
    Truncation,
)

__all__ = ["FamilyResult", "run_family"]


@dataclass
class FamilyResult:
    """A family's summary row and the objects behind it (``None`` where not computed)."""

    spec: FamilySpec
    row: FamilyRow
    fixed_point: FixedPoint | None = None
    extended: FixedPoint | None = None  # the window extended for the neutral counts
    slow_modes: SlowModes | None = None
    kernel: Kernel | None = None
    peaks: PeakAnalysis | None = None


def run_family(
    spec: FamilySpec,
    settings: Settings,
    *,
    out_dir: str | Path | None = None,
    figures: bool = True,
    compute_kernel: bool = True,
    progress: bool = False,
    kernel_fn: Callable | None = None,
) -> FamilyResult:
    """Compute one family; never raises for a failing computation (see the module notes).

    Parameters
    ----------
    spec : FamilySpec
        The family.
    settings : Settings
        Report settings.
    out_dir : path, optional
        Report folder; figures go to ``out_dir / spec.key``.
    figures : bool
        Draw the four figures (needs ``out_dir``).
    compute_kernel : bool
        ``False``: fixed point, neutral manifold and slow modes only.
    progress : bool
        Passed to :func:`response.kernel` (a progress bar over wavenumbers).
    kernel_fn : callable, optional
        Replacement for :func:`response.kernel` (tests).

    Returns
    -------
    FamilyResult
        Failures of any stage (the fixed point included) are recorded in
        ``row.status``, ``row.reason`` and ``row.stage_errors``.
    """
    kernel_fn = kernel_fn or kernel
    t0 = time.perf_counter()
    row = FamilyRow.empty(spec)
    res = FamilyResult(spec=spec, row=row)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            fp = spec.build(settings.tol)
        except Exception as exc:  # noqa: BLE001 - recorded in the row
            row.status, row.reason = "error", f"fixed point: {error_line(exc)}"
            row.elapsed_s = time.perf_counter() - t0
            return res
        res.fixed_point = fp
        row.label = fp.label
        row.family = fp.family
        row.params.fixed_point = clean(fp.params)
        row.issues = list(fp.issues)
        row.remarks = list(fp.remarks)
        row.truncation = Truncation(
            tol=settings.tol,
            window=(int(fp.m[0]), int(fp.m[-1])),
            n_levels=int(fp.n_levels),
            extend_checks=settings.extend if fp.star.level_shift else 0,
        )
        if spec.model == 6:
            row.benchmark = Benchmark.sixfold(spec.a)
        if not fp.admissible:
            row.status = "skipped"
            row.reason = "; ".join(fp.issues)
        else:
            _run_stages(res, settings, out_dir, figures, compute_kernel, progress, kernel_fn)
    row.warnings = sorted({str(w.message).splitlines()[0] for w in caught})
    row.elapsed_s = time.perf_counter() - t0
    return res


def _run_stages(
    res: FamilyResult,
    settings: Settings,
    out_dir: str | Path | None,
    figures: bool,
    compute_kernel: bool,
    progress: bool,
    kernel_fn: Callable,
) -> None:
    fp, row = res.fixed_point, res.row
    cutoff = _cutoff(fp, settings)
    if cutoff is not None:  # the model's weak end: every stage on its window, none to check
        fp = res.fixed_point = with_cutoff(fp, cutoff, int(fp.m[-1]))
        row.truncation.window = (int(fp.m[0]), int(fp.m[-1]))
        row.truncation.n_levels = int(fp.n_levels)
        row.truncation.rule = (
            f"weak end from the cutoff f_min = {cutoff:g} (fixedpoints.cutoff), strong end "
            "from tol="
        )
        row.truncation.extend_checks = 0
    ext = None
    if fp.star.level_shift and cutoff is None:
        ext = fp.with_window(int(fp.m[0]) - settings.extend, int(fp.m[-1]))
        row.truncation.extended_window = (int(ext.m[0]), int(ext.m[-1]))
    res.extended = ext
    ok, value = _stage(row, "neutral", _neutral, fp, ext)
    if ok:
        row.neutral = value
    c_max, elliptic = 0.0, False
    ok, value = _stage(row, "slow_modes", _slow, fp, settings)
    if ok:
        res.slow_modes, row.slow_modes = value
        # The fastest direction a top-fed peak can take, for the period: only converged
        # hyperbolic modes within the steepest downward chain (|c| <= max tan theta).
        steepest = float(np.max(np.abs(np.tan(fp.theta[fp.star.cos > 1e-12]))))
        top = [m for m in res.slow_modes.top if m.kind == "hyperbolic" and m.converged]
        c_max = max((abs(m.c) for m in top if abs(m.c) <= steepest), default=0.0)
        elliptic = res.slow_modes.classification == "elliptic"
    if compute_kernel:
        _kernel_stages(res, settings, out_dir, figures, progress, kernel_fn, c_max, elliptic)
    _benchmark_check(row)
    _convergence(row, settings.tol)
    if row.stage_errors and row.status == "ok":
        row.status = "error"
        row.reason = "; ".join(f"{k}: {v}" for k, v in row.stage_errors.items())


def _cutoff(fp: FixedPoint, settings: Settings) -> float | None:
    """The family's weak-chain cutoff: ``settings.cutoff``, None for the 6-fold model."""
    return settings.cutoff if fp.star.level_shift else None


def _stage(row: FamilyRow, name: str, fn: Callable, *args) -> tuple[bool, Any]:
    """Run one stage, timing it into ``row.timings_s``; a failure goes to ``row.stage_errors``."""
    t0 = time.perf_counter()
    try:
        return True, fn(*args)
    except Exception as exc:  # noqa: BLE001 - recorded in the row
        row.stage_errors[name] = error_line(exc)
        return False, exc
    finally:
        row.timings_s[name] = time.perf_counter() - t0


# ------------------------------------------------------------------ stages


def _neutral(fp: FixedPoint, ext: FixedPoint | None) -> NeutralSummary:
    ne = neutral_manifold(ext) if ext is not None else None
    return NeutralSummary.of(neutral_manifold(fp), ext, ne)


def _slow(fp: FixedPoint, settings: Settings) -> tuple[SlowModes, SlowModesSummary]:
    """The slow modes on the report's window, or the wider one they need at least.

    That is the window ``min(Settings.tol, START_TOL = 1e-4)`` picks (where
    ``slow_modes(window="converge")`` starts), checked at both ends
    (``extend = Settings.extend`` weak levels, one strong level). A kernel at a
    loose ``tol`` can do with less, the slow modes cannot: at ``--quick``
    (``tol = 1e-2``) the 8-fold ``j = 1`` and ``j = 5`` window ``m = -11..3``
    turns one zero mode of ``M(0)`` per sub-network into a fast eigenvalue of
    modulus ``1.1e-6``, which the default ladder cannot separate from the slow
    ones; the ``tol = 1e-4`` window ``m = -24..3`` keeps three zero modes and
    a gap of ``0.27``.
    """
    load = settings.load if settings.load in ("needle", "proportional") else "needle"
    window = fp.windowed(min(settings.tol, START_TOL))
    S = slow_modes(
        window,
        window="given",
        load=load,
        extend=settings.extend,
        rtol=settings.slow_rtol,
        cutoff=_cutoff(fp, settings),
    )
    return S, SlowModesSummary.of(S, settings.slow_rtol, load)


def _kernel(
    fp: FixedPoint,
    settings: Settings,
    z: np.ndarray,
    c_max: float,
    elliptic: bool,
    progress: bool,
    kernel_fn: Callable,
) -> Kernel:
    """The kernel on the grids ``settings.grids`` asks for (see :mod:`response.report.settings`).

    Uniform grids take the period policy of :class:`response.kernels.grids.UniformGrid`
    with ``settings.period_factor`` and the fastest top-fed peak speed ``c_max``;
    an elliptic kernel's period is never doubled. The window is the API's:
    ``window="tol"`` starts from the window ``settings.tol`` picks (that of
    ``fp``, built at ``settings.tol``) and checks it at both ends
    (``WINDOW_EXTEND`` weak levels, ``WINDOW_STRONG`` strong ones), moving a
    strong end that fails ``tol``; ``errors.window``, ``errors.window_strong``
    and ``errors.transmitted_window`` carry the changes.
    """
    dx = settings.dx()
    if settings.grids == "per-depth":
        grid = PerDepthGrid(tol=settings.tol, dx=dx)
    elif settings.grids == "uniform":
        grid = UniformGrid(
            dx=dx,
            factor=settings.period_factor,
            speed=c_max,
            image_tol=settings.tol,
            max_doublings=0 if elliptic else settings.max_doublings,
        )
    else:
        raise ValueError(f"grids must be 'per-depth' or 'uniform', got {settings.grids!r}")
    return kernel_fn(
        fp,
        settings.depth,
        z=z,
        load=settings.load,
        w0=settings.w0,
        level=settings.level,
        angle=settings.angle,
        tol=settings.tol,
        window="tol",
        grid=grid,
        rtol=settings.tol,
        cutoff=_cutoff(fp, settings),
        progress=progress,
        workers=settings.workers,
    )


def _kernel_stages(
    res: FamilyResult,
    settings: Settings,
    out_dir: str | Path | None,
    figures: bool,
    progress: bool,
    kernel_fn: Callable,
    c_max: float,
    elliptic: bool,
) -> None:
    fp, row = res.fixed_point, res.row
    z = settings.z_grid()
    ok, K = _stage(row, "kernel", _kernel, fp, settings, z, c_max, elliptic, progress, kernel_fn)
    if not ok:
        if isinstance(K, NoTransmissionError):
            del row.stage_errors["kernel"]
            row.status = "no-transmission"
            row.reason = error_line(K)
            row.transmitted = NoTransmission()
        return
    res.kernel = K
    row.kernel = KernelSummary.of(K)
    row.errors.update({f"kernel_{k}": v for k, v in K.errors.to_dict().items()})
    if K.errors.transmitted_window is not None:
        row.errors["transmitted_window"] = K.errors.transmitted_window
    row.truncation.kernel_window = tuple(K.settings.window)
    row.transmitted = Transmitted(
        value=K.transmitted,
        slow_modes=row.slow_modes.transmitted_fraction if row.slow_modes else None,
        error=max(
            K.errors.force_balance * abs(K.transmitted),
            row.errors.get("transmitted_window", 0.0),
        ),
    )
    elliptic = row.slow_modes is not None and row.slow_modes.classification == "elliptic"
    ok, peaks = _stage(
        row,
        "peaks",
        lambda: analyse_peaks(
            K.x,
            K.z,
            K.sigma_zz,
            symmetric=transport(fp).mirror.symmetric,
            elliptic=elliptic,
            rel_prominence=settings.rel_prominence,
            fit_from_depth=settings.fit_from * settings.depth,
        ),
    )
    if ok:
        res.peaks, row.exponents = peaks, peaks.exponents
    if figures and out_dir is not None:
        ok, files = _stage(
            row,
            "figures",
            lambda: write_figures(
                Path(out_dir),
                res.spec.key,
                K,
                res.peaks,
                directions=row.slow_modes.directions if row.slow_modes else (),
                converged=row.slow_modes.direction_converged if row.slow_modes else (),
                kernel_error=row.kernel_error,
                tol=settings.tol,
                depths=[d for d in settings.depths if d <= K.depth],
                dpi=settings.dpi,
            ),
        )
        if ok:
            row.files = files


def _benchmark_check(row: FamilyRow) -> None:
    """Compare a 6-fold row with the closed form."""
    bench = row.benchmark
    if not bench or bench.D is None:
        return
    modes = row.slow_modes.modes if row.slow_modes else ()
    if modes:
        bench.c_error = max(abs(abs(m.c) - bench.c) for m in modes)
        bench.D_rel_error = max(
            abs(m.D / bench.D - 1) if finite(m.D) is not None else math.inf for m in modes
        )
    t = row.transmitted
    if t and finite(t.value) is not None:
        bench.transmitted_error = abs(t.value - bench.transmitted)


def _convergence(row: FamilyRow, tol: float) -> None:
    conv = row.convergence
    if row.neutral is not None:
        conv.neutral = row.neutral.converged
    if row.slow_modes is not None:
        conv.slow_modes = row.slow_modes.converged
    if row.kernel is not None:
        errs = row.errors
        keys = (
            "kernel_force_balance",
            "kernel_periodic_images",
            "kernel_window",
            "kernel_window_strong",
        )
        conv.kernel = all(
            finite(errs.get(k)) is not None and errs[k] <= tol for k in keys if k in errs
        )
    t = row.transmitted
    if t is not None and t.converged is None:
        t.converged = bool(finite(t.error) is not None and t.error <= tol)
    if t is not None:
        conv.transmitted = t.converged
    if row.exponents is not None:
        conv.exponents = row.exponents.converged
