"""The response of the slab the plates make against the nearest homogeneous member's.

For each case (6-fold tops ``{0: 2, 1: 2}``, which selects ``a = 2``, and
``{0: 2, 1: 3}``, the case of docs/selection.rst, over an absorbing bottom; the 8-fold
BC1 and BC2-equal plates with mirror bottoms; BC1 over an absorbing bottom,
whose answer is ``"drifting"``) and depth ``d``, the slab is solved once
(:func:`fixedpoints.nonlinear_slab`, default window; cached under ``--cache``)
and two kernels of the same needle load (the real slab's top plate's, as an
array over the chains) are computed at the same depths ``z = d/nz .. d``:

* the real-slab kernel, about the slab's ``z``-dependent state
  (``selected_response(slab, kind="real")``);
* the homogeneous kernel of the fixed point nearest to the slab's bulk, on the
  slab's window, in a slab of the same depth and with the same bottom condition
  for the perturbation (zero on the upward chains for an absorbing bottom, the
  load's mirror image for a mirror one, as the real slab has); for a
  ``"drifting"`` slab no member is selected, and the closest one (the fit
  :attr:`~fixedpoints.nonlinear.NonlinearSlab.bulk` reports, at its distance)
  is taken anyway and marked ``near: false``.

Per depth ``z`` the record holds each kernel's peaks of ``sigma_zz(x, z)``
(positions, heights, Gaussian widths: :func:`response.peaks.find_peaks_at_depth`),
the largest difference of the two profiles relative to the homogeneous peak,
and per kernel the transmitted fraction and the error estimates. One JSON line
per (case, d, tol) goes to ``--out`` (default ``docs/realslab/comparison.jsonl``) as
soon as it is computed; a rerun skips what the file holds (resumable). Figures
``docs/realslab/<case>.png``: the profiles at three depths side by side, and the
peak positions and widths against ``z``.

Usage::

    python examples/realslab_comparison.py                          # d = 50, 100, 200
    python examples/realslab_comparison.py --depths 50,100 --cases BC1
    python examples/realslab_comparison.py --quick --out /tmp/q.jsonl   # d = 4, seconds
"""

from __future__ import annotations

import argparse
import json
import math
import pickle
import time
import warnings
from pathlib import Path

import numpy as np

import fixedpoints as fx
import response
from fixedpoints.linear import transport
from response.kernels.realslab import slab_load
from response.kernels.selected import selected_response
from response.peaks import find_peaks_at_depth

#: name -> (model, top, bottom).
CASES = {
    "6-fold-a2-absorbing": ("6-fold", {0: 2.0, 1: 2.0}, None),
    "6-fold-b23-absorbing": ("6-fold", {0: 2.0, 1: 3.0}, None),
    "BC1": ("8-fold", "BC1", "mirror"),
    "BC2-equal": ("8-fold", "BC2-equal", "mirror"),
    "BC1-absorbing": ("8-fold", "BC1", None),
}

ROOT = Path(__file__).resolve().parents[1]

#: Peaks below this fraction of a profile's largest are not reported.
PROMINENCE = 1e-2


def _number(value) -> float | str | None:
    """A JSON-safe number (NaN and infinities as strings)."""
    if value is None:
        return None
    value = float(value)
    return value if math.isfinite(value) else str(value)


