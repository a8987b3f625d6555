"""Peak widths and positions against depth, with fitted power laws, for many fixed points.

Families: the 6-fold line (``a`` = 1, 1.2, 1.5, 2, 3, 5) and every physically
admissible 8-fold family at ``p = 10`` (isotropic; ``j`` = 1, 3, 5, 7). The
8-fold ``j`` = 2 and 6 (``zeta_j = 0``) and ``j = 4`` (degenerate: densities do
not decay) are listed as skipped with the fixed point's own ``issues``.

For each family the needle kernel ``sigma_zz(x, z)`` (footprint ``w0 = 1``) is
tracked in depth (:func:`response.peaks.tracking.track_peaks`, half width at half maximum,
maxima of prominence >= 1 % of the profile's maximum). Every track present at
some depth of the family's fit range gets a line (``left`` tracks are omitted
where the operator is mirror symmetric, ``Transport.mirror``) and, with at
least four depths there, is fitted over that range by

    |x| = A z^a (position exponent),   width = B z^b (width exponent),
    x = c z - x0 (drift c, for the comparison with the spectrum's directions).

Hyperbolic modes predict ``a = 1``, ``b = 1/2`` (``width^2 = 2 D z + w^2``:
offsets make the effective ``b`` differ at finite depth); elliptic ones a
single peak with ``b = 1``. The "spectrum" column gives the classification of
:func:`response.modes.slow.slow_modes` and the directions ``c`` of its
top-controlled modes.

Sizes (the ``--quick`` run shrinks all of them, for the test):

* 6-fold ``a > 1``: fit over the decade ``[z1, 10 z1]``,
  ``z1 = max(20, 30 D(a))`` rounded up to tens (five times the crossover scale
  ``2D/c^2 = 6 D``; the crossover itself is at 1.7-1.9 x 6D for a <= 2),
  depth ``10 z1``: z1 = 100, 40, 20, 20, 20 for a = 1.2, 1.5, 2, 3, 5.
* 6-fold ``a = 1``: depth 2000, z <= 200, fit over [20, 200]. An elliptic slab's
  kernel also has a broad hump at ``|x| ~ 0.8 d`` (relative height ~ 0.8
  ``(z/d)^2``); a deep slab keeps it below the prominence threshold.
* 8-fold: depth 100, fit over [10, 100] (isotropic: [4, 30], before the
  central peak merges with the slab-scale humps at ``|x| ~ 0.64 d``).

Every kernel and spectrum runs on the library's defaults: the kernel on the
window of levels ``tol = 1e-4`` picks from the closed form (``m = -24 .. 3``
for the ``j``-families, ``-30 .. 2`` for the isotropic point), checked
against 10 more weak levels, on per-depth grids whose k-truncation and
periodic images stay below ``tol`` at every depth
(:class:`response.kernels.grids.PerDepthGrid`); the slow modes on the window
that makes them converge (:func:`response.modes.slow.slow_modes`). The
``--quick`` run loosens the 8-fold kernels' ``tol`` to ``1e-3``.

What the full run finds (346 s on a shared 2-core machine at load 5-6):

* 6-fold ``a > 1``: drift ``c = 0.577``; position exponents 1.01-1.07 (the peaks
  lag by ``x0 > 0``, so ``|x| = c z - x0`` steepens the log-log slope) and width
  exponents 0.47-0.52 (``w^2`` of either sign); ``a`` = 1.2, 1.5, 2 agree
  because their fit ranges scale with ``D``. ``a = 1``: one central peak,
  width exponent 0.999.
* 8-fold isotropic: central peak, width exponent 1.09 +- 0.05 over [4, 30];
  the ``right`` track is the slab-scale hump (position exponent ~ 0, it does
  not travel).
* 8-fold ``j = 1``: the needle mostly excites the ``c = +-0.03`` pair, unresolved
  as one central peak (width exponent 0.58); the weak side peaks (``c`` ~ 0.84,
  0.91, merged) exceed the prominence threshold only at the two deepest depths.
* 8-fold ``j = 3``, ``j = 7``: one travelling peak per side (``j = 7``: right
  only); drift 1.135 and 1.124, below the spectrum's 1.19 (``j = 7``: 1.10, 1.19
  merged); for ``j = 3`` the local slope rises with depth, 1.10 over [10, 50],
  1.17 over [50, 100]. The second ``right`` tracks (z ~ 12-58 and 9-58, 7
  depths in the fit range, drift -1.13 and -1.21) are weak structure far out
  that moves inwards.
* 8-fold ``j = 5`` (not mirror symmetric): one peak near the centre, off to the
  left by at most ~3 (the ``c = +0.03`` mode; its position fit is not a power
  law, exponent -0.46), and from z ~ 45 a side peak with drift -0.85 (the
  ``c = -0.84`` mode) and width exponent 0.52.
* No warning is printed (the script would list any after the table, one note
  per family and category).

Run ``python examples/peak_widths_vs_depth.py [--quick] [--out DIR]``; it prints
the table and writes ``peak_widths_sixfold.png`` and ``peak_widths_eightfold.png``
into ``DIR`` (default: the current directory).
"""

