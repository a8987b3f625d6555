"""Report assembly: run fixed-point families, summarise them, write summary.json / summary.csv.

A *family* is one fixed point (a 6-fold member, the 4N-fold isotropic point
or an anisotropic ``j``-member) at the report's parameters. For each family
:func:`run_family` computes, stage by stage, and records every failure in the
family's row instead of raising:

1. the fixed point on the window that ``Settings.tol`` picks (``tol=`` of the
   :mod:`fixedpoints` constructors); an inadmissible member is *skipped* with
   its ``issues`` as the reason;
2. its neutral manifold (``dim ker J``, zero modes of ``M(0)``), recomputed on
   a window extended at the weak end to check the counts;
3. every slow mode (:func:`response.spectrum.slow_modes`: ``c``, ``D`` or ``b``,
   kind, side, convergence between windows);
4. the kernel ``sigma_zz(x, z)`` (:func:`response.kernel`) on a grid fixed by
   the tolerance (below), with its error estimates, plus a truncation check:
   ``sigma_hat_zz(k, z)`` on a sample of ``k`` recomputed on the extended
   window;
5. peak tracks and power-law fits of peak positions and widths against depth
   (:mod:`response.peaks`);
6. optionally, the figures (:mod:`response.plot`).

Grids from the tolerance ``tol`` (relative, on ``sigma_zz``). By default
(``grids="per-depth"``) every depth gets its own wavenumber grid, refined
until its k-truncation and periodic-images estimates are below ``tol``
(``kernel(..., tol=tol)``, :mod:`response.grids`), with the x-spacing at
most ``dx_max``. With ``grids="uniform"`` one grid serves all depths: the
footprint ``phi_hat(k) = exp(-k^2 w0^2 / 2)`` falls below ``tol`` at
``k_tol = sqrt(2 ln(1/tol)) / w0``, so ``dx = min(pi / k_tol, dx_max)`` keeps
the aliasing error below ``tol``; the period is the power of two times ``dx``
at least ``period_factor * max(1, |c|) * max(z)``, ``c`` the fastest converged
top-controlled hyperbolic direction within the steepest downward chain. It is
doubled (at most ``max_doublings`` times, default 0, never for elliptic
kernels) while the periodic-images estimate exceeds ``tol``. The per-depth
grids converge where the uniform one does not (the 8-fold isotropic kernel
carries a third of its force beyond 375 lambda at every depth from z = 5 on,
and needs a period of 8192 lambda) and solve fewer wavenumbers in all.

Nothing here prints; :mod:`response.cli` does.
"""

from __future__ import annotations

import csv
import json
import math
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

import fixedpoints as fx
from fixedpoints.fixedpoint import FixedPoint

__all__ = [
    "FamilySpec",
    "FamilyResult",
    "Settings",
    "SCHEMA",
    "REQUIRED_ROW_FIELDS",
    "default_families",
    "default_settings",
    "quick_settings",
    "run_family",
    "sixfold_benchmark",
    "summary_dict",
    "write_summary",
    "summary_table",
    "modes_table",
    "validate_summary",
    "save_kernel_npz",
]

SCHEMA = "dfcn-response-summary/1"

