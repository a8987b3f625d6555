"""Sweeps over 4N-fold families and parameters: one fixed point per case, any executor, resumable.

A *case* is one fixed point, described by a :class:`response.report.catalogue.FamilySpec`
(``model = 4N``, family ``j``, and either ``p`` or the stress ratio ``K``).
:func:`sweep` runs every case of the grid ``N x j x p`` (the normal-form
members ``q0 = x0 = 1`` at each ``p``) or ``N x j x K`` (the members with
``K = sigma_xx / sigma_zz``, :func:`fixedpoints.matching.stress_ratio_member`:
the members to compare across ``N``, since the normal form at one ``p`` is a
different state for each ``N``) through the public API, each in a call of
:func:`run_case`:

1. the fixed point (:meth:`FamilySpec.build`); a case whose parameters the
   constructors refuse (``j > 4N - 1``; with ``K``: ``K != 1`` at the
   isotropic point ``j = 0``, ``K = 1`` for ``j >= 1``) is *invalid*, one
   whose member has ``issues`` (``zeta_j = 0`` at ``j = N``, ``|zeta_j| < 1``,
   ...) is *inadmissible*, and so is a ``K`` that no admissible member of the
   family reaches: all are kept in the result with the reason, never dropped;
   each case records the stress ratio it has (``stress_ratio``), its ``x0``
   (at ``q0 = 1``) and the ``p`` of its normal form (``normal_p``, Socolar
   2003, Eqs. 3.13), so a ``K`` case says which member was computed;
2. its slow modes (:func:`response.slow_modes`): the classification
   (hyperbolic, elliptic, ill-posed, mixed, bottom-controlled), and each mode's
   ``c``, ``D`` or ``b``, kind, controlling side, power of ``k`` and
   convergence between windows;
3. optionally (``"kernel"`` in ``quantities``) the kernel
   (:func:`response.kernel`) on ``n_z`` geometric depths ``1 .. depth`` and its
   peaks (:func:`response.analyse_peaks`): number of maxima and their
   directions ``x/z`` at the deepest depth, width and position exponents;
4. optionally (``"far_field"`` in ``quantities``) the far field
   (:func:`response.far_field`) from the case's own slow modes (no second
   slow-mode call) at the depths :data:`response.sweeps.records.FAR_FIELD_Z`
   (``1e3 .. 1e5``) and its peaks: the maxima of ``sigma_zz`` and their
   directions at ``z = 1e4``, and the width law ``width ~ z^b`` fitted over
   the depths, an independent check of the modes' kind (``b = 1/2`` for the
   drifting Gaussians of hyperbolic modes, 1 for the Poisson profiles of
   elliptic ones). Where the far field does not exist (ill-posed
   top-controlled modes, no transmitted force) the case keeps
   ``ff_ok = False`` and the reason, with status ``"ok"``.

The cases run on any :class:`concurrent.futures.Executor` (by default a
process pool over the usable CPUs, its workers dying with their parent,
:func:`response.util.workers.die_with_parent`; a Dask cluster through
``distributed.Client(...).get_executor()``). Each finished case is written to
``store`` (:mod:`response.sweeps.store`) as it arrives, so a sweep that was
killed resumes where it stopped; a case that raised is reported with status
``"error"`` and its reason, and is not stored, so the next run tries it again.
The result is an :class:`xarray.Dataset` with one dimension per swept
parameter (see :func:`sweep`).
"""

from __future__ import annotations

import itertools
import os
import sys
import time
import warnings
from collections.abc import Iterable, Sequence
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from fixedpoints.families import normal_form
from fixedpoints.linear import transport
from fixedpoints.validate import (
    boolean,
    choice,
    instance,
    integer,
    interval,
    positive,
    tolerance,
    writable_folder,
)
from response.kernels.build import kernel
from response.kernels.farfield import far_field
from response.modes import MAX_SLOW_LEVELS, ModeRecord, SlowModes, slow_modes
from response.modes.slow import check_slow_order
from response.peaks.analysis import analyse_peaks
from response.report.catalogue import MATCHED_P, FamilySpec
from response.util.values import error_line
from response.util.workers import die_with_parent, pool_size

