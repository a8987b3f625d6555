"""The report's summary: typed family rows, summary.json, summary.csv, kernels as ``.npz``.

A :class:`FamilyRow` is one family's entry of ``summary.json``; its nested
parts are the dataclasses below and those of :mod:`response.peaks.records`
(:class:`~response.peaks.records.PeakExponents`). :meth:`FamilyRow.to_dict` gives
the JSON object (:func:`response.util.values.clean`): fields in declaration order,
numpy values as Python ones, NaN/inf as null, and the optional keys (those
declared with :func:`response.util.values.optional`) only once they are set.

summary.json (schema ``dfcn-response-summary/2``) holds, at the top level:

- ``schema``; ``status``, one of :data:`RUN_STATUSES`: ``"running"`` while
  the report runs (the file is rewritten, atomically, before and after every
  family, so that even a killed run leaves a valid summary of what finished),
  then ``"complete"``, ``"interrupted"`` (SIGINT or SIGTERM) or ``"failed"``
  (an error outside a family's own stages, e.g. writing the output);
  ``reason`` (null for ``running`` and ``complete``); ``finished``, the number
  of families that finished, of ``planned``;
- ``created``, ``command``, ``elapsed_s``, ``settings``, ``tolerance``;
- ``families``: one row per planned family, in order. A finished family's
  row has a status of :data:`STATUSES`; the others have one of
  :data:`UNFINISHED_STATUSES` with a reason: ``"running"`` (being computed
  when the file was written: its folder may be half-written), ``"interrupted"``
  or ``"failed"`` (being computed when the run stopped: its folder is
  removed), ``"not-run"`` (not started).

Schema ``/1`` (before the run status) had no ``status``, ``reason``,
``finished`` and ``planned`` and listed only finished families.
"""

from __future__ import annotations

import csv
import json
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from fixedpoints.fixedpoint import FixedPoint
from fixedpoints.neutral import NeutralManifold
from response.kernels.result import Kernel
from response.modes import ModeRecord, SlowModes
from response.modes.closedforms import sixfold_diffusion, sixfold_speed, sixfold_transmitted
from response.peaks.records import PeakExponents
from response.util.atomic import write_atomically
from response.util.values import clean, finite, optional

from .catalogue import FamilySpec
from .settings import Settings

__all__ = [
    "SCHEMA",
    "SCHEMA_PREFIX",
    "REQUIRED_ROW_FIELDS",
    "REQUIRED_MODE_FIELDS",
    "STATUSES",
    "UNFINISHED_STATUSES",
    "RUN_STATUSES",
    "FIGURES",
    "Params",
    "NeutralWindow",
    "NeutralSummary",
    "SlowModesSummary",
    "Transmitted",
    "NoTransmission",
    "Truncation",
    "KernelSummary",
    "Convergence",
    "Benchmark",
    "FamilyRow",
    "summary_dict",
    "write_summary",
    "csv_rows",
    "validate_summary",
    "save_kernel_npz",
]

SCHEMA = "dfcn-response-summary/2"

#: The prefix every version of the schema shares (how a report folder is recognised).
SCHEMA_PREFIX = "dfcn-response-summary/"

#: The fields of a family row that name it and its outcome; summary.csv copies them as
#: its first columns.
_ROW_NAMES = ("key", "label", "model", "family", "status", "reason")

#: Fields every family row of summary.json carries (values may be null where not computed).
REQUIRED_ROW_FIELDS = (
    *_ROW_NAMES,
    "params",
    "issues",
    "remarks",
    "neutral",
    "slow_modes",
    "transmitted",
    "exponents",
    "truncation",
    "kernel",
    "errors",
    "convergence",
    "benchmark",
    "files",
    "warnings",
    "elapsed_s",
)

#: Fields of every slow-mode entry.
REQUIRED_MODE_FIELDS = ("c", "D", "b", "kind", "side", "power", "converged")

#: Row status values of a family that finished.
STATUSES = ("ok", "skipped", "no-transmission", "error")