from __future__ import annotations

import argparse
import time
import warnings
from dataclasses import dataclass, field, replace
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import fixedpoints as fx  # noqa: E402
from fixedpoints import FixedPoint  # noqa: E402
from fixedpoints.linear import transport  # noqa: E402
from response import kernel  # noqa: E402
from response.modes import slow_modes  # noqa: E402
from response.modes.closedforms import sixfold_diffusion  # noqa: E402
from response.peaks import PeakTracks, PowerLawFit, track_peaks  # noqa: E402

WIDTH_METHOD = "hwhm"
REL_PROMINENCE = 1e-2
#: Fewest depths a track needs inside the fit range to be fitted.
MIN_POINTS = 4
SIXFOLD_A = (1.0, 1.2, 1.5, 2.0, 3.0, 5.0)
EIGHTFOLD_P = 10.0
#: Kernel tolerance of the ``--quick`` run (the full run keeps the library's ``1e-4``).
QUICK_TOL = 1e-3


@dataclass(frozen=True)
class Case:
    """One family: its fixed point and the kernel grid and fit range used for it.

    Attributes
    ----------
    model : str
        ``"6-fold"`` or ``"8-fold"`` (which figure it goes into).
    fixed_point : FixedPoint
        The fixed point (the kernel and the spectrum choose their own windows).
    depth : float
        Slab depth (units of ``lambda``).
    z : ndarray
        Depths at which peaks are tracked.
    fit_range : tuple of float
        ``(z_min, z_max)`` of the power-law fits.
    tol : float or None
        Kernel tolerance (``None``: the library's default).
    """

    model: str
    fixed_point: FixedPoint
    depth: float = 0.0
    z: np.ndarray = field(default_factory=lambda: np.zeros(0))
    fit_range: tuple[float, float] = (0.0, 0.0)
    tol: float | None = None


@dataclass(frozen=True)
class Row:
    """One line of the table: a track of a family and its fits.

    ``present`` is the first and last depth of the track. ``position`` and
    ``width`` are ``None`` (and ``drift`` NaN) when there are fewer than
    :data:`MIN_POINTS` depths in the fit range ``z_range``; ``position`` and
    ``drift`` also for a central track. ``z``, ``positions`` and ``widths`` are
    the whole track (NaN where absent).
    """

    family: str
    spectrum: str
    track: str
    present: tuple[float, float] = (0.0, 0.0)
    z_range: tuple[float, float] = (0.0, 0.0)
    n_points: int = 0
    drift: float = np.nan
    position: PowerLawFit | None = None
    width: PowerLawFit | None = None
    z: np.ndarray = field(default_factory=lambda: np.zeros(0))
    positions: np.ndarray = field(default_factory=lambda: np.zeros(0))
    widths: np.ndarray = field(default_factory=lambda: np.zeros(0))