from .dataset import records_to_dataset
from .records import (
    FAR_FIELD_PEAK_Z,
    FAR_FIELD_Z,
    MODE_FIELDS,
    QUANTITIES,
    SweepRecord,
    SweepSettings,
)
from .store import case_path, load_case, save_case

if TYPE_CHECKING:
    import xarray as xr

__all__ = ["run_case", "sweep", "sweep_cases"]

_NAN = float("nan")


def sweep_cases(
    N: Iterable[int],
    j: Iterable[int],
    p: Iterable[float] = (),
    symmetric: bool | None = None,
    *,
    K: Iterable[float] | None = None,
) -> list[FamilySpec]:
    """The cases of the grid ``N x j x p``, or ``N x j x K``, in that order (``j = 0``: isotropic).

    With ``K`` (and ``p`` empty) each case is the member with stress ratio
    ``K`` (:attr:`FamilySpec.K`), its key ending in ``-K<K>``; else the
    normal-form member at ``p``, its key ending in ``-p<p>``.
    """
    p = tuple(p)
    if K is not None and p:
        raise ValueError(f"give p or K, not both: got p = {list(p)}, K = {K!r}")
    name, values = ("p", p) if K is None else ("K", K)
    return [
        FamilySpec(
            4 * n,
            j=jj or None,
            symmetric=symmetric if jj else None,
            key=f"{4 * n}f-{f'j{jj}' if jj else 'iso'}-{name}{v:g}",
            **{name: v},
        )
        for n, jj, v in itertools.product(N, j, values)
    ]


def run_case(spec: FamilySpec, settings: SweepSettings) -> SweepRecord:
    """Compute one case (see the module notes); never raises for a failing computation.

    Parameters
    ----------
    spec : FamilySpec
        A 4N-fold family at one ``p`` or one stress ratio ``K``.
    settings : SweepSettings
        What to compute.

    Returns
    -------
    SweepRecord
        A failure of any stage gives ``status = "error"`` with its reason;
        what was computed before it is kept.
    """
    t0 = time.perf_counter()
    head = {
        "key": spec.key,
        "N": spec.N,
        "j": spec.j or 0,
        "p": _NAN if spec.p is None else float(spec.p),
        "K": _NAN if spec.K is None else float(spec.K),
    }
    try:
        fp = spec.build(settings.tol)
    except (ValueError, TypeError) as exc:
        status = "inadmissible" if _unreachable(spec, settings.tol, exc) else "invalid"
        return SweepRecord(**head, status=status, reason=error_line(exc), seconds=_since(t0))
    head.update(p=float(fp.params["p"]), **_member_fields(fp, settings.tol))
    if not fp.admissible:
        return SweepRecord(
            **head,
            status="inadmissible",
            reason="; ".join(fp.issues),
            label=fp.label,
            seconds=_since(t0),
        )
    found: dict[str, Any] = {"label": fp.label}
    status, reason = "ok", ""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            stress = fp.stress()
            found["stress_ratio"] = stress.xx / stress.zz
            S = slow_modes(
                fp,
                window=settings.window,
                extend=settings.extend,
                rtol=settings.rtol,
                max_levels=settings.max_levels,
                cutoff=settings.cutoff,
            )
            found.update(_modes_fields(S))
            if "kernel" in settings.quantities:
                found.update(_kernel_fields(fp, S.classification == "elliptic", settings))
            if "far_field" in settings.quantities:
                found.update(_far_field_fields(fp, S, settings))
        except Exception as exc:  # noqa: BLE001 - recorded in the case
            status, reason = "error", error_line(exc)
    notes = dict.fromkeys(_warning_line(w) for w in caught)
    return SweepRecord(
        **head,
        status=status,
        reason=reason,
        **found,
        warnings=tuple(notes),
        seconds=_since(t0),
    )


def _unreachable(spec: FamilySpec, tol: float, exc: Exception) -> bool:
    """Whether a ``K`` case failed because no admissible member has that ``K``.

    True when the family's parameters are valid (its normal-form member can be
    built) and ``K != 1``, so the refusal is
    :func:`fixedpoints.matching.stress_ratio_member` finding no admissible
    member with that ratio; False for refused parameters.
    """
    if spec.K is None or not spec.j or not isinstance(exc, ValueError) or spec.K == 1:
        return False
    try:
        replace(spec, K=None, p=MATCHED_P if spec.p is None else spec.p).build(tol)
    except (ValueError, TypeError):
        return False
    return True