#: Row status values of a family that did not finish (always with a reason).
UNFINISHED_STATUSES = ("running", "interrupted", "failed", "not-run")

#: Top-level status values of summary.json: the run's state when the file was written.
RUN_STATUSES = ("running", "complete", "interrupted", "failed")

#: The figures of a family (``files`` of an ``ok`` row).
FIGURES = ("heatmap", "profiles", "collapse", "peaks")


# ------------------------------------------------------------------- rows


@dataclass
class Params:
    """A family's parameters: the spec's, overlaid by the fixed point's own ``params``.

    Attributes
    ----------
    model : int
        6 or ``4N``.
    N, j : int or None
        ``N`` and ``j`` of a ``4N``-fold family (``j = 0``: isotropic).
    a, p : float or None
        6-fold ``P_down``; 4N-fold ``p``.
    symmetric : bool or None
        As given to the spec.
    fixed_point : dict
        :attr:`FixedPoint.params` (cleaned), written over the keys above.
    """

    model: int
    N: int | None
    j: int | None
    a: float | None
    p: float | None
    symmetric: bool | None
    fixed_point: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def of(cls, spec: FamilySpec) -> Params:
        """The spec's parameters (``fixed_point`` still empty)."""
        j = (spec.j or 0) if spec.model != 6 else None
        return cls(spec.model, spec.N, j, spec.a, spec.p, spec.symmetric)

    def to_json(self) -> dict[str, Any]:
        """One flat object: the spec's keys first, updated by the fixed point's."""
        out = {
            "model": self.model,
            "N": self.N,
            "j": self.j,
            "a": self.a,
            "p": self.p,
            "symmetric": self.symmetric,
        }
        out.update(self.fixed_point)
        return out


@dataclass(frozen=True)
class NeutralWindow:
    """Neutral counts on the extended window."""

    window: tuple[int, int]
    null_dim: int
    zero_modes: int


@dataclass(frozen=True)
class NeutralSummary:
    """The neutral manifold (:func:`fixedpoints.neutral.neutral_manifold`) and its window check.

    ``converged``: the extended window gives the same ``null_dim`` and
    ``zero_modes`` (True when there is none).
    """

    null_dim: int
    zero_modes: int
    ker_A0: int
    kernel_dims: tuple[int, ...]
    diagonalisable: bool
    rank_tol: float
    margin: tuple[float, float]
    extended_window: NeutralWindow | None
    converged: bool

    @classmethod
    def of(
        cls, nm: NeutralManifold, ext: FixedPoint | None, ne: NeutralManifold | None
    ) -> NeutralSummary:
        """Summary of ``nm``, checked against ``ne`` computed on ``ext`` (both or neither)."""
        window = None
        if ext is not None:
            window = NeutralWindow((int(ext.m[0]), int(ext.m[-1])), ne.null_dim, ne.zero_modes)
        return cls(
            null_dim=nm.null_dim,
            zero_modes=nm.zero_modes,
            ker_A0=nm.ker_A0,
            kernel_dims=tuple(nm.kernel_dims),
            diagonalisable=nm.diagonalisable,
            rank_tol=nm.rank_tol,
            margin=tuple(nm.margin),
            extended_window=window,
            converged=window is None
            or (ne.null_dim, ne.zero_modes) == (nm.null_dim, nm.zero_modes),
        )


