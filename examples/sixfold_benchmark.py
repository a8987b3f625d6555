"""The 6-fold benchmark: one central peak that splits into two diffusing peaks.

For the mirror-symmetric 6-fold fixed points ``a`` = 1.2, 1.5, 2, 3, 5 the needle
kernel (footprint ``w0 = 1``) is drawn as ``z sigma_zz`` against ``x / z`` at
several depths, with the slow-mode directions ``x / z = +-c`` marked: a single
central peak at shallow depth, two peaks along ``x = +-c z`` deeper down, which
narrow in ``x / z`` as ``sqrt(2 D / z)``. A last panel compares the measured
crossover depth with the scale ``2 D / c^2 = 6 D``.

The printed table lists, per ``a``: ``c`` and ``D`` of the spectrum
(:func:`response.modes.slow.slow_modes`; the closed form
:func:`response.modes.closedforms.sixfold_diffusion` beside it), the crossover depth
(:attr:`response.peaks.tracking.PeakTracks.crossover_depth` and its bracket), and the
fits of the right-hand peak over a decade ``[z1, 10 z1]`` past the crossover
(``z1 = max(20, 30 D)`` rounded up to tens, i.e. five times ``6 D``):
``x = c z - x0`` and, with Gaussian widths, ``width^2 = 2 D z + w^2``.

Run ``python examples/sixfold_benchmark.py [--quick] [--out DIR]``; it prints
the table and writes ``sixfold_crossover.png`` into ``DIR`` (default: the
current directory). ``--quick`` uses a fifth of the depths and a coarser grid.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from _common import figure_options  # noqa: E402

import fixedpoints as fx  # noqa: E402
from response import Kernel, kernel  # noqa: E402
from response.kernels.grids import PerDepthGrid  # noqa: E402
from response.modes import slow_modes  # noqa: E402
from response.modes.closedforms import sixfold_diffusion  # noqa: E402
from response.peaks import track_peaks  # noqa: E402

A_VALUES = (1.2, 1.5, 2.0, 3.0, 5.0)
#: Relative accuracy of the kernels (per-depth grids, :class:`response.kernels.grids.PerDepthGrid`).
TOL = 1e-4


@dataclass(frozen=True)
class Benchmark:
    """Measured and predicted quantities for one ``a``.

    Attributes
    ----------
    a : float
        ``P_down`` of the fixed point.
    c, D : float
        Direction and diffusion constant of the right-moving top-controlled slow mode.
    D_formula : float
        The closed form :func:`response.modes.closedforms.sixfold_diffusion`.
    crossover, bracket
        Crossover depth and its bracket from the peak tracks.
    fit_range : tuple of float
        ``(z1, 10 z1)``.
    c_fit, x0 : float
        ``x = c_fit z - x0`` of the right peak.
    slope, w2 : float
        ``width^2 = slope z + w2`` of the right peak (Gaussian widths).
    kernel : Kernel
        The kernel (for the figure).
    """

    a: float
    c: float
    D: float
    D_formula: float
    crossover: float
    bracket: tuple[float, float]
    fit_range: tuple[float, float]
    c_fit: float
    x0: float
    slope: float
    w2: float
    kernel: Kernel


def picture_depths(depth: float) -> np.ndarray:
    """Six round depths (1-2-5 steps from 2) up to ``depth``, for the figure."""
    nice = np.array([2.0, 5.0, 10.0, 20.0, 50.0, 100.0, 200.0, 500.0, 1000.0, 2000.0])
    nice = nice[nice <= depth]
    return nice[np.unique(np.linspace(0, nice.size - 1, 6).round().astype(int))]


def run(a: float, quick: bool) -> Benchmark:
    """Spectrum, kernel, peak tracks and fits for the 6-fold point ``a``."""
    fp = fx.sixfold(a)
    mode = max(slow_modes(fp).top, key=lambda m: m.c)
    D_formula = sixfold_diffusion(a)
    z1 = 10.0 * np.ceil(max(20.0, 30.0 * mode.D) / 10.0)
    if quick:
        z1 /= 5.0
    depth = 10.0 * z1
    z = np.union1d(np.geomspace(1.0, depth, 20 if quick else 60), picture_depths(depth))
    K = kernel(fp, depth, z=z, tol=TOL, grid=PerDepthGrid(tol=TOL, dx=0.5 if quick else None))
    P = track_peaks(K.x, K.z, K.sigma_zz, symmetric=True, width_method="gaussian")
    drift = P.fit_drift("right", z_min=z1, z_max=depth)
    variance = P.fit_variance("right", z_min=z1, z_max=depth)
    return Benchmark(
        a=a,
        c=mode.c,
        D=mode.D,
        D_formula=D_formula,
        crossover=P.crossover_depth,
        bracket=P.crossover_bracket,
        fit_range=(z1, depth),
        c_fit=drift.slope,
        x0=-drift.intercept,
        slope=variance.slope,
        w2=variance.intercept,
        kernel=K,
    )


def format_table(results: list[Benchmark]) -> str:
    """Predicted and measured quantities, one line per ``a``."""
    head = (
        f"{'a':>4} {'c':>7} {'D':>8} {'D formula':>9} {'6D':>7} {'z_c':>7} {'bracket':>13}"
        f" {'z_c/6D':>6} {'fit range':>10} {'c_fit/c-1':>10} {'slope/2D-1':>10}"
        f" {'x0':>6} {'w^2':>7}"
    )
    lines = [head, "-" * len(head)]
    for r in results:
        bracket = f"{r.bracket[0]:.2f}-{r.bracket[1]:.2f}"
        fit = f"{r.fit_range[0]:g}-{r.fit_range[1]:g}"
        lines.append(
            f"{r.a:>4g} {r.c:7.4f} {r.D:8.5f} {r.D_formula:9.5f} {6 * r.D:7.3f}"
            f" {r.crossover:7.2f} {bracket:>13} {r.crossover / (6 * r.D):6.2f} {fit:>10}"
            f" {r.c_fit / r.c - 1:+10.1e} {r.slope / (2 * r.D) - 1:+10.1e}"
            f" {r.x0:6.2f} {r.w2:7.2f}"
        )
    return "\n".join(lines)


def plot(results: list[Benchmark], path: Path) -> None:
    """Scaled profiles per ``a`` and the crossover depth against ``6 D``."""
    fig, axes = plt.subplots(2, 3, figsize=(15, 8.5))
    for r, ax in zip(results, axes.flat, strict=False):
        r.kernel.plot(picture_depths(r.kernel.depth), ax, scaled=True)
        for sign in (-1, 1):
            ax.axvline(sign * r.c, color="0.5", ls="--", lw=0.8)
        ax.set_xlim(-1.5, 1.5)
        ax.set_xlabel(r"$x / z$  (dimensionless; dashed: $\pm c$ of the slow modes)")
        ax.set_ylabel(r"$z\,\sigma_{zz}$  (per unit transmitted force)")
        ax.set_title(f"6-fold a = {r.a:g}: crossover at z = {r.crossover:.1f}")
        ax.legend(title=r"depth [$\lambda$]", fontsize=7)
    ax = axes.flat[-1]
    a = np.array([r.a for r in results])
    ax.semilogy(a, [r.crossover for r in results], "o", label="measured crossover depth")
    ax.semilogy(a, [6 * r.D for r in results], "s-", mfc="none", label=r"$2D/c^2 = 6D$")
    ax.set_xlabel(r"$a = P_{\rm down}$")
    ax.set_ylabel(r"depth $z$  [$\lambda$]")
    ax.set_title("crossover: one peak -> two peaks")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> list[Benchmark]:
    """Run every ``a``, print the table, save the figure; return the results."""
    args = figure_options(__doc__, argv, out_help="directory for the PNG")
    start = time.perf_counter()
    results = [run(a, args.quick) for a in A_VALUES]
    print(format_table(results))
    path = args.out / "sixfold_crossover.png"
    plot(results, path)
    print("wrote", path)
    print(f"run time {time.perf_counter() - start:.1f} s")
    return results


if __name__ == "__main__":
    main()