def _member_fields(fp, tol: float) -> dict[str, float]:
    """``x0`` and the normal form's ``p`` of a member (see :class:`SweepRecord`)."""
    prm = fp.params
    if fp.family != "anisotropic":
        return {"x0": _NAN, "normal_p": float(prm["p"])}
    if prm["q0"] == 1.0 and prm["x0"] == 1.0:
        return {"x0": 1.0, "normal_p": float(prm["p"])}
    try:
        normal_p = float(normal_form(fp, tol=tol).fixed_point.params["p"])
    except ValueError:
        normal_p = _NAN
    return {"x0": float(prm["x0"] / prm["q0"]), "normal_p": normal_p}


def _warning_line(w: warnings.WarningMessage) -> str:
    return f"{w.category.__name__}: {str(w.message).splitlines()[0]}"


def _since(t0: float) -> float:
    return time.perf_counter() - t0


def _modes_fields(S: SlowModes) -> dict[str, Any]:
    """The slow-mode fields of a :class:`SweepRecord`."""
    injected = S.injected_force
    return {
        "classification": S.classification,
        "n_modes": len(S),
        "n_top": len(S.top),
        "converged": S.converged,
        "window": tuple(int(m) for m in S.windows[0]),
        "transmitted_modes": S.transmitted.real / injected if injected else _NAN,
        "modes": tuple(ModeRecord.of(m, MODE_FIELDS) for m in S),
    }


def _kernel_fields(fp, elliptic: bool, settings: SweepSettings) -> dict[str, Any]:
    K = kernel(
        fp,
        settings.depth,
        z=settings.depths(),
        tol=settings.tol,
        workers=1,
        cutoff=settings.cutoff,
    )
    A = analyse_peaks(
        K.x, K.z, K.sigma_zz, symmetric=transport(fp).mirror.symmetric, elliptic=elliptic
    )
    e = A.exponents
    deepest = [pk.position / K.z[-1] for pk in A.tracks.peaks[-1] if pk.kind == "maximum"]

    def value(v: float | None) -> float:
        return _NAN if v is None else float(v)

    return {
        "kernel_transmitted": float(K.transmitted),
        "kernel_error": float(K.errors.largest()),
        "kernel_converged": bool(K.errors.largest() <= settings.tol),
        "n_peaks": int(e.n_peaks_deepest),
        "peak_x_over_z": tuple(sorted(float(x) for x in deepest)),
        "width_exponent": value(e.width_exponent),
        "width_exponent_error": value(e.width_exponent_error),
        "position_exponent": value(e.position_exponent),
        "position_exponent_error": value(e.position_exponent_error),
        "peaks_converged": bool(e.converged),
    }


def _far_field_fields(fp, S: SlowModes, settings: SweepSettings) -> dict[str, Any]:
    """The far-field fields of a :class:`SweepRecord` from the case's slow modes ``S``.

    :func:`response.far_field` at ``settings.far_field_z``, then
    :func:`response.analyse_peaks` on its ``sigma_zz`` (half widths at half
    maximum where the modes are elliptic, as for the kernel): the maxima at
    :data:`FAR_FIELD_PEAK_Z` and the main track's width exponent over every
    depth. A far field that does not exist (``ValueError``, which
    :class:`response.NoTransmissionError` is) gives ``ff_ok = False`` and its reason.
    """
    try:
        F = far_field(fp, np.asarray(settings.far_field_z), cutoff=settings.cutoff, modes=S)
    except ValueError as exc:
        return {"ff_reason": error_line(exc)}
    A = analyse_peaks(
        F.x,
        F.z,
        F.sigma_zz,
        symmetric=transport(fp).mirror.symmetric,
        elliptic=S.classification == "elliptic",
    )
    e = A.exponents
    at = int(np.argmin(np.abs(F.z - FAR_FIELD_PEAK_Z)))
    maxima = [pk.position / F.z[at] for pk in A.tracks.peaks[at] if pk.kind == "maximum"]
    return {
        "ff_ok": True,
        "ff_transmitted": float(F.transmitted),
        "ff_n_peaks": len(maxima),
        "ff_peak_x_over_z": tuple(sorted(float(x) for x in maxima)),
        "ff_n_peaks_by_depth": tuple(int(n) for n in A.tracks.n_peaks),
        "ff_width_exponent": _NAN if e.width_exponent is None else float(e.width_exponent),
        "ff_width_exponent_error": (
            _NAN if e.width_exponent_error is None else float(e.width_exponent_error)
        ),
        "ff_peaks_converged": bool(e.converged),
    }