#: Fields every family row of summary.json carries (values may be null where not computed).
REQUIRED_ROW_FIELDS = (
    "key",
    "label",
    "model",
    "family",
    "status",
    "reason",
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

#: Row status values.
STATUSES = ("ok", "skipped", "no-transmission", "error")

FIGURES = ("heatmap", "profiles", "collapse", "peaks")

_SQRT3 = math.sqrt(3.0)


# ------------------------------------------------------------------ specs


@dataclass(frozen=True)
class FamilySpec:
    """Which fixed point a family is.

    Attributes
    ----------
    model : int
        Number of directions: 6 (the 6-fold star) or ``4N``.
    j : int or None
        ``None`` (or 0) for the isotropic point; else the anisotropic family ``j``.
    a : float or None
        6-fold ``P_down`` (6-fold only).
    p : float or None
        4N-fold ``p > 1`` (4N-fold only).
    symmetric : bool or None
        Passed to :func:`fixedpoints.anisotropic` (``None``: the paper's labels).
    key : str
        Short name, also the family's folder in the report.
    """

    model: int
    j: int | None = None
    a: float | None = None
    p: float | None = None
    symmetric: bool | None = None
    key: str = ""

    def __post_init__(self) -> None:
        if not self.key:
            object.__setattr__(self, "key", self._default_key())

    def _default_key(self) -> str:
        if self.model == 6:
            return f"6f-a{self.a:g}"
        base = f"{self.model}f-" + ("iso" if not self.j else f"j{self.j}")
        if self.j and self.symmetric is False and self.j < self.model // 2:
            base += "-anti"
        return base

    @property
    def N(self) -> int | None:
        """``N`` of a ``4N``-fold model (``None`` for 6-fold)."""
        return None if self.model == 6 else self.model // 4

    def build(self, tol: float) -> FixedPoint:
        """The fixed point, on the window of levels that ``tol`` picks.

        Raises
        ------
        ValueError, TypeError
            For invalid parameters (from the :mod:`fixedpoints` constructors).
        """
        if self.model == 6:
            return fx.sixfold(self.a)
        if self.model % 4 or self.model < 8:
            raise ValueError(f"model must be 6 or 4N with N >= 2, got {self.model}")
        if not self.j:
            return fx.isotropic(self.N, self.p, tol=tol)
        return fx.anisotropic(self.N, self.j, self.p, self.symmetric, tol=tol)


def default_families(p: float = 10.0) -> list[FamilySpec]:
    """The default report: 6-fold a = 1, 1.5, 2, 3; every 8-fold family; 12-fold j = 1.

    8-fold: isotropic, symmetric ``j = 1, 2, 3`` and antisymmetric ``j = 4 .. 7``
    (``j = 2, 4, 6`` are inadmissible at any ``p`` and are listed as skipped).
    """
    specs = [FamilySpec(6, a=a) for a in (1.0, 1.5, 2.0, 3.0)]
    specs.append(FamilySpec(8, p=p))
    specs += [FamilySpec(8, j=j, p=p) for j in range(1, 8)]
    specs.append(FamilySpec(12, j=1, p=p))
    return specs


# --------------------------------------------------------------- settings


@dataclass(frozen=True)
class Settings:
    """Numerical and physical settings of a report (lengths in units of ``lambda``).

    Attributes
    ----------
    p : float
        Default ``p`` of the 4N-fold families.
    tol : float
        Target relative accuracy of ``sigma_zz``: the fixed-point window
        (``tol=`` of the constructors), the aliasing bound that fixes ``dx``,
        the periodic-images bound and the convergence flags.
    depth : float
        Slab thickness ``d``.
    depths : tuple of float
        Depths of the profile and collapse plots (each ``<= depth``).
    n_z : int
        Depths of the uniform part of the heat-map grid (``d/n_z .. d``).
    n_fit : int
        Geometrically spaced depths added for the log-log peak fits.
    z_min : float
        Shallowest depth reported.
    load : str
        ``"needle"``, ``"tilted"`` or ``"proportional"``.
    w0 : float
        Gaussian footprint width (standard deviation).
    angle : float
        Tilt of a tilted load (radians).
    level : int or None
        Strength level ``m`` of a needle/tilted load (default: most stress).
    dx_max : float
        Largest x-spacing (so shallow profiles are drawn smoothly).
    workers : int or None
        Threads for the wavenumber solves and FFTs (None: one per usable
        CPU, at most 8; see :func:`response.kernel`).
    grids : {"per-depth", "uniform"}
        One adaptively refined wavenumber grid per depth (default), or one
        grid for all depths (see the module notes).
    period_factor : float
        Uniform grids: period at least ``period_factor * max(1, |c|) * depth``.
    max_doublings : int
        Uniform grids: period doublings allowed while the images estimate
        exceeds ``tol``.
    extend : int
        Weak levels added for every convergence-in-the-window check
        (slow modes, neutral counts, kernel truncation).
    slow_rtol : float
        Agreement between windows required of slow modes (``c`` absolute,
        ``D``/``b`` relative).
    fit_from : float
        Peak fits use depths ``z >= fit_from * depth``.
    rel_prominence : float
        Smallest peak prominence, relative to the profile maximum.
    quick : bool
        Reduced sizes (for tests).
    dpi : int
        Resolution of the figures.
    """

    p: float = 10.0
    tol: float = 1e-4
    depth: float = 100.0
    depths: tuple[float, ...] = (5.0, 10.0, 20.0, 50.0, 100.0)
    n_z: int = 30
    n_fit: int = 12
    z_min: float = 1.0
    load: str = "needle"
    w0: float = 1.0
    angle: float = 0.0
    level: int | None = None
    dx_max: float = 0.75
    grids: str = "per-depth"
    workers: int | None = None
    period_factor: float = 4.0
    max_doublings: int = 0
    extend: int = 10
    slow_rtol: float = 1e-3
    fit_from: float = 0.1
    rel_prominence: float = 1e-2
    quick: bool = False
    dpi: int = 110

    def z_grid(self) -> np.ndarray:
        """Reporting depths: uniform ``d/n_z .. d``, geometric ``z_min .. d``, and ``depths``."""
        d = float(self.depth)
        lo = min(self.z_min, d)
        z = np.concatenate(
            [
                np.linspace(d / self.n_z, d, self.n_z),
                np.geomspace(lo, d, self.n_fit),
                np.asarray(self.depths, dtype=float),
            ]
        )
        z = np.unique(np.round(z, 9))
        return z[(z > 0) & (z <= d)]

    def dx(self) -> float:
        """x-spacing: the aliasing bound ``pi w0 / sqrt(2 ln(1/tol))``, at most ``dx_max``."""
        bound = math.pi * self.w0 / math.sqrt(2.0 * math.log(1.0 / self.tol)) if self.w0 else np.inf
        return float(min(bound, self.dx_max, self.z_grid()[0] / 2 if not self.w0 else np.inf))

    def to_dict(self) -> dict[str, Any]:
        out = asdict(self)
        out["depths"] = list(self.depths)
        out["z_grid"] = self.z_grid().tolist()
        out["dx"] = self.dx()
        return out


def default_settings(**changes: Any) -> Settings:
    """The default report's settings, with ``changes`` applied."""
    return replace(Settings(), **changes)


def quick_settings(**changes: Any) -> Settings:
    """Reduced sizes for tests: depth 8, tol 1e-2, coarse grids, small windows."""
    base = Settings(
        tol=1e-2,
        depth=8.0,
        depths=(2.0, 4.0, 8.0),
        n_z=6,
        n_fit=6,
        z_min=1.0,
        period_factor=4.0,
        max_doublings=0,
        extend=2,
        fit_from=0.1,
        quick=True,
        dpi=50,
    )
    return replace(base, **changes)


# ---------------------------------------------------------------- helpers


def _clean(value: Any) -> Any:
    """JSON-ready copy: numpy to Python, NaN/inf to None, complex to its real part."""
    if isinstance(value, dict):
        return {str(k): _clean(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_clean(v) for v in value]
    if isinstance(value, np.ndarray):
        return _clean(value.tolist())
    if isinstance(value, bool | np.bool_):
        return bool(value)
    if isinstance(value, int | np.integer):
        return int(value)
    if isinstance(value, complex | np.complexfloating):
        value = complex(value).real
    if isinstance(value, float | np.floating):
        value = float(value)
        return value if math.isfinite(value) else None
    return value


def _num(value: Any) -> float | None:
    """A finite float or None."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def _err(exc: BaseException) -> str:
    return f"{type(exc).__name__}: {exc}".splitlines()[0]


def sixfold_benchmark(a: float) -> dict[str, Any]:
    """Closed-form 6-fold slow pair and transmitted fraction (PHYSICS.md).

    ``c = +-1/sqrt3`` for ``a != 1``, ``D(a) = 4 a^2 / (sqrt3 (a^4 - 1))``
    (diverges at ``a = 1``, negative and bottom-controlled for ``a < 1``),
    transmitted fraction ``1 - a^-2`` for ``a > 1`` and 0 for ``a < 1``.
    """
    a = float(a)
    if a == 1.0:
        return {
            "c": None,
            "D": None,
            "transmitted": None,
            "note": "a = 1: D diverges, roots lambda = +-|k| (elliptic, b = 1)",
        }
    D = 4 * a * a / (_SQRT3 * (a**4 - 1))
    return {
        "c": 1 / _SQRT3,
        "D": D,
        "transmitted": 1 - a**-2 if a > 1 else 0.0,
        "note": "c = 1/sqrt3, D(a) = 4 a^2 / (sqrt3 (a^4 - 1)), transmitted 1 - a^-2"
        + ("" if a > 1 else "; a < 1: slow pair controlled from the bottom, D < 0"),
    }


def _mirror_symmetric(fp: FixedPoint) -> bool:
    prm = fp.params
    if fp.family == "sixfold":
        return prm.get("theta0", 0.0) == 0.0
    if fp.family == "isotropic":
        return True
    return prm.get("phase", 0.0) == 0.0


def _empty_row(spec: FamilySpec) -> dict[str, Any]:
    model = f"{spec.model}-fold"
    return {
        "key": spec.key,
        "label": spec.key,
        "model": model,
        "family": None,
        "status": "ok",
        "reason": None,
        "params": {
            "model": spec.model,
            "N": spec.N,
            "j": (spec.j or 0) if spec.model != 6 else None,
            "a": spec.a,
            "p": spec.p,
            "symmetric": spec.symmetric,
        },
        "issues": [],
        "remarks": [],
        "neutral": None,
        "slow_modes": None,
        "transmitted": None,
        "exponents": None,
        "truncation": None,
        "kernel": None,
        "errors": {},
        "convergence": {},
        "benchmark": None,
        "files": {},
        "warnings": [],
        "elapsed_s": 0.0,
        "timings_s": {},
        "stage_errors": {},
    }


# ------------------------------------------------------------------ stages


def _neutral(fp: FixedPoint, ext: FixedPoint | None) -> dict[str, Any]:
    from fixedpoints.neutral import neutral_manifold

    nm = neutral_manifold(fp)
    out = {
        "null_dim": nm.null_dim,
        "zero_modes": nm.zero_modes,
        "ker_A0": nm.ker_A0,
        "kernel_dims": list(nm.kernel_dims),
        "diagonalisable": nm.diagonalisable,
        "rank_tol": nm.rank_tol,
        "margin": list(nm.margin),
        "extended_window": None,
        "converged": True,
    }
    if ext is not None:
        ne = neutral_manifold(ext)
        out["extended_window"] = {
            "window": [int(ext.m[0]), int(ext.m[-1])],
            "null_dim": ne.null_dim,
            "zero_modes": ne.zero_modes,
        }
        out["converged"] = (ne.null_dim, ne.zero_modes) == (nm.null_dim, nm.zero_modes)
    return out


def _slow(fp: FixedPoint, settings: Settings):
    from .spectrum import slow_modes

    load = settings.load if settings.load in ("needle", "proportional") else "needle"
    S = slow_modes(fp, load=load, extend=settings.extend, rtol=settings.slow_rtol)
    modes = [
        {
            "c": m.c,
            "D": m.D,
            "b": m.b,
            "kind": m.kind,
            "side": m.side,
            "power": m.power,
            "subnetwork": m.subnetwork,
            "c_pt": m.c_pt,
            "D_pt": m.D_pt,
            "n_fit": m.n_fit,
            "resolved": m.resolved,
            "converged": m.converged,
            "c_windows": list(m.c_windows),
            "D_windows": list(m.D_windows),
            "b_windows": list(m.b_windows),
        }
        for m in S
    ]
    injected = S.injected_force
    out = {
        "classification": S.classification,
        "directions": list(S.directions),
        "zero_modes": list(S.zero_modes),
        "semisimple": list(S.semisimple),
        "windows": [list(w) for w in S.windows],
        "converged": S.converged,
        "transmitted_fraction": (S.transmitted.real / injected) if injected else None,
        "rtol": settings.slow_rtol,
        "load": load,
        "modes": modes,
    }
    return S, out


def _period(settings: Settings, z_max: float, c_max: float, dx: float) -> float:
    target = settings.period_factor * max(1.0, c_max) * z_max
    n_x = 2 ** int(math.ceil(math.log2(max(target / dx, 16.0)) - 1e-9))
    return n_x * dx


def _kernel(
    fp: FixedPoint,
    settings: Settings,
    z: np.ndarray,
    c_max: float,
    elliptic: bool,
    progress: bool,
    kernel_fn: Callable,
):
    if settings.grids not in ("per-depth", "uniform"):
        raise ValueError(f"grids must be 'per-depth' or 'uniform', got {settings.grids!r}")
    dx = settings.dx()
    common = dict(
        z=z,
        load=settings.load,
        w0=settings.w0,
        level=settings.level,
        angle=settings.angle,
        rtol=settings.tol,
        progress=progress,
        workers=settings.workers,
    )
    if settings.grids == "per-depth":
        return kernel_fn(fp, settings.depth, dx=dx, tol=settings.tol, **common)
    period = _period(settings, float(z.max()), c_max, dx)
    K = None
    for attempt in range(settings.max_doublings + 1):
        K = kernel_fn(
            fp,
            settings.depth,
            period=period,
            dx=dx * (1 + 1e-9),
            image_tol=settings.tol,
            **common,
        )
        if K.errors["periodic_images"] <= settings.tol or elliptic:
            break
        if attempt < settings.max_doublings:
            period *= 2
    return K


def _window_error(
    ext: FixedPoint | None, K, settings: Settings, n_sample: int = 8
) -> dict[str, Any]:
    """Kernel truncation check: ``sigma_hat_zz(k, z)`` on a ``k`` sample, own vs extended window.

    ``ext`` is the fixed point on the extended window (None for the 6-fold star,
    which has a single level).
    """
    from fixedpoints.linear import transport

    from .loads import make_load
    from .wavenumbers import solve_wavenumbers

    if ext is None:
        return {
            "window_error": 0.0,
            "transmitted_error": 0.0,
            "extended_window": None,
            "k_sample": [],
            "note": "6-fold: a single level, no truncation",
        }
    T = transport(ext)
    ld = make_load(T, settings.load, w0=settings.w0, level=K.load.level, angle=settings.angle)
    solved = np.flatnonzero(K.spectrum.methods != "skipped")
    idx = np.unique(
        np.concatenate(
            [[0], solved[np.unique(np.geomspace(1, max(solved.size - 1, 1), n_sample).astype(int))]]
        )
    )
    spec = solve_wavenumbers(
        T, ld, K.k[idx], K.z, K.depth, rtol=settings.tol, workers=settings.workers
    )
    own_scale = K.spectrum.sigma_zz[0].real.mean()
    ext_scale = spec.sigma_zz[0].real.mean()
    own = K.spectrum.sigma_zz[idx] / own_scale
    new = spec.sigma_zz / ext_scale
    err = float(np.max(np.abs(own - new)) / np.max(np.abs(own)))
    t_ext = float(ext_scale / ld.injected_force[1])
    return {
        "window_error": err,
        "transmitted_error": abs(t_ext - K.transmitted),
        "transmitted_extended": t_ext,
        "extended_window": [int(ext.m[0]), int(ext.m[-1])],
        "k_sample": K.k[idx].tolist(),
    }


def _x_extent(x: np.ndarray, sigma: np.ndarray, floor: float = 1e-3) -> float:
    """Half-width of the x range where the deepest profile exceeds ``floor`` of its maximum."""
    deep = np.abs(sigma[-1])
    big = np.flatnonzero(deep >= floor * deep.max())
    half = float(np.max(np.abs(x[big]))) if big.size else float(x.max())
    return min(max(1.15 * half, 5.0), float(np.max(np.abs(x))))


def _fit_dict(fit) -> dict[str, Any]:
    return {
        "value": fit.exponent,
        "error": fit.exponent_error,
        "prefactor": fit.prefactor,
        "n_points": fit.n_points,
    }


def _peaks(K, settings: Settings, symmetric: bool, elliptic: bool = False):
    """Peak tracks and fits; widths are Gaussian fits (``"hwhm"`` for elliptic kernels, whose
    peaks have power-law flanks that a Gaussian fit would misread)."""
    from .peaks import track_peaks

    width_method = "hwhm" if elliptic else "gaussian"

    half = _x_extent(K.x, K.sigma_zz)
    keep = np.abs(K.x) <= half
    x, sig = K.x[keep], K.sigma_zz[:, keep]
    tracks = track_peaks(
        x,
        K.z,
        sig,
        symmetric=symmetric,
        width_method=width_method,
        rel_prominence=settings.rel_prominence,
        centre_tol=max(0.25 * (x[1] - x[0]), 1e-9),
    )
    z_lo = settings.fit_from * settings.depth
    per_track, fits = [], {}
    for t, label in enumerate(tracks.labels):
        present = tracks.tracks[t] >= 0
        zt = tracks.z[present]
        entry: dict[str, Any] = {
            "track": t,
            "label": label,
            "z_range": [float(zt.min()), float(zt.max())],
            "n_depths": int(present.sum()),
            "position": None,
            "width": None,
            "drift_c": None,
            "drift_c_error": None,
            "D_from_variance": None,
            "D_from_variance_error": None,
            "fit_errors": [],
        }
        z_min = z_lo if np.count_nonzero(zt >= z_lo) >= 3 else None
        fit_entry = {"z_min": z_min if z_min is not None else float(zt.min())}
        for name, method in (("position", tracks.fit_positions), ("width", tracks.fit_widths)):
            try:
                fit = method(t, z_min=z_min)
                entry[name] = _fit_dict(fit)
                fit_entry[name] = fit
            except (ValueError, np.linalg.LinAlgError) as exc:
                entry["fit_errors"].append(f"{name}: {_err(exc)}")
        try:
            drift = tracks.fit_drift(t, z_min=z_min)
            entry["drift_c"], entry["drift_c_error"] = drift.slope, drift.slope_error
            var = tracks.fit_variance(t, z_min=z_min)
            entry["D_from_variance"] = var.slope / 2
            entry["D_from_variance_error"] = var.slope_error / 2
        except (ValueError, np.linalg.LinAlgError) as exc:
            entry["fit_errors"].append(f"drift/variance: {_err(exc)}")
        per_track.append(entry)
        fits[t] = fit_entry
    main = _main_track(tracks, per_track)
    exponents = {
        "main_track": main,
        "position_exponent": None,
        "position_exponent_error": None,
        "width_exponent": None,
        "width_exponent_error": None,
        "drift_c": None,
        "D_from_variance": None,
        "fit_from_depth": z_lo,
        "width_method": width_method,
        "crossover_depth": tracks.crossover_depth,
        "n_peaks_deepest": int(tracks.n_peaks[-1]),
        "n_peaks": tracks.n_peaks.tolist(),
        "tracks": per_track,
        "converged": False,
    }
    if main is not None:
        e = per_track[main]
        if e["position"] is not None and e["label"] != "central":
            exponents["position_exponent"] = e["position"]["value"]
            exponents["position_exponent_error"] = e["position"]["error"]
        if e["width"] is not None:
            exponents["width_exponent"] = e["width"]["value"]
            exponents["width_exponent_error"] = e["width"]["error"]
        exponents["drift_c"] = e["drift_c"]
        exponents["D_from_variance"] = e["D_from_variance"]
        err = e["width"]["error"] if e["width"] is not None else None
        exponents["converged"] = bool(
            err is not None and math.isfinite(err) and err < 0.05 and e["width"]["n_points"] >= 3
        )
    return tracks, fits, exponents, half


def _main_track(tracks, per_track: list[dict]) -> int | None:
    """The track the headline exponents come from: the highest peak at the deepest depth among
    the tracks with a width fit (a ``"right"`` one on a tie with its mirror image), else the
    longest track."""
    if not per_track:
        return None
    heights = np.array([tracks.heights(t)[-1] for t in range(len(per_track))])
    fitted = [
        t for t, e in enumerate(per_track) if e["width"] is not None and np.isfinite(heights[t])
    ]
    if fitted:
        top = max(heights[t] for t in fitted)
        best = [t for t in fitted if heights[t] >= (1 - 1e-3) * top]
        return max(best, key=lambda t: (per_track[t]["label"] == "right", per_track[t]["n_depths"]))
    return max(range(len(per_track)), key=lambda t: per_track[t]["n_depths"])


# -------------------------------------------------------------- one family


@dataclass
class FamilyResult:
    """A family's summary row and the objects behind it (``None`` where not computed)."""

    spec: FamilySpec
    row: dict[str, Any]
    fixed_point: FixedPoint | None = None
    extended: FixedPoint | None = None  # the window extended for the convergence checks
    slow_modes: Any = None
    kernel: Any = None
    tracks: Any = None
    fits: dict = field(default_factory=dict)
    x_extent: float | None = None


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
        ``row["status"]``, ``row["reason"]`` and ``row["stage_errors"]``.
    """
    from .kernel import kernel as default_kernel

    kernel_fn = kernel_fn or default_kernel
    t0 = time.perf_counter()
    row = _empty_row(spec)
    res = FamilyResult(spec=spec, row=row)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            fp = spec.build(settings.tol)
        except Exception as exc:  # noqa: BLE001 - recorded in the row
            row["status"], row["reason"] = "error", f"fixed point: {_err(exc)}"
            row["elapsed_s"] = time.perf_counter() - t0
            return res
        res.fixed_point = fp
        row["label"] = fp.label
        row["family"] = fp.family
        row["params"].update(_clean(fp.params))
        row["issues"] = list(fp.issues)
        row["remarks"] = list(fp.remarks)
        row["truncation"] = {
            "tol": settings.tol,
            "window": [int(fp.m[0]), int(fp.m[-1])],
            "n_levels": int(fp.n_levels),
            "closure": "conservative",
            "rule": "fixed-point window from tol= (fixedpoints.window.choose_window)",
            "extend_checks": settings.extend if fp.star.level_shift else 0,
        }
        if spec.model == 6:
            row["benchmark"] = sixfold_benchmark(spec.a)
        if not fp.admissible:
            row["status"] = "skipped"
            row["reason"] = "; ".join(fp.issues)
        else:
            _run_stages(res, settings, out_dir, figures, compute_kernel, progress, kernel_fn)
    row["warnings"] = sorted({str(w.message).splitlines()[0] for w in caught})
    row["elapsed_s"] = time.perf_counter() - t0
    return res


def _run_stages(
    res: FamilyResult,
    settings: Settings,
    out_dir,
    figures: bool,
    compute_kernel: bool,
    progress: bool,
    kernel_fn: Callable,
) -> None:
    fp, row = res.fixed_point, res.row
    ext = None
    if fp.star.level_shift:
        ext = fp.with_window(int(fp.m[0]) - settings.extend, int(fp.m[-1]))
        row["truncation"]["extended_window"] = [int(ext.m[0]), int(ext.m[-1])]
    res.extended = ext
    ok, value = _stage(row, "neutral", _neutral, fp, ext)
    if ok:
        row["neutral"] = value
    c_max, elliptic = 0.0, False
    ok, value = _stage(row, "slow_modes", _slow, fp, settings)
    if ok:
        res.slow_modes, row["slow_modes"] = value
        # The fastest direction a top-fed peak can take, for the period: only converged
        # hyperbolic modes within the steepest downward chain (|c| <= max tan theta).
        steepest = float(np.max(np.abs(np.tan(fp.theta[fp.star.cos > 1e-12]))))
        top = [m for m in res.slow_modes.top if m.kind == "hyperbolic" and m.converged]
        c_max = max((abs(m.c) for m in top if abs(m.c) <= steepest), default=0.0)
        elliptic = res.slow_modes.classification == "elliptic"
    if compute_kernel:
        _kernel_stages(res, settings, out_dir, figures, progress, kernel_fn, c_max, elliptic)
    _benchmark_check(res)
    _convergence(res, settings)
    if row["stage_errors"] and row["status"] == "ok":
        row["status"] = "error"
        row["reason"] = "; ".join(f"{k}: {v}" for k, v in row["stage_errors"].items())


def _stage(row: dict[str, Any], name: str, fn: Callable, *args) -> tuple[bool, Any]:
    """Run one stage, timing it into ``row["timings_s"]``; a failure goes to ``stage_errors``."""
    t0 = time.perf_counter()
    try:
        return True, fn(*args)
    except Exception as exc:  # noqa: BLE001 - recorded in the row
        row["stage_errors"][name] = _err(exc)
        return False, exc
    finally:
        row["timings_s"][name] = time.perf_counter() - t0


def _kernel_stages(res, settings, out_dir, figures, progress, kernel_fn, c_max, elliptic):
    fp, row = res.fixed_point, res.row
    z = settings.z_grid()
    ok, K = _stage(row, "kernel", _kernel, fp, settings, z, c_max, elliptic, progress, kernel_fn)
    if not ok:
        if isinstance(K, ValueError) and "transmits no vertical force" in str(K):
            del row["stage_errors"]["kernel"]
            row["status"] = "no-transmission"
            row["reason"] = _err(K)
            row["transmitted"] = {
                "value": 0.0,
                "converged": True,
                "note": "the load transmits no vertical force",
            }
        return
    res.kernel = K
    row["kernel"] = {
        "depth": K.depth,
        "n_z": int(K.z.size),
        "z_range": [float(K.z.min()), float(K.z.max())],
        "load": K.load.kind,
        "load_level": K.load.level,
        "w0": K.load.w0,
        "settings": _clean(dict(K.settings)),
        "solver_stats": _clean(dict(getattr(K.spectrum, "stats", {}) or {})),
    }
    row["errors"].update({f"kernel_{k}": v for k, v in K.errors.items()})
    ok, win = _stage(row, "window_check", _window_error, res.extended, K, settings)
    if ok:
        row["errors"]["kernel_window"] = win["window_error"]
        row["errors"]["transmitted_window"] = win["transmitted_error"]
        row["truncation"]["kernel_check"] = win
    row["transmitted"] = {
        "value": K.transmitted,
        "slow_modes": (row["slow_modes"] or {}).get("transmitted_fraction"),
        "error": max(
            K.errors["force_balance"] * abs(K.transmitted),
            row["errors"].get("transmitted_window", 0.0),
        ),
        "converged": None,
    }
    elliptic = (row["slow_modes"] or {}).get("classification") == "elliptic"
    ok, value = _stage(row, "peaks", _peaks, K, settings, _mirror_symmetric(fp), elliptic)
    if ok:
        res.tracks, res.fits, row["exponents"], res.x_extent = value
    if figures and out_dir is not None:
        ok, value = _stage(row, "figures", write_figures, res, Path(out_dir), settings)
        if ok:
            row["files"] = value


def _benchmark_check(res: FamilyResult) -> None:
    """Compare the 6-fold rows with the closed form."""
    bench, row = res.row["benchmark"], res.row
    if not bench or bench.get("D") is None:
        return
    modes = (row["slow_modes"] or {}).get("modes") or []
    if modes:
        bench["c_error"] = max(abs(abs(m["c"]) - bench["c"]) for m in modes)
        bench["D_rel_error"] = max(
            abs(m["D"] / bench["D"] - 1) if _num(m["D"]) is not None else math.inf for m in modes
        )
    t = row["transmitted"]
    if t and _num(t.get("value")) is not None:
        bench["transmitted_error"] = abs(t["value"] - bench["transmitted"])


def _convergence(res: FamilyResult, settings: Settings) -> None:
    row, tol = res.row, settings.tol
    conv: dict[str, Any] = {}
    if row["neutral"] is not None:
        conv["neutral"] = row["neutral"]["converged"]
    if row["slow_modes"] is not None:
        conv["slow_modes"] = row["slow_modes"]["converged"]
    if row["kernel"] is not None:
        errs = row["errors"]
        keys = ("kernel_force_balance", "kernel_periodic_images", "kernel_window")
        conv["kernel"] = all(
            _num(errs.get(k)) is not None and errs[k] <= tol for k in keys if k in errs
        )
    t = row["transmitted"]
    if t is not None and t.get("converged") is None:
        t["converged"] = bool(_num(t.get("error")) is not None and t["error"] <= tol)
    if t is not None:
        conv["transmitted"] = t["converged"]
    if row["exponents"] is not None:
        conv["exponents"] = row["exponents"]["converged"]
    row["convergence"] = conv


# ----------------------------------------------------------------- figures


def write_figures(res: FamilyResult, out_dir: Path, settings: Settings) -> dict[str, str]:
    """Draw the four figures of a family into ``out_dir / key``; paths relative to ``out_dir``."""
    from matplotlib.figure import Figure

    from . import plot

    K, key = res.kernel, res.spec.key
    folder = out_dir / key
    folder.mkdir(parents=True, exist_ok=True)
    label = res.fixed_point.label
    directions = res.row["slow_modes"]["directions"] if res.row["slow_modes"] else ()
    depths = [d for d in settings.depths if d <= K.depth]
    files = {}
    for name in FIGURES:
        fig = Figure(figsize=(6.4, 4.8))
        ax = fig.add_subplot()
        if name == "heatmap":
            plot.heatmap(K.x, K.z, K.sigma_zz, ax=ax, xlim=res.x_extent, title=label)
        elif name == "profiles":
            plot.profiles(K.x, K.z, K.sigma_zz, depths, ax=ax, xlim=res.x_extent, title=label)
        elif name == "collapse":
            plot.collapse(K.x, K.z, K.sigma_zz, depths, ax=ax, directions=directions, title=label)
        else:
            plot.peaks_vs_depth(res.tracks, res.fits, ax=ax, title=label)
        fig.subplots_adjust(
            left=0.14, right=0.97 if name != "heatmap" else 0.99, bottom=0.11, top=0.93
        )
        path = folder / f"{name}.png"
        fig.savefig(path, dpi=settings.dpi)
        files[name] = str(path.relative_to(out_dir))
    return files


# ------------------------------------------------------------------ output


def summary_dict(
    rows: Sequence[dict[str, Any]], settings: Settings, elapsed: float, command: str = ""
) -> dict[str, Any]:
    """The summary.json object."""
    return _clean(
        {
            "schema": SCHEMA,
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
            "families": [{k: v for k, v in r.items()} for r in rows],
        }
    )


def _csv_rows(rows: Sequence[dict[str, Any]]) -> tuple[list[str], list[dict[str, Any]]]:
    n_modes = max((len((r["slow_modes"] or {}).get("modes") or []) for r in rows), default=0)
    head = [
        "key",
        "label",
        "model",
        "family",
        "status",
        "reason",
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
        "err_force_balance",
        "err_periodic_images",
        "err_window",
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
        d = {
            "key": r["key"],
            "label": r["label"],
            "model": r["model"],
            "family": r["family"],
            "status": r["status"],
            "reason": r["reason"],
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
                "err_force_balance": e.get("kernel_force_balance"),
                "err_periodic_images": e.get("kernel_periodic_images"),
                "err_window": e.get("kernel_window"),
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
    out_dir: str | Path,
    rows: Sequence[dict[str, Any]],
    settings: Settings,
    elapsed: float,
    command: str = "",
) -> dict[str, Path]:
    """Write ``summary.json`` and ``summary.csv`` into ``out_dir``; return their paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    obj = summary_dict(rows, settings, elapsed, command)
    js = out / "summary.json"
    js.write_text(json.dumps(obj, indent=1, allow_nan=False) + "\n")
    head, data = _csv_rows(obj["families"])
    cs = out / "summary.csv"
    with cs.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=head, extrasaction="ignore")
        w.writeheader()
        w.writerows(data)
    return {"json": js, "csv": cs}


def validate_summary(obj: dict[str, Any]) -> list[str]:
    """Problems with a summary.json object (empty when it holds every required field)."""
    problems = []
    for k in ("schema", "settings", "tolerance", "elapsed_s", "families"):
        if k not in obj:
            problems.append(f"missing top-level field {k!r}")
    if obj.get("schema") != SCHEMA:
        problems.append(f"schema is {obj.get('schema')!r}, expected {SCHEMA!r}")
    for r in obj.get("families", []):
        key = r.get("key", "?")
        for f in REQUIRED_ROW_FIELDS:
            if f not in r:
                problems.append(f"{key}: missing field {f!r}")
        if r.get("status") not in STATUSES:
            problems.append(f"{key}: status {r.get('status')!r} not in {STATUSES}")
        if r.get("status") in ("skipped", "error", "no-transmission") and not r.get("reason"):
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


def save_kernel_npz(K, path: str | Path) -> Path:
    """Write a kernel to ``.npz``: x, z, k, the three stresses, transmitted and metadata (JSON)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    meta = {
        "label": K.fixed_point.label,
        "params": _clean(K.fixed_point.params),
        "window": [int(K.fixed_point.m[0]), int(K.fixed_point.m[-1])],
        "depth": K.depth,
        "load": {
            "kind": K.load.kind,
            "w0": K.load.w0,
            "level": K.load.level,
            "angle": K.load.angle,
        },
        "settings": _clean(dict(K.settings)),
        "errors": _clean(dict(K.errors)),
        "units": "lengths in lambda; sigma per unit transmitted vertical force",
    }
    np.savez_compressed(
        path,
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
    return path


# ------------------------------------------------------------------ tables


def _fmt(v: Any, spec: str = ".3g") -> str:
    v2 = _num(v)
    return "-" if v2 is None else format(v2, spec)


def _mode_summary(sm: dict[str, Any] | None) -> str:
    """Distinct top-controlled slow modes as ``kind c/D`` (mirror pairs merged)."""
    if not sm:
        return "-"
    seen, parts = set(), []
    for m in sm["modes"]:
        if m["side"] != "top":
            continue
        rate = m["D"] if _num(m["D"]) is not None else m["b"]
        tag = "D" if _num(m["D"]) is not None else "b"
        key = (round(abs(m["c"]), 3), round(_num(rate) or 0.0, 3), m["kind"])
        if key in seen:
            continue
        seen.add(key)
        ok = "" if m["converged"] else "?"
        parts.append(f"|c|={abs(m['c']):.4g} {tag}={_fmt(rate, '.4g')}{ok}")
    n_bottom = sum(m["side"] == "bottom" for m in sm["modes"])
    text = sm["classification"][:4] + ": " + (", ".join(parts) if parts else "none from top")
    return text + (f" (+{n_bottom} bottom)" if n_bottom else "")


def summary_table(rows: Sequence[dict[str, Any]]) -> str:
    """A compact text table of the summary rows (one line per family, plus reasons)."""
    head = (
        "family",
        "status",
        "window",
        "ker/0",
        "slow modes (top side; ? = not converged)",
        "T",
        "width exp",
        "pos exp",
        "max err",
        "conv",
        "time",
    )
    lines = []
    notes = []
    for r in rows:
        nm = r["neutral"] or {}
        t = r["transmitted"] or {}
        ex = r["exponents"] or {}
        win = (r["truncation"] or {}).get("window")
        errs = [
            v
            for k, v in r["errors"].items()
            if k.startswith("kernel_") and "residual" not in k and _num(v) is not None
        ]
        conv = r["convergence"]
        flags = "".join(
            ("Y" if conv.get(k) else ("n" if k in conv else "-"))
            for k in ("neutral", "slow_modes", "transmitted", "kernel", "exponents")
        )
        w_exp = ex.get("width_exponent")
        p_exp = ex.get("position_exponent")
        lines.append(
            (
                r["key"],
                r["status"],
                "-"
                if not win or win == [0, 0] or r["status"] == "skipped"
                else f"{win[0]}..{win[1]}",
                f"{nm['null_dim']}/{nm['zero_modes']}" if nm else "-",
                _mode_summary(r["slow_modes"]),
                _fmt(t.get("value"), ".4g"),
                "-" if w_exp is None else f"{w_exp:.3f}+-{ex['width_exponent_error']:.2g}",
                "-" if p_exp is None else f"{p_exp:.3f}+-{ex['position_exponent_error']:.2g}",
                _fmt(max(errs) if errs else None, ".1e"),
                flags,
                f"{r['elapsed_s']:.1f}s",
            )
        )
        if r["reason"]:
            notes.append(f"  {r['key']}: {r['reason']}")
    widths = [
        max(len(h), *(len(str(line[i])) for line in lines)) if lines else len(h)
        for i, h in enumerate(head)
    ]
    fmt = "  ".join(f"{{:<{w}}}" for w in widths)
    out = [fmt.format(*head), fmt.format(*("-" * w for w in widths))]
    out += [fmt.format(*line) for line in lines]
    out.append(
        "ker/0 = dim ker J / zero modes of M(0); T = transmitted fraction; exponents: "
        "|x_peak| ~ z^a, width ~ z^b (main track); conv = neutral, slow modes, T, kernel, "
        "exponents (Y converged, n not, - not computed)"
    )
    if notes:
        out.append("reasons:")
        out += notes
    return "\n".join(out)


def modes_table(rows: Sequence[dict[str, Any]]) -> str:
    """Every slow mode of every family, one line each."""
    head = ("family", "sub", "side", "kind", "power", "c", "D", "b", "c_pt", "D_pt", "converged")
    lines = []
    for r in rows:
        sm = r["slow_modes"]
        if not sm:
            lines.append(
                (
                    r["key"],
                    "-",
                    "-",
                    r["status"],
                    "-",
                    "-",
                    "-",
                    "-",
                    "-",
                    "-",
                    (r["reason"] or "")[:60],
                )
            )
            continue
        for m in sm["modes"]:
            lines.append(
                (
                    r["key"],
                    str(m["subnetwork"]),
                    m["side"],
                    m["kind"],
                    _fmt(m["power"], ".3f"),
                    _fmt(m["c"], ".6g"),
                    _fmt(m["D"], ".6g"),
                    _fmt(m["b"], ".6g"),
                    _fmt(m["c_pt"], ".6g"),
                    _fmt(m["D_pt"], ".6g"),
                    "yes" if m["converged"] else "no",
                )
            )
    widths = [
        max(len(h), *(len(line[i]) for line in lines)) if lines else len(h)
        for i, h in enumerate(head)
    ]
    fmt = "  ".join(f"{{:<{w}}}" for w in widths)
    out = [fmt.format(*head), fmt.format(*("-" * w for w in widths))]
    out += [fmt.format(*line) for line in lines]
    return "\n".join(out)