@dataclass(frozen=True)
class SlowModesSummary:
    """The slow modes (:func:`response.modes.slow.slow_modes`) of a family.

    ``transmitted_fraction`` is the spectrum's transmitted over injected
    vertical force (None when nothing is injected); ``load`` the load the
    modes were computed for; ``modes`` every slow mode as a
    :class:`response.modes.records.ModeRecord` with all its fields.
    """

    classification: str
    directions: tuple[float, ...]
    zero_modes: tuple[int, ...]
    semisimple: tuple[bool, ...]
    windows: tuple[tuple[int, int], ...]
    converged: bool
    transmitted_fraction: float | None
    rtol: float
    load: str
    modes: tuple[ModeRecord, ...]

    @property
    def direction_converged(self) -> tuple[bool, ...]:
        """Whether each of ``directions`` converged in the window (its mode's ``converged``).

        ``directions`` are the top-controlled hyperbolic modes' ``c``, sorted;
        these flags are in the same order (for the collapse figure).
        """
        top = sorted(
            (m.c, m.converged) for m in self.modes if m.side == "top" and m.kind == "hyperbolic"
        )
        return tuple(ok for _, ok in top)

    @classmethod
    def of(cls, S: SlowModes, rtol: float, load: str) -> SlowModesSummary:
        """The summary of ``S`` (computed with ``rtol`` and ``load``)."""
        injected = S.injected_force
        return cls(
            classification=S.classification,
            directions=tuple(S.directions),
            zero_modes=tuple(S.zero_modes),
            semisimple=tuple(S.semisimple),
            windows=tuple(tuple(w) for w in S.windows),
            converged=S.converged,
            transmitted_fraction=(S.transmitted.real / injected) if injected else None,
            rtol=rtol,
            load=load,
            modes=tuple(ModeRecord.of(m) for m in S),
        )


@dataclass
class Transmitted:
    """Transmitted fraction of the kernel, its error, and the spectrum's value."""

    value: float
    slow_modes: float | None
    error: float
    converged: bool | None = None


@dataclass
class NoTransmission:
    """The load transmits no vertical force (no normalised kernel exists)."""

    value: float = 0.0
    converged: bool | None = True
    note: str = "the load transmits no vertical force"


@dataclass
class Truncation:
    """The window of strength levels and its checks.

    ``window`` is the fixed point's (``tol=``), ``extended_window`` the one
    the neutral counts are checked on (multi-level fixed points only),
    ``kernel_window`` the one the kernel was solved on once it was computed:
    ``window``, or ``window`` with its strong end moved by the kernel's window
    check (:func:`response.kernel`, ``window="tol"``;
    :func:`response.kernels.convergence.window_changes`). The changes the
    check measured at both ends are the row's ``errors.kernel_window`` (weak)
    and ``errors.kernel_window_strong`` (strong).
    """

    tol: float
    window: tuple[int, int]
    n_levels: int
    closure: str = "conservative"
    rule: str = "fixed-point window from tol= (fixedpoints.window.choose_window)"
    extend_checks: int = 0
    extended_window: tuple[int, int] | None = optional()
    kernel_window: tuple[int, int] | None = optional()


@dataclass(frozen=True)
class KernelSummary:
    """The kernel's grid: depths, load, its settings and solver statistics."""

    depth: float
    n_z: int
    z_range: tuple[float, float]
    load: str
    load_level: int | None
    w0: float
    settings: dict[str, Any]
    solver_stats: dict[str, Any]

    @classmethod
    def of(cls, K: Kernel) -> KernelSummary:
        """The summary of ``K``."""
        return cls(
            depth=K.depth,
            n_z=int(K.z.size),
            z_range=(float(K.z.min()), float(K.z.max())),
            load=K.load.kind,
            load_level=K.load.level,
            w0=K.load.w0,
            settings=clean(K.settings.to_dict()),
            solver_stats=clean(dict(getattr(K.spectrum, "stats", {}) or {})),
        )


@dataclass
class Convergence:
    """Converged flags of the stages that ran (None: not computed, left out of the JSON)."""

    neutral: bool | None = optional()
    slow_modes: bool | None = optional()
    kernel: bool | None = optional()
    transmitted: bool | None = optional()
    exponents: bool | None = optional()