def sweep(
    N: int | Sequence[int],
    j: int | Sequence[int] = 0,
    p: float | Sequence[float] | None = None,
    *,
    K: float | Sequence[float] | None = None,
    symmetric: bool | None = None,
    quantities: Sequence[str] = ("modes",),
    tol: float = 1e-4,
    window: str = "converge",
    extend: int = 10,
    rtol: float = 1e-3,
    max_levels: int = MAX_SLOW_LEVELS,
    depth: float = 100.0,
    n_z: int = 12,
    cutoff: float | None = None,
    executor: Executor | None = None,
    store: str | Path | None = None,
    progress: bool = False,
) -> xr.Dataset:
    """Slow modes (and kernels) of every 4N-fold family of the grid ``N x j x p`` or ``N x j x K``.

    Parameters
    ----------
    N : int or sequence of int
        ``N >= 2`` of the ``4N``-fold models.
    j : int or sequence of int
        Families, ``j >= 0`` (0: the isotropic point; else as in
        :func:`fixedpoints.anisotropic`). A ``j > 4N - 1`` is an *invalid*
        case of that ``N``, flagged, not an error.
    p : float or sequence of float, optional
        ``p > 1``: the normal-form members ``q0 = x0 = 1`` at each ``p``
        (default 10 when ``K`` is not given either).
    K : float or sequence of float, keyword-only
        Stress ratios ``K = sigma_xx / sigma_zz > 0`` instead of ``p``: each
        anisotropic case is the member with that ``K``
        (:func:`fixedpoints.matching.stress_ratio_member`, at
        ``p =`` :data:`response.report.catalogue.MATCHED_P`), the members to compare
        across ``N``. The isotropic point has ``K = 1`` only: ``j = 0`` at
        ``K != 1`` (and ``j >= 1`` at ``K = 1``) is an *invalid* case; a ``K``
        that no admissible member of the family reaches (``j = 1``: ``K < 1``,
        down to 0.17 at ``N = 2``) is an *inadmissible* one, with the range
        reached as its reason. Each case records the ``K`` achieved
        (``stress_ratio``), ``x0`` and ``normal_p``.
    symmetric : bool or None, keyword-only
        Passed to :func:`fixedpoints.anisotropic` (``None``: the paper's labels).
    quantities : sequence of {"modes", "kernel", "far_field"}, keyword-only
        ``("modes",)`` (default), with ``"kernel"`` (the kernel at depths
        ``1 .. depth`` and its peaks), ``"far_field"`` (the far field from
        the slow modes at :data:`response.sweeps.records.FAR_FIELD_Z`, depths
        ``10^3, 10^3.25, .., 10^5``: peaks at ``z = 1e4``, width law over the
        depths), or both.
    tol : float, keyword-only
        Window tolerance of the fixed points (``tol=`` of the constructors)
        and the kernel's ``tol`` (:func:`response.kernel`).
    window, extend, rtol, max_levels : keyword-only
        Passed to :func:`response.slow_modes` (``window="given"`` keeps the
        window that ``tol`` picks, compared with one extended by ``extend``
        weak levels).
    depth : float, keyword-only
        Kernel depth ``d > 1`` (units of ``lambda``).
    n_z : int, keyword-only
        Kernel depths, geometric from 1 to ``depth`` (at least 3, for the fits).
    cutoff : float, keyword-only
        The weak-chain cutoff ``f_min > 0`` (units of ``f0``) of every case,
        passed to :func:`response.slow_modes` and :func:`response.kernel`
        (:mod:`fixedpoints.cutoff`): the weak end of each window is set by it
        and the window policy moves the strong end only. A cutoff at or above
        a case's strongest levels (fewer than two kept) is that case's
        ``"error"``. Recorded in the settings (the store's case identity, the
        dataset's ``cutoff`` attribute); default None, no cutoff.
    executor : concurrent.futures.Executor, keyword-only
        Runs :func:`run_case` on each case not in the store. Default: a
        process pool with one process per usable CPU, shut down at the end.
        Each case records the warnings it raised; on threads (a thread pool,
        an in-process Dask cluster) Python's warning capture is shared, so a
        warning may land in a neighbouring case's record.
    store : str or path, keyword-only
        Folder keeping one file per finished case (:mod:`response.sweeps.store`);
        cases found there with the same settings are not recomputed, and a
        corrupted case file is computed again with a
        :class:`response.sweeps.store.StoreWarning` naming it. It is created if
        needed and must accept files (checked before anything is computed); an
        empty path, which would be the current folder, is refused.
    progress : bool, keyword-only
        A tqdm progress bar over the cases (on stderr).

    Returns
    -------
    xarray.Dataset
        Dimensions ``N``, ``j``, and ``p`` or ``K`` (and ``mode``, ``peak``
        for the padded per-mode and per-peak values); see
        :func:`response.sweeps.dataset.records_to_dataset`. The
        attribute ``n_from_store`` counts the cases read from ``store``,
        ``symmetric`` records the argument and ``parameter`` is ``"p"`` or
        ``"K"``.

    Raises
    ------
    ValueError, TypeError
        For invalid arguments (each names the parameter, its range and the
        value given), for ``p`` and ``K`` given together, for a ``store`` that
        is a file or cannot be written to, and, with ``window="converge"``,
        for an ``N`` whose slow modes would exceed
        :data:`response.modes.slow.MAX_SLOW_ORDER` on ``max_levels`` levels (the
        check :func:`response.slow_modes` makes; with ``window="given"`` it
        makes it on each case, whose refusal is then its ``"error"``).

    Examples
    --------
    >>> from concurrent.futures import ThreadPoolExecutor
    >>> from response import sweep
    >>> with ThreadPoolExecutor(1) as ex:
    ...     ds = sweep(2, [2, 9], 10.0, executor=ex)  # j = 2 = N: zeta_j = 0; j = 9 > 4N - 1
    >>> [str(s) for s in ds.status.values.ravel()]
    ['inadmissible', 'invalid']
    """
    Ns = _values(N, "N", lambda v, name: integer(v, name, lo=2))
    js = _values(j, "j", lambda v, name: integer(v, name, lo=0))
    if p is not None and K is not None:
        raise ValueError(
            f"give p (normal-form members) or K (stress-ratio members), not both: got p = {p!r}, "
            f"K = {K!r}"
        )
    parameter = "p" if K is None else "K"
    values = (
        _values(10.0 if p is None else p, "p", lambda v, name: interval(v, name, 1.0, open_lo=True))
        if K is None
        else _values(K, "K", lambda v, name: positive(v, name))
    )
    if symmetric is not None:
        symmetric = boolean(symmetric, "symmetric")
    settings = SweepSettings(
        quantities=_quantities(quantities),
        tol=tolerance(tol),
        window=choice(window, "window", ("converge", "given")),
        extend=integer(extend, "extend", lo=1),
        rtol=tolerance(rtol, "rtol"),
        max_levels=integer(max_levels, "max_levels", lo=2),
        depth=interval(
            depth, "depth", 1.0, open_lo=True, why="the kernel depths run from 1 to depth"
        ),
        n_z=integer(n_z, "n_z", lo=3),
        cutoff=None if cutoff is None else positive(cutoff, "cutoff"),
    )
    if "far_field" in settings.quantities:
        settings = replace(settings, far_field_z=FAR_FIELD_Z)
    if executor is not None:
        instance(executor, "executor", Executor)
    progress = boolean(progress, "progress")
    if settings.window == "converge":
        for n in Ns:  # the check slow_modes makes on each case, before any is computed
            check_slow_order(
                f"the {4 * n}-fold model (N = {n})",
                4 * n,
                settings.max_levels,
                True,
                "choose smaller N or a smaller max_levels (window='given' is checked per case)",
            )
    root = None if store is None else writable_folder(store, "store")
    specs = (
        sweep_cases(Ns, js, values, symmetric)
        if K is None
        else sweep_cases(Ns, js, symmetric=symmetric, K=values)
    )
    paths = [None if root is None else case_path(root, s.key, (s, settings)) for s in specs]
    records: dict[int, SweepRecord] = {}
    for i, (spec, path) in enumerate(zip(specs, paths, strict=True)):
        rec = None if path is None else load_case(path, lambda f, k=spec.key: _stored(f, k))
        if rec is not None:
            records[i] = rec
    todo = [i for i in range(len(specs)) if i not in records]
    _run(specs, paths, todo, settings, executor, records, progress)
    ds = records_to_dataset(
        [records[i] for i in range(len(specs))], Ns, js, values, settings, parameter=parameter
    )
    ds.attrs["n_from_store"] = len(specs) - len(todo)
    ds.attrs["symmetric"] = {None: "paper labels", True: "symmetric", False: "antisymmetric"}[
        symmetric
    ]
    return ds


