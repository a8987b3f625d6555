"""The four features of the 8-fold kernels that docs/physics.rst explains, as figures and numbers.

Writes into ``--out`` (default ``docs/figures``):

* ``eightfold_halo.png``: the isotropic halo. Left, ``sigma_hat_zz(k) / sigma_hat_zz(0)`` at
  ``z = d/2`` against ``k d^(3/2)`` for several slab depths (one curve: the halo's lateral
  scale is ``d^(3/2)``). Right, the variance ``M2 = -sigma_hat''(0) / sigma_hat(0)`` over
  ``d^3`` against ``d`` (``p = 3, 10``; ``z = 10`` and ``d/2``), and the 6-fold ``a = 1``
  point's ``M2 / d^3`` for contrast (it falls like ``1/d``).
* ``eightfold_fast_mode.png``: the ``c = 32.8`` branch of the 8-fold ``j = 7`` member. Its
  phase speed ``-Im lambda / k`` and ``-Re lambda / k^2`` along the tracked branch against
  the constants ``c`` and ``D`` of its small-``k`` expansion, with ``SlowMode.k_valid``
  marked; the ``c = 1.097`` mode for comparison.
* ``eightfold_j7_stripes.png``: the ``j = 7`` kernel at ``d = 100`` (``log10 sigma_zz``) with
  the two down-going slow-mode directions and the bottom reflection
  ``x = c_top d + |c_bottom| (d - z)`` drawn; the surface intercepts at ``d = 50, 100, 200``.
* ``eightfold_j5_lobes.png``: ``sigma_zz`` profiles of the ``j = 5`` kernel at ``d = 100``
  with their negative lobes and the depth the negative-force slow mode predicts, and
  ``integral sigma_zz dx`` against depth.

and prints the numbers quoted in docs/physics.rst. Full size: about 6 minutes on the
project's 2-core machine (heavily shared: load average 10). ``--quick`` uses
``d = 25, 50`` and a looser tolerance (under a minute) to check that the script runs.
"""

from __future__ import annotations

import argparse
import time
import warnings
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import fixedpoints as fx  # noqa: E402
from fixedpoints.linear import transport  # noqa: E402
from response import kernel, slow_modes, solve_wavenumbers  # noqa: E402
from response.bvp.loads import make_load  # noqa: E402
from response.kernels.plot import heatmap  # noqa: E402


def spectrum_ratio(fp: fx.FixedPoint, depth: float, z: list[float], k: np.ndarray) -> np.ndarray:
    """``sigma_hat_zz(k, z) / sigma_hat_zz(0, z)`` (needle, point footprint), shape (nk, nz)."""
    T = transport(fp)
    load = make_load(T, "needle", w0=0.0)
    W = solve_wavenumbers(T, load, np.concatenate([[0.0], k]), np.asarray(z, float), depth)
    return (W.sigma_zz[1:] / W.sigma_zz[0]).real


def second_moment(fp: fx.FixedPoint, depth: float, z: list[float]) -> np.ndarray:
    """Variance ``M2 = integral x^2 sigma_zz dx / integral sigma_zz dx`` from the curvature at 0."""
    k = 0.01 / depth**1.5
    return 2.0 * (1.0 - spectrum_ratio(fp, depth, z, np.array([k]))[0]) / k**2