@dataclass
class Benchmark:
    """The 6-fold closed form (:mod:`response.modes.closedforms`) and the measured deviations.

    ``c``, ``D``, ``transmitted`` are None at ``a = 1`` (``D`` diverges).
    """

    c: float | None
    D: float | None
    transmitted: float | None
    note: str
    c_error: float | None = optional()
    D_rel_error: float | None = optional()
    transmitted_error: float | None = optional()

    @classmethod
    def sixfold(cls, a: float) -> Benchmark:
        """The closed form of the 6-fold point ``P_down = a``."""
        a = float(a)
        if a == 1.0:
            return cls(
                None, None, None, "a = 1: D diverges, roots lambda = +-|k| (elliptic, b = 1)"
            )
        return cls(
            c=sixfold_speed(),
            D=sixfold_diffusion(a),
            transmitted=sixfold_transmitted(a),
            note="c = 1/sqrt3, D(a) = 4 a^2 / (sqrt3 (a^4 - 1)), transmitted 1 - a^-2 (thick slab)"
            + ("" if a > 1 else "; a < 1: slow pair controlled from the bottom, D < 0"),
        )


@dataclass
class FamilyRow:
    """One family's row of summary.json (None where a stage did not run or failed).

    ``status`` is one of :data:`STATUSES`, with ``reason`` unless ``"ok"``;
    ``errors`` holds the kernel's error estimates (``kernel_*``:
    :meth:`response.KernelErrors.to_dict`, the window check's at both ends,
    ``kernel_window`` and ``kernel_window_strong``, among them) and the
    window check's change of the transmitted fraction (``transmitted_window``);
    ``stage_errors`` the failures by stage.
    """

    key: str
    label: str
    model: str
    family: str | None
    status: str
    reason: str | None
    params: Params
    issues: list[str] = field(default_factory=list)
    remarks: list[str] = field(default_factory=list)
    neutral: NeutralSummary | None = None
    slow_modes: SlowModesSummary | None = None
    transmitted: Transmitted | NoTransmission | None = None
    exponents: PeakExponents | None = None
    truncation: Truncation | None = None
    kernel: KernelSummary | None = None
    errors: dict[str, float] = field(default_factory=dict)
    convergence: Convergence = field(default_factory=Convergence)
    benchmark: Benchmark | None = None
    files: dict[str, str] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)
    elapsed_s: float = 0.0
    timings_s: dict[str, float] = field(default_factory=dict)
    stage_errors: dict[str, str] = field(default_factory=dict)

    @classmethod
    def empty(cls, spec: FamilySpec) -> FamilyRow:
        """The row of ``spec`` before anything is computed."""
        return cls(spec.key, spec.key, f"{spec.model}-fold", None, "ok", None, Params.of(spec))

    @classmethod
    def unfinished(cls, spec: FamilySpec, status: str, reason: str) -> FamilyRow:
        """The row of a family that did not finish (``status`` of :data:`UNFINISHED_STATUSES`)."""
        if status not in UNFINISHED_STATUSES:
            raise ValueError(f"status must be one of {UNFINISHED_STATUSES}, got {status!r}")
        row = cls.empty(spec)
        row.status, row.reason = status, reason
        return row

    @property
    def kernel_error(self) -> float | None:
        """The largest of the kernel's error estimates in ``errors`` (residuals apart; None: none).

        The kernel's own (``kernel_*``: force balance, periodic images, k tail)
        and the window check's at both ends (``kernel_window``,
        ``kernel_window_strong``); the ODE and boundary
        residuals are left out (they measure the solver, not ``sigma_zz``). The
        table's ``max err`` and the figures' titles show it.
        """
        errs = [
            v
            for k, v in self.errors.items()
            if k.startswith("kernel_") and "residual" not in k and finite(v) is not None
        ]
        return max(errs) if errs else None

    @property
    def finished(self) -> bool:
        """Whether the family's computation finished (its status is one of :data:`STATUSES`)."""
        return self.status in STATUSES

    def to_dict(self) -> dict[str, Any]:
        """The summary.json object of the row."""
        return clean(self)


# ----------------------------------------------------------------- output