def _stored(fields: dict[str, Any], key: str) -> SweepRecord:
    """The record of the case ``key`` from its stored fields.

    Raises
    ------
    TypeError, ValueError
        For fields :class:`SweepRecord` does not have (a corrupted file), or the
        record of another case.
    """
    rec = SweepRecord.from_dict(fields)
    if rec.key != key:
        raise ValueError(f"it holds the case {rec.key!r}, not {key!r}")
    return rec


def _run(specs, paths, todo, settings, executor, records, progress) -> None:
    """Run the cases ``todo`` on ``executor``, storing each as it finishes."""
    from tqdm.auto import tqdm

    bar = tqdm(
        total=len(specs),
        initial=len(specs) - len(todo),
        desc="sweep",
        unit="case",
        disable=not progress,
        file=sys.stderr,
    )
    if not todo:
        bar.close()
        return
    own = executor is None
    pool = (
        ProcessPoolExecutor(
            max_workers=pool_size(None, len(todo)),
            initializer=die_with_parent,
            initargs=(os.getpid(),),
        )
        if own
        else executor
    )
    finished = False
    try:
        futures = {pool.submit(run_case, specs[i], settings): i for i in todo}
        for fut in as_completed(futures):
            i = futures[fut]
            rec = fut.result()
            records[i] = rec
            if paths[i] is not None and rec.status != "error":
                save_case(paths[i], rec.to_dict())
            bar.set_postfix_str(f"{rec.key} {rec.classification or rec.status}")
            bar.update()
        finished = True
    finally:
        bar.close()
        if own:
            pool.shutdown(wait=finished, cancel_futures=not finished)


def _values(value, name: str, check) -> tuple:
    listed = isinstance(value, Sequence | np.ndarray) and not isinstance(value, str | bytes)
    vals = list(value) if listed else [value]
    if not vals:
        raise ValueError(f"{name} must hold at least one value, got {value!r}")
    out = tuple(check(v, name) for v in vals)
    if len(set(out)) != len(out):
        raise ValueError(f"{name} must not repeat a value, got {list(out)}")
    return out


def _quantities(value) -> tuple[str, ...]:
    """``value`` in the order of :data:`QUANTITIES`, if it holds ``"modes"`` and any others."""
    if not isinstance(value, str | Sequence):
        raise TypeError(
            f"quantities must be a sequence of {QUANTITIES}, got {type(value).__name__} {value!r}"
        )
    vals = (value,) if isinstance(value, str) else tuple(value)
    if set(vals) <= set(QUANTITIES):
        vals = tuple(q for q in QUANTITIES if q in vals)
    allowed = tuple(
        (QUANTITIES[0], *extra)
        for n in range(len(QUANTITIES))
        for extra in itertools.combinations(QUANTITIES[1:], n)
    )
    return choice(vals, "quantities", allowed)