def slab_of(name: str, depth: float, cache: Path, quick: bool) -> fx.nonlinear.NonlinearSlab:
    """The case's slab at ``depth``, solved once and kept in ``cache``."""
    model, top, bottom = CASES[name]
    path = cache / f"{name}-d{depth:g}{'-quick' if quick else ''}.pickle"
    if path.exists():
        with path.open("rb") as fh:
            return pickle.load(fh)
    star = fx.sixfold_star() if model == "6-fold" else fx.fourfold_star(2)
    plate = fx.nonlinear.preset(top) if isinstance(top, str) else top
    options = {"window_tol": 1e-2, "check": False, "relax_check": False} if quick else {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", fx.SelectionWarning)
        slab = fx.nonlinear_slab(star, depth, plate, bottom, **options)
    cache.mkdir(parents=True, exist_ok=True)
    with path.open("wb") as fh:
        pickle.dump(slab, fh)
    return slab


def closest_member(slab) -> tuple[fx.FixedPoint, bool]:
    """The fixed point nearest to the slab's bulk and whether the slab selects it.

    A ``"unique"`` slab's :meth:`bulk_fixed_point`; a ``"drifting"`` one's
    bulk is ``bulk["distance"]`` from every member, and the member of its fit
    (the same parameters ``bulk_fixed_point`` would use) is returned with False.
    """
    if slab.unique:
        return slab.bulk_fixed_point(), True
    b = slab.bulk
    if not slab.star.level_shift:
        return fx.sixfold(b["a"], b["theta0"]), False
    N = slab.star.n_dirs // 4
    if b["j"] == 0:
        return fx.isotropic(N, b["p"], s=slab.star.s), False
    j = int(b["j"])
    extra = {"phase": b["phase"]} if j < 2 * N else {}
    return fx.anisotropic(N, j, b["p"], x0=b["x0"], s=slab.star.s, **extra), False


def peaks(K, i: int) -> list[dict]:
    """The peaks of ``K.sigma_zz`` at depth index ``i`` (those above ``PROMINENCE``)."""
    found = find_peaks_at_depth(K.x, K.sigma_zz[i], rel_prominence=PROMINENCE, periodic=True)
    return [
        {"x": p.position, "height": p.height, "width": p.width, "width_error": p.width_error}
        for p in found
    ]


def compare(name: str, depth: float, args) -> dict:
    """The record of one case at one depth."""
    t0 = time.perf_counter()
    slab = slab_of(name, depth, Path(args.cache), args.quick)
    solve_s = time.perf_counter() - t0
    z = np.linspace(depth / args.nz, depth, args.nz)
    # One load for both: the real slab's needle (at the top plate's most stress-carrying
    # level) as an array over (n_dirs, n_levels); the bottom's perturbation is the
    # slab's (zero for an absorbing bottom, the load's mirror image for a mirror one).
    problem = slab_load(slab, "needle")
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        real = selected_response(slab, z=z, kind="real", load=problem.g_top, tol=args.tol).kernel
    real_s = time.perf_counter() - t0
    fp, near = closest_member(slab)
    options = {}
    if slab.star.level_shift:
        fp = fp.with_window(int(slab.m[0]), int(slab.m[-1]))
        options["window"] = "given"
    T = transport(fp, "conservative" if slab.star.level_shift else "truncate")
    if problem.g_bottom.any():
        options["g_bottom"] = problem.g_bottom.ravel()[T.active[T.up]]
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught_h:
        warnings.simplefilter("always")
        hom = response.kernel(fp, depth, z, problem.g_top, tol=args.tol, **options)
    hom_s = time.perf_counter() - t0
    rows = []
    for i, zz in enumerate(z.tolist()):
        h = on_grid(real.x, hom, i)
        peak = float(np.abs(h).max())
        rows.append(
            {
                "z": zz,
                "real": peaks(real, i),
                "homogeneous": peaks(hom, i),
                "difference": float(np.abs(real.sigma_zz[i] - h).max() / peak),
            }
        )
    return {
        "case": name,
        "depth": depth,
        "quick": args.quick,
        "tol": args.tol,
        "nz": args.nz,
        "status": slab.status,
        "distance": _number(slab.bulk.get("distance")),
        "window": [int(slab.m[0]), int(slab.m[-1])],
        "member": fp.label,
        "near": near,
        "load": {"level": real.load.level, "mirrored_bottom": bool(problem.g_bottom.any())},
        "transmitted": {"real": float(real.transmitted), "homogeneous": float(hom.transmitted)},
        "errors": {
            "real": {k: _number(v) for k, v in real.errors.to_dict().items()},
            "homogeneous": {k: _number(v) for k, v in hom.errors.to_dict().items()},
        },
        "refine": real.settings.refine,
        "extrapolated": real.settings.extrapolated,
        "periods": {"real": float(real.period), "homogeneous": float(hom.period)},
        "n_k": {"real": real.settings.n_k_solved, "homogeneous": hom.settings.n_k_solved},
        "seconds": {"slab": solve_s, "real": real_s, "homogeneous": hom_s},
        "warnings": sorted({str(w.message)[:200] for w in [*caught, *caught_h]}),
        "rows": rows,
        "profiles": {
            "x": real.x[:: args.stride].tolist(),
            "z": [float(z[i]) for i in _shown(z.size)],
            "real": [real.sigma_zz[i, :: args.stride].tolist() for i in _shown(z.size)],
            "homogeneous": [
                on_grid(real.x, hom, i)[:: args.stride].tolist() for i in _shown(z.size)
            ],
        },
    }


def on_grid(x: np.ndarray, K, i: int) -> np.ndarray:
    """``K.sigma_zz`` at depth index ``i`` on the points ``x``: linear between its samples
    and zero beyond its period (no periodic images, which a shorter period would wrap in)."""
    return np.interp(x, K.x, K.sigma_zz[i], left=0.0, right=0.0)


def _shown(n: int) -> list[int]:
    """Indices of the three depths the figures show: the shallowest, the middle, the deepest."""
    return sorted({0, n // 2, n - 1})


def figure(name: str, records: list[dict], folder: Path) -> Path:
    """Side by side: profiles at three depths of the deepest slab; peaks against z."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax0, ax1, ax2) = plt.subplots(1, 3, figsize=(15, 4.5))
    deepest = max(records, key=lambda r: r["depth"])
    prof = deepest["profiles"]
    x = np.array(prof["x"])
    for j, zz in enumerate(prof["z"]):
        (line,) = ax0.plot(x, prof["real"][j], label=f"real slab, z = {zz:g}")
        ax0.plot(x, prof["homogeneous"][j], "--", color=line.get_color(), label="homogeneous")
    span = max(abs(p["x"]) + 4 * p["width"] for row in deepest["rows"] for p in row["real"])
    ax0.set_xlim(-span, span)
    ax0.set_xlabel("x / lambda")
    ax0.set_ylabel("sigma_zz(x, z) per unit transmitted force")
    ax0.set_title(
        f"{name}, d = {deepest['depth']:g}: real (solid), homogeneous (dashed)", fontsize="small"
    )
    ax0.legend(fontsize="x-small")
    for r in sorted(records, key=lambda r: r["depth"]):
        for kind, style in (("real", "o-"), ("homogeneous", "x--")):
            zs, xs, ws = [], [], []
            for row in r["rows"]:
                for p in row[kind]:
                    if p["x"] >= 0:  # the profiles are mirror images in the 8-fold mirror cases
                        zs.append(row["z"])
                        xs.append(p["x"])
                        ws.append(p["width"])
            lab = f"{kind}, d = {r['depth']:g}"
            ax1.plot(zs, xs, style, ms=3, lw=0.8, label=lab)
            ax2.plot(zs, ws, style, ms=3, lw=0.8, label=lab)
    ax1.set_xlabel("z / lambda")
    ax1.set_ylabel("peak position x >= 0 / lambda")
    ax2.set_xlabel("z / lambda")
    ax2.set_ylabel("peak width (Gaussian sigma) / lambda")
    for ax in (ax1, ax2):
        ax.legend(fontsize="x-small")
    fig.tight_layout()
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{name}.png"
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", default=",".join(CASES), help="comma-separated case names")
    parser.add_argument("--depths", default="50,100,200", help="comma-separated slab depths")
    parser.add_argument("--nz", type=int, default=10, help="depths d/nz .. d per kernel")
    parser.add_argument("--tol", type=float, default=1e-4, help="kernel tolerance")
    parser.add_argument("--stride", type=int, default=4, help="x stride of the stored profiles")
    parser.add_argument("--out", default=str(ROOT / "docs/realslab/comparison.jsonl"))
    parser.add_argument("--figures", default=str(ROOT / "docs/realslab"))
    parser.add_argument("--cache", default=str(ROOT / ".cache/realslab"), help="slab cache")
    parser.add_argument("--quick", action="store_true", help="d = 4, nz = 3, tol = 1e-2")
    args = parser.parse_args()
    cases = [c.strip() for c in args.cases.split(",") if c.strip()]
    unknown = [c for c in cases if c not in CASES]
    if unknown:
        parser.error(f"unknown cases {unknown}; known: {list(CASES)}")
    depths = [float(d) for d in args.depths.split(",")]
    if args.quick:
        depths, args.nz, args.tol = [4.0], 3, 1e-2
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    done = {}
    if out.exists():
        for line in out.read_text().splitlines():
            r = json.loads(line)
            done[(r["case"], r["depth"], r["quick"], r["tol"])] = r
    for name in cases:
        for d in depths:
            if (name, d, args.quick, args.tol) in done:
                continue
            r = compare(name, d, args)
            done[(name, d, args.quick, args.tol)] = r
            with out.open("a") as fh:
                fh.write(json.dumps(r) + "\n")
            worst = max(row["difference"] for row in r["rows"] if row["difference"] is not None)
            print(
                f"{name} d={d:g}: {r['status']}, member {r['member']} (near {r['near']}), "
                f"transmitted real {r['transmitted']['real']:.4f} homogeneous "
                f"{r['transmitted']['homogeneous']:.4f}, largest profile difference "
                f"{worst:.3g} of the peak, {r['seconds']}",
                flush=True,
            )
        best: dict[float, dict] = {}  # per depth the record at the smallest tol
        for (c, d, q, t), r in done.items():
            if c == name and q == args.quick and (d not in best or t < best[d]["tol"]):
                best[d] = r
        mine = list(best.values())
        if mine:
            print(f"figure {figure(name, mine, Path(args.figures))}")


if __name__ == "__main__":
    main()