def summary_dict(
    rows: Sequence[FamilyRow | dict[str, Any]],
    settings: Settings,
    elapsed: float,
    command: str = "",
    *,
    status: str = "complete",
    reason: str | None = None,
) -> dict[str, Any]:
    """The summary.json object (``status``: the run's, one of :data:`RUN_STATUSES`).

    ``rows`` are :class:`FamilyRow` objects or their :meth:`FamilyRow.to_dict`
    objects (a run that rewrites the summary after every family converts each
    row once).
    """
    if status not in RUN_STATUSES:
        raise ValueError(f"status must be one of {RUN_STATUSES}, got {status!r}")
    families = [r if isinstance(r, dict) else r.to_dict() for r in rows]
    obj = clean(
        {
            "schema": SCHEMA,
            "status": status,
            "reason": reason,
            "finished": sum(r["status"] in STATUSES for r in families),
            "planned": len(families),
            "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
            "command": command,
            "elapsed_s": elapsed,
            "settings": settings.to_dict(),
            "tolerance": {
                "sigma_zz": settings.tol,
                "meaning": (
                    "relative: fixed-point window tol=, footprint aliasing bound on dx, "
                    "periodic-images bound, convergence flags"
                ),
                "slow_modes_rtol": settings.slow_rtol,
            },
        }
    )
    obj["families"] = families
    return obj


def csv_rows(rows: Sequence[dict[str, Any]]) -> tuple[list[str], list[dict[str, Any]]]:
    """Header and rows of summary.csv from the JSON rows (one line per family, flattened)."""
    n_modes = max((len((r["slow_modes"] or {}).get("modes") or []) for r in rows), default=0)
    head = [
        *_ROW_NAMES,
        "a",
        "N",
        "j",
        "p",
        "symmetric",
        "window_lo",
        "window_hi",
        "tol",
        "null_dim",
        "zero_modes",
        "neutral_converged",
        "classification",
        "directions",
        "n_slow_modes",
        "slow_modes_converged",
    ]
    for i in range(n_modes):
        head += [f"mode{i}_{f}" for f in ("c", "D", "b", "kind", "side", "converged")]
    head += [
        "transmitted",
        "transmitted_error",
        "transmitted_converged",
        "transmitted_slow_modes",
        "position_exponent",
        "position_exponent_error",
        "width_exponent",
        "width_exponent_error",
        "drift_c",
        "D_from_variance",
        "crossover_depth",
        "n_peaks_deepest",
        "exponents_converged",
        "width_power_law",
        "position_power_law",
        "err_force_balance",
        "err_periodic_images",
        "err_window",
        "err_window_strong",
        "kernel_window_lo",
        "kernel_window_hi",
        "err_residual_bc",
        "err_residual_ode",
        "kernel_converged",
        "period",
        "n_x",
        "dx",
        "n_k",
        "benchmark_c",
        "benchmark_D",
        "benchmark_transmitted",
        "elapsed_s",
    ]
    out = []
    for r in rows:
        prm, nm = r["params"], r["neutral"] or {}
        sm = r["slow_modes"] or {}
        t, ex = r["transmitted"] or {}, r["exponents"] or {}
        ks = (r["kernel"] or {}).get("settings", {})
        e, b = r["errors"], r["benchmark"] or {}
        win = (r["truncation"] or {}).get("window") or [None, None]
        kwin = (r["truncation"] or {}).get("kernel_window") or [None, None]
        d = {
            **{name: r[name] for name in _ROW_NAMES},
            "a": prm.get("a"),
            "N": prm.get("N"),
            "j": prm.get("j"),
            "p": prm.get("p"),
            "symmetric": prm.get("symmetric"),
            "window_lo": win[0],
            "window_hi": win[1],
            "tol": (r["truncation"] or {}).get("tol"),
            "null_dim": nm.get("null_dim"),
            "zero_modes": nm.get("zero_modes"),
            "neutral_converged": nm.get("converged"),
            "classification": sm.get("classification"),
            "directions": " ".join(f"{c:.6g}" for c in sm.get("directions") or []),
            "n_slow_modes": len(sm.get("modes") or []) if sm else None,
            "slow_modes_converged": sm.get("converged"),
        }
        for i, m in enumerate(sm.get("modes") or []):
            for f in ("c", "D", "b", "kind", "side", "converged"):
                d[f"mode{i}_{f}"] = m[f]
        d.update(
            {
                "transmitted": t.get("value"),
                "transmitted_error": t.get("error"),
                "transmitted_converged": t.get("converged"),
                "transmitted_slow_modes": t.get("slow_modes"),
                "position_exponent": ex.get("position_exponent"),
                "position_exponent_error": ex.get("position_exponent_error"),
                "width_exponent": ex.get("width_exponent"),
                "width_exponent_error": ex.get("width_exponent_error"),
                "drift_c": ex.get("drift_c"),
                "D_from_variance": ex.get("D_from_variance"),
                "crossover_depth": ex.get("crossover_depth"),
                "n_peaks_deepest": ex.get("n_peaks_deepest"),
                "exponents_converged": ex.get("converged"),
                "width_power_law": ex.get("width_power_law"),
                "position_power_law": ex.get("position_power_law"),
                "err_force_balance": e.get("kernel_force_balance"),
                "err_periodic_images": e.get("kernel_periodic_images"),
                "err_window": e.get("kernel_window"),
                "err_window_strong": e.get("kernel_window_strong"),
                "kernel_window_lo": kwin[0],
                "kernel_window_hi": kwin[1],
                "err_residual_bc": e.get("kernel_residual_bc"),
                "err_residual_ode": e.get("kernel_residual_ode"),
                "kernel_converged": r["convergence"].get("kernel"),
                "period": ks.get("period"),
                "n_x": ks.get("n_x"),
                "dx": ks.get("dx"),
                "n_k": ks.get("n_k_solved"),
                "benchmark_c": b.get("c"),
                "benchmark_D": b.get("D"),
                "benchmark_transmitted": b.get("transmitted"),
                "elapsed_s": r["elapsed_s"],
            }
        )
        out.append({k: ("" if v is None else v) for k, v in d.items()})
    return head, out