def halo_figure(out: Path, depths: list[float]) -> None:
    iso = fx.isotropic(2, 10.0, tol=1e-4)
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 4))
    u = np.geomspace(0.03, 60.0, 40)
    print("isotropic halo: variance M2 / d^3 (z = 10, d/2), p = 3 and 10; 6-fold a = 1: M2 / d^2")
    for d in depths:
        r = spectrum_ratio(iso, d, [d / 2], u / d**1.5)[:, 0]
        ax.semilogx(u, r, label=f"d = {d:g}")
    ax.set_xlabel(r"$k\, d^{3/2}$")
    ax.set_ylabel(r"$\hat\sigma_{zz}(k, d/2) / \hat\sigma_{zz}(0)$")
    ax.set_title("8-fold isotropic, p = 10: one curve in $k d^{3/2}$")
    ax.legend(fontsize=8)
    for p, marker in ((3.0, "s"), (10.0, "o")):
        fp = fx.isotropic(2, p, tol=1e-4)
        m = (
            np.array([second_moment(fp, d, [10.0, d / 2]) for d in depths])
            / np.array(depths)[:, None] ** 3
        )
        label = f"isotropic p = {p:g}"
        bx.semilogx(depths, m[:, 1], marker, ls="-", label=label + ", z = d/2")
        bx.semilogx(depths, m[:, 0], marker, ls=":", mfc="none", label=label + ", z = 10")
        for d, row in zip(depths, m, strict=True):
            print(f"  p = {p:g}  d = {d:6g}  M2/d^3 = {row[0]:.4f} (z = 10)  {row[1]:.4f} (d/2)")
    six = np.array([second_moment(fx.sixfold(1.0), d, [d / 2])[0] / d**2 for d in depths])
    print("  6-fold a = 1: M2/d^2 =", " ".join(f"{v:.4f}" for v in six))
    bx.semilogx(depths, six / np.array(depths), "^-", label=r"6-fold a = 1 ($M_2 \propto d^2$)")
    bx.set_xticks(depths, [f"{d:g}" for d in depths])
    bx.minorticks_off()
    bx.set_xlabel("slab depth d")
    bx.set_ylabel(r"$M_2 / d^3$")
    bx.set_ylim(0.0, 0.32)
    bx.set_title(r"variance $M_2 = \int x^2 \sigma_{zz} dx$, per unit force")
    bx.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "eightfold_halo.png", dpi=110)
    plt.close(fig)


def fast_mode_figure(out: Path) -> None:
    fp = fx.anisotropic(2, 7, 10.0, tol=1e-4)
    S = slow_modes(fp, k_min=1e-6, k_max=1e-1, n_k=26)
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 4))
    print("8-fold j = 7 top-controlled slow modes: c, D, k_valid (10 %)")
    for m in S.top:
        k, lam = np.array(m.k), np.array(m.eigenvalues)
        line = ax.loglog(k, -lam.imag / k, label=f"c = {m.c:.4g}")[0]
        ax.axhline(m.c, color=line.get_color(), ls=":", lw=1)
        bx.loglog(k, -lam.real / k**2, color=line.get_color(), label=f"D = {m.D:.4g}")
        bx.axhline(m.D, color=line.get_color(), ls=":", lw=1)
        for a in (ax, bx):
            a.axvline(m.k_valid, color=line.get_color(), ls="--", lw=1)
        print(f"  c = {m.c:.5g}  D = {m.D:.5g}  k_valid = {m.k_valid:.3g}")
    ax.axhline(np.tan(np.radians(67.5)), color="k", lw=0.8)
    ax.text(2e-6, 2.7, r"steepest chain, $\tan 67.5^\circ$", fontsize=8)
    ax.set_xlabel("k")
    ax.set_ylabel(r"$-\mathrm{Im}\,\lambda / k$ (phase speed)")
    ax.set_title("j = 7: tracked branches (solid), expansion (dotted), k_valid (dashed)")
    ax.title.set_fontsize(9)
    bx.set_xlabel("k")
    bx.set_ylabel(r"$-\mathrm{Re}\,\lambda / k^2$")
    bx.set_title("rise below k ~ 5e-5: the zero-eigenvalue floor (~1e-9)", fontsize=9)
    ax.legend(fontsize=8)
    bx.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "eightfold_fast_mode.png", dpi=110)
    plt.close(fig)


def stripe_intercept(K, x_min: float) -> float:
    """Largest local maximum of the shallowest profile beyond ``x_min``."""
    p = K.sigma_zz[0]
    inner = (p[1:-1] > p[:-2]) & (p[1:-1] > p[2:]) & (K.x[1:-1] > x_min)
    i = np.flatnonzero(inner)
    return float(K.x[1:-1][i[np.argmax(p[1:-1][i])]])