def cases(quick: bool) -> list[Case]:
    """The families and their sizes (reduced with ``quick``)."""
    out = []
    for a in SIXFOLD_A:
        if quick:
            d, z_lo = (500.0, 5.0) if a == 1.0 else (50.0, 5.0)
        elif a == 1.0:
            d, z_lo = 2000.0, 20.0
        else:
            z_lo = 10.0 * np.ceil(max(20.0, 30.0 * sixfold_diffusion(a)) / 10.0)
            d = 10.0 * z_lo
        z_hi = 10.0 * z_lo
        z = np.geomspace(2.0, z_hi, 9 if quick else 25)
        out.append(Case("6-fold", fx.sixfold(a), d, z, (z_lo, z_hi)))
    families = [fx.isotropic(2, EIGHTFOLD_P)]
    families += [fx.anisotropic(2, j, EIGHTFOLD_P) for j in range(1, 8)]
    for fp in families:
        if not fp.admissible:
            out.append(Case("8-fold", fp))
            continue
        elliptic = fp.family == "isotropic"
        if quick:
            d = 20.0
            fit = (2.0, 6.0) if elliptic else (4.0, 20.0)
            z = np.geomspace(2.0, d, 6)
        else:
            d = 100.0
            fit = (4.0, 30.0) if elliptic else (10.0, 100.0)
            z = np.geomspace(4.0, d, 13)
        out.append(Case("8-fold", fp, d, z, fit, QUICK_TOL if quick else None))
    return out


def describe_spectrum(fp: FixedPoint) -> str:
    """Classification and the directions ``c`` of the top-controlled slow modes."""
    S = slow_modes(fp)
    cs = ",".join(f"{m.c:+.2f}" for m in sorted(S.top, key=lambda m: m.c))
    return f"{S.classification} c={cs}" if cs else S.classification


def fit_track(P: PeakTracks, t: int, family: str, spectrum: str, fit_range: tuple) -> Row:
    """Drift, position and width fits of track ``t`` over ``fit_range``."""
    z_min, z_max = fit_range
    label = P.labels[t]
    w, x = P.widths(t), P.positions(t)
    present = P.z[np.isfinite(w)]
    n = int(np.sum((present >= z_min) & (present <= z_max)))
    span = (float(present[0]), float(present[-1]))
    row = Row(family, spectrum, label, span, fit_range, n, z=P.z, positions=x, widths=w)
    if n < MIN_POINTS:
        return row
    width = P.fit_widths(t, z_min=z_min, z_max=z_max)
    if label == "central":
        return replace(row, width=width)
    drift = P.fit_drift(t, z_min=z_min, z_max=z_max).slope
    position = P.fit_positions(t, z_min=z_min, z_max=z_max)
    return replace(row, drift=drift, position=position, width=width)


def warning_notes(label: str, caught: list[warnings.WarningMessage]) -> list[str]:
    """One note per warning category: how many, and the first message."""
    notes = []
    for category in dict.fromkeys(w.category for w in caught):
        same = [w for w in caught if w.category is category]
        notes.append(f"{label}: {len(same)} x {category.__name__}: {same[0].message}")
    return notes


def analyse(case: Case) -> tuple[list[Row], list[str]]:
    """Spectrum, kernel, tracks and fits of one family; table rows and warning notes.

    Tracks with no depth in the fit range are left out.
    """
    fp = case.fixed_point
    if not fp.admissible:
        return [Row(fp.label, "-", "skipped: " + "; ".join(fp.issues))], []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        spectrum = describe_spectrum(fp)
        tol = {} if case.tol is None else {"tol": case.tol}
        K = kernel(fp, case.depth, z=case.z, **tol)
    P = track_peaks(
        K.x,
        K.z,
        K.sigma_zz,
        symmetric=True,
        width_method=WIDTH_METHOD,
        rel_prominence=REL_PROMINENCE,
    )
    order = ("central", "right", "left", "mixed")
    skip = "left" if transport(fp).mirror.symmetric and "right" in P.labels else ""
    tracks = sorted(
        (t for t, lab in enumerate(P.labels) if lab != skip), key=lambda t: order.index(P.labels[t])
    )
    rows = [fit_track(P, t, fp.label, spectrum, case.fit_range) for t in tracks]
    return [r for r in rows if r.n_points > 0], warning_notes(fp.label, caught)