def write_summary(
    out_dir: str | Path, *summary: Any, indent: int | None = 1, **run: Any
) -> dict[str, Path]:
    """Write ``summary.json`` and ``summary.csv`` into ``out_dir``; return their paths.

    The JSON is ``summary_dict(*summary, **run)`` (:func:`summary_dict`: the
    rows, settings, elapsed time and command, and the run's ``status`` and
    ``reason``), the CSV its rows (:func:`csv_rows`). Each file is written to
    a temporary file in ``out_dir`` first, flushed to disk and moved into
    place (:func:`response.util.atomic.write_atomically`), so a reader (or a
    run killed while writing) sees either the previous version or the new
    one, never half of one. ``indent=None`` writes the JSON on one line,
    about ten times faster (the intermediate summaries of a run; the final
    one is indented).

    Raises
    ------
    OSError
        If a file cannot be written (the previous version stays in place).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    obj = summary_dict(*summary, **run)
    js = out / "summary.json"
    text = json.dumps(obj, indent=indent, allow_nan=False) + "\n"
    write_atomically(js, lambda fh: fh.write(text))
    head, data = csv_rows(obj["families"])
    cs = out / "summary.csv"

    def write_csv(fh) -> None:
        w = csv.DictWriter(fh, fieldnames=head, extrasaction="ignore")
        w.writeheader()
        w.writerows(data)

    write_atomically(cs, write_csv, newline="")
    return {"json": js, "csv": cs}


def validate_summary(obj: dict[str, Any]) -> list[str]:
    """Problems with a summary.json object (empty when it holds every required field)."""
    problems = []
    top = ("schema", "status", "reason", "finished", "planned", "settings", "tolerance")
    for k in (*top, "elapsed_s", "families"):
        if k not in obj:
            problems.append(f"missing top-level field {k!r}")
    if obj.get("schema") != SCHEMA:
        problems.append(f"schema is {obj.get('schema')!r}, expected {SCHEMA!r}")
    run = obj.get("status")
    if run not in RUN_STATUSES:
        problems.append(f"run status {run!r} not in {RUN_STATUSES}")
    if run in ("interrupted", "failed") and not obj.get("reason"):
        problems.append(f"run status {run} without a reason")
    rows = obj.get("families", [])
    n_finished = sum(r.get("status") in STATUSES for r in rows)
    if obj.get("finished") != n_finished or obj.get("planned") != len(rows):
        problems.append(
            f"finished/planned = {obj.get('finished')}/{obj.get('planned')}, but the rows say "
            f"{n_finished}/{len(rows)}"
        )
    if run == "complete" and n_finished != len(rows):
        problems.append("run status complete, but not every family finished")
    for r in rows:
        key = r.get("key", "?")
        for f in REQUIRED_ROW_FIELDS:
            if f not in r:
                problems.append(f"{key}: missing field {f!r}")
        if r.get("status") not in (*STATUSES, *UNFINISHED_STATUSES):
            problems.append(
                f"{key}: status {r.get('status')!r} not in {STATUSES + UNFINISHED_STATUSES}"
            )
        if r.get("status") not in ("ok", None) and not r.get("reason"):
            problems.append(f"{key}: status {r.get('status')} without a reason")
        if r.get("status") == "ok":
            for f in ("neutral", "slow_modes", "transmitted", "exponents", "truncation", "kernel"):
                if r.get(f) is None:
                    problems.append(f"{key}: status ok but {f!r} is null")
            if "null_dim" not in (r.get("neutral") or {}):
                problems.append(f"{key}: neutral.null_dim missing")
            for i, m in enumerate((r.get("slow_modes") or {}).get("modes", [])):
                for f in REQUIRED_MODE_FIELDS:
                    if f not in m:
                        problems.append(f"{key}: slow mode {i} lacks {f!r}")
            for f in ("width_exponent", "position_exponent"):
                if f not in (r.get("exponents") or {}):
                    problems.append(f"{key}: exponents.{f} missing")
            for f in ("kernel_force_balance", "kernel_periodic_images"):
                if f not in r.get("errors", {}):
                    problems.append(f"{key}: errors.{f} missing")
            if set(r.get("files", {})) != set(FIGURES):
                problems.append(f"{key}: files {sorted(r.get('files', {}))} != {sorted(FIGURES)}")
    return problems


def save_kernel_npz(K: Kernel, path: str | Path) -> Path:
    """Write a kernel to ``.npz``: x, z, k, the three stresses, transmitted and metadata (JSON).

    ``.npz`` is appended to a ``path`` without it (as :func:`numpy.savez` does).
    The file is replaced atomically (:func:`response.util.atomic.write_atomically`):
    a write that fails (a full disk) leaves the previous file, or none, and
    raises the :class:`OSError`.
    """
    path = Path(path)
    if path.suffix != ".npz":
        path = path.with_name(path.name + ".npz")
    path.parent.mkdir(parents=True, exist_ok=True)
    meta = {
        "label": K.fixed_point.label,
        "params": clean(K.fixed_point.params),
        "window": [int(K.fixed_point.m[0]), int(K.fixed_point.m[-1])],
        "depth": K.depth,
        "load": {
            "kind": K.load.kind,
            "w0": K.load.w0,
            "level": K.load.level,
            "angle": K.load.angle,
        },
        "settings": clean(K.settings.to_dict()),
        "errors": clean(K.errors.to_dict()),
        "units": "lengths in lambda; sigma per unit transmitted vertical force",
    }
    arrays = dict(
        x=K.x,
        z=K.z,
        k=K.k,
        sigma_zz=K.sigma_zz,
        sigma_xz=K.sigma_xz,
        sigma_xx=K.sigma_xx,
        transmitted=np.float64(K.transmitted),
        period=np.float64(K.period),
        metadata=np.array(json.dumps(meta)),
    )
    return write_atomically(path, lambda fh: np.savez_compressed(fh, **arrays), binary=True)