def stripes_figure(out: Path, depths: list[float], tol: float) -> None:
    fp = fx.anisotropic(2, 7, 10.0, tol=1e-4)
    c_top, c_bottom = 1.0969, 1.1886  # one sub-network's pair; the other has them swapped
    print("8-fold j = 7: second stripe at the surface (z = d/50) against (c_top + |c_bottom|) d")
    main = depths[len(depths) // 2]
    for d in depths:
        z = np.linspace(d / 50, d, 50) if d == main else [d / 50]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            K = kernel(fp, d, z=z, tol=tol)
        xs = stripe_intercept(K, 0.5 * d)
        print(f"  d = {d:g}: x_s = {xs:.1f}, (c_top + |c_bottom|) d = {(c_top + c_bottom) * d:.1f}")
        if d == main:
            Kmain = K
    fig, ax = plt.subplots(figsize=(7, 4.5))
    d = main
    heatmap(Kmain.x, Kmain.z, Kmain.sigma_zz, ax=ax, xlim=4.5 * d, floor=1e-4, title=fp.label)
    ax.set_xlim(-0.5 * d, 4.5 * d)
    zz = np.linspace(0, d, 50)
    for c in (c_top, c_bottom):
        ax.plot(c * zz, zz, "w--", lw=0.8)
        ax.plot(c * d + (c_top + c_bottom - c) * (d - zz), zz, "w:", lw=1.0)
    ax.text(0.3 * d, 0.15 * d, "down: c = 1.097, 1.189", color="w", fontsize=8)
    ax.text(1.7 * d, 0.4 * d, "bottom reflection:\nup at |c| = 1.189, 1.097", color="w", fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "eightfold_j7_stripes.png", dpi=110)
    plt.close(fig)


def lobes_figure(out: Path, d: float, tol: float) -> None:
    fp = fx.anisotropic(2, 5, 10.0, tol=1e-4)
    z = np.linspace(d / 25, d, 25)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        K = kernel(fp, d, z=z, tol=tol)
    dx = K.x[1] - K.x[0]
    force = K.sigma_zz.sum(axis=1) * dx
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 4), gridspec_kw={"width_ratios": [2, 1]})
    for i in np.linspace(0, z.size - 1, 4).astype(int):
        p = K.sigma_zz[i]
        ax.plot(K.x, p / p.max(), label=f"z = {z[i]:.0f}")
    ax.axhline(0, color="k", lw=0.6)
    # The lobe as the slow mode of negative force: its Gaussian's height over the main one's.
    lobe, main, _ = sorted(slow_modes(fp, window="given", extend=(2,)).top, key=lambda m: -m.c)
    depth = (lobe.sigma_zz.real / np.sqrt(lobe.D)) / (main.sigma_zz.real / np.sqrt(main.D))
    ax.axhline(depth, color="k", ls=":", lw=0.8)
    ax.text(-1.15 * d, depth - 0.06, f"slow mode c = {lobe.c:.3f}: {depth:.3f}", fontsize=8)
    ax.set_xlim(-1.2 * d, 1.2 * d)
    ax.set_xlabel("x")
    ax.set_ylabel(r"$\sigma_{zz} / \max \sigma_{zz}$")
    ax.set_title(fp.label + f", d = {d:g}")
    ax.legend(fontsize=8)
    bx.plot(z, force - 1.0, "o-")
    bx.set_xlabel("z")
    bx.set_ylabel(r"$\int \sigma_{zz} dx - 1$")
    bx.set_title("force per unit transmitted")
    fig.tight_layout()
    fig.savefig(out / "eightfold_j5_lobes.png", dpi=110)
    plt.close(fig)
    ratio = (K.sigma_zz.min(axis=1) / K.sigma_zz.max(axis=1)).min()
    print(f"8-fold j = 5, d = {d:g}: min/max of sigma_zz over depths {ratio:.3f} ", end="")
    print(f"(slow mode c = {lobe.c:.4f}, force {lobe.sigma_zz.real:.4f}: {depth:.3f}); ", end="")
    print(f"|integral sigma_zz dx - 1| <= {np.max(np.abs(force - 1)):.1e} at every depth")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    default_out = Path(__file__).resolve().parents[1] / "docs" / "figures"
    ap.add_argument("--out", type=Path, default=default_out)
    ap.add_argument("--quick", action="store_true", help="small slabs, loose tolerance")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    if args.quick:
        halo_figure(args.out, [25.0, 50.0])
        stripes_figure(args.out, [25.0, 50.0], tol=1e-3)
        lobes_figure(args.out, 25.0, tol=1e-3)
    else:
        halo_figure(args.out, [25.0, 50.0, 100.0, 200.0, 400.0, 800.0])
        fast_mode_figure(args.out)
        stripes_figure(args.out, [50.0, 100.0, 200.0], tol=1e-4)
        lobes_figure(args.out, 100.0, tol=1e-4)
    print(f"run time {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