def format_table(rows: list[Row]) -> str:
    """The table of fitted exponents as fixed-width text (one line per track)."""
    wf = max(len(r.family) for r in rows)
    ws = max(len(r.spectrum) for r in rows)
    head = (
        f"{'family':<{wf}}  {'spectrum (slow modes)':<{ws}}  {'track':<7} {'present':>11}"
        f" {'fit z':>9} {'n':>3}"
        f" {'drift c':>8} {'position exp':>14} {'width exp':>14}"
    )
    lines = [head, "-" * len(head)]

    def exponent(fit: PowerLawFit | None) -> str:
        return f"{fit.exponent:.3f}+-{fit.exponent_error:.3f}" if fit else "-"

    for r in rows:
        if r.track.startswith("skipped"):
            lines.append(f"{r.family:<{wf}}  {r.track}")
            continue
        zr = f"{r.z_range[0]:g}-{r.z_range[1]:g}"
        span = f"{r.present[0]:.4g}-{r.present[1]:.4g}"
        drift = f"{r.drift:+.3f}" if np.isfinite(r.drift) else "-"
        lines.append(
            f"{r.family:<{wf}}  {r.spectrum:<{ws}}  {r.track:<7} {span:>11} {zr:>9} {r.n_points:>3}"
            f" {drift:>8} {exponent(r.position):>14} {exponent(r.width):>14}"
        )
    return "\n".join(lines)


def plot(rows: list[Row], title: str, path: Path) -> None:
    """Log-log width and |position| against depth: points, and fits where they apply."""
    fig, (ax_w, ax_x) = plt.subplots(1, 2, figsize=(12, 5))
    colours = {}
    for r in rows:
        if r.width is None:
            continue
        colour = colours.setdefault(r.family, f"C{len(colours) % 10}")
        style = {"central": "o", "right": "s", "left": "^", "mixed": "x"}[r.track]
        zf = np.geomspace(max(r.z_range[0], r.present[0]), min(r.z_range[1], r.present[1]), 20)
        name = r.family.replace(" (symmetric)", "").replace(" (antisymmetric)", " anti")
        series = [(ax_w, r.widths, r.width, "b")]
        if r.position is not None:
            series.append((ax_x, np.abs(r.positions), r.position, "a"))
        for ax, measured, fit, symbol in series:
            ax.loglog(r.z, measured, style, color=colour, mfc="none", ms=4)
            label = f"{name} {r.track}: {symbol}={fit.exponent:.2f}"
            ax.loglog(zf, fit.prefactor * zf**fit.exponent, "-", color=colour, label=label)
    ax_w.set_ylabel(r"peak half width at half maximum  [$\lambda$]")
    ax_x.set_ylabel(r"peak position $|x|$  [$\lambda$]")
    for ax in (ax_w, ax_x):
        ax.set_xlabel(r"depth $z$  [$\lambda$]")
        ax.grid(True, which="both", alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7)
    fig.suptitle(f"{title}: points measured, lines fitted over each family's fit range")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> list[Row]:
    """Run every family, print the table, save the figures; return the rows."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="reduced sizes (seconds)")
    parser.add_argument("--out", type=Path, default=Path("."), help="directory for the PNGs")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    rows: list[Row] = []
    notes: list[str] = []
    by_model: dict[str, list[Row]] = {}
    for case in cases(args.quick):
        r, n = analyse(case)
        rows += r
        notes += n
        by_model.setdefault(case.model, []).extend(r)
    print(format_table(rows))
    for note in notes:
        print("note:", note)
    for model, name in (("6-fold", "sixfold"), ("8-fold", "eightfold")):
        path = args.out / f"peak_widths_{name}.png"
        plot(by_model[model], f"{model} needle kernels", path)
        print("wrote", path)
    print(f"run time {time.perf_counter() - start:.1f} s")
    return rows


if __name__ == "__main__":
    main()
