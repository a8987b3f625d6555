"""Is hyperbolic response an artifact of discrete directions? The 4N-fold families as N grows.

For the isotropic state and the ``j = 1, 2, 3`` families of the ``4N``-fold
models, ``N = 2 .. 10``, this script computes the slow modes (``c``, ``D`` or
the elliptic coefficient ``b``, kind, the power of ``k`` measured from the
eigenvalues, convergence in the window of strength levels), the law of ``D``
against the number of weak levels where a mode does not converge, and for
``N <= 6`` the kernel at depth 100 (peak count, directions ``x/z``, width
exponents). Members of a family are compared at equal stress ratio
``K = sigma_xx / sigma_zz`` (:func:`fixedpoints.matching.stress_ratio_member`);
the isotropic state at ``p = 3, 10, 30``, and ``j = 3``, whose ``K`` does not
move on fine stars, in its normal form at the same ``p``.

Every finished case is appended to ``study.jsonl`` in the output folder, so a
killed run resumes where it stopped; the table (``study_table.md``) and the
figures are written from that file at the end.

``--scan`` takes the cheap route instead (``scan.jsonl``, ``scan_table.md``,
``scan_vs_N.png``): per window (``tol = 1e-4`` and 10, 20 weak levels more)
the zero modes of ``M(0)`` from the ranks of its powers, the gap to the other
eigenvalues, and ``c``, ``D`` by degenerate perturbation theory.

Run times on the project's shared 2-core machine (under load): ``--scan`` for
``j = 1``, ``N = 2 .. 10``, about 5 minutes; the study of docs/findings.rst (``j = 1,
2`` at ``K = 0.5``, isotropic and ``j = 3`` at ``p = 10``, ``N = 2 .. 10``,
kernels for ``N <= 6``) about 40 minutes, a case taking 5 s to 4 minutes
(the 24-fold ``j = 1`` kernel); ``--quick`` (``N = 2, 3``, no kernels) about
two minutes, ``--scan --quick`` 20 seconds.
"""

from __future__ import annotations

import argparse
import json
import math
import time
import warnings
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import fixedpoints as fx  # noqa: E402
from fixedpoints.linear import transport  # noqa: E402
from fixedpoints.matching import stress_ratio, stress_ratio_member  # noqa: E402
from response import analyse_peaks, kernel, slow_modes  # noqa: E402
from response.modes import (  # noqa: E402
    k_ladder,
    perturbative_modes,
    spectral_gap,
    spectral_gaps,
)

KERNEL_DEPTH = 100.0
KERNEL_Z = tuple(np.geomspace(5.0, KERNEL_DEPTH, 10).round(3).tolist())
#: Weak levels added to the ``tol = 1e-4`` window by the cheap scan.
SCAN_EXTEND = (0, 10, 20)
#: Step in weak levels of the window law of a non-converged mode, and most steps.
LAW_STEP = 10
LAW_STEPS = 3


def cases(Ns: list[int], ratios, ps, families) -> list[dict]:
    """Every (family, N, parameter) of the study, in the order they are run."""
    out = []
    for N in Ns:
        for fam in families:
            params = ps if fam in ("iso", "j3") else ratios
            for v in params:
                out.append({"family": fam, "N": N, "param": float(v)})
    return out


def case_key(c: dict) -> str:
    return f"{c['family']}-N{c['N']}-{c['param']:g}"


def build(c: dict) -> fx.FixedPoint:
    """The fixed point of a case (ValueError when the member does not exist)."""
    N, v = c["N"], c["param"]
    if c["family"] == "iso":
        return fx.isotropic(N, v)
    if c["family"] == "j3":
        fp = fx.anisotropic(N, 3, v)
        if not fp.admissible:
            raise ValueError("; ".join(fp.issues))
        return fp
    j = int(c["family"][1:])
    return stress_ratio_member(N, j, v)


def _mode_row(m) -> dict:
    return {
        "c": m.c,
        "D": m.D,
        "b": m.b,
        "kind": m.kind,
        "side": m.side,
        "power": m.power,
        "converged": m.converged,
        "resolved": m.resolved,
        "c_windows": list(m.c_windows),
        "D_windows": list(m.D_windows),
        "b_windows": list(m.b_windows),
    }


def _clean(x):
    """JSON-safe: NaN and inf as None."""
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_clean(v) for v in x]
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, np.floating | np.integer):
        return _clean(x.item())
    return x


def window_law(fp: fx.FixedPoint, max_levels: int, ks: dict) -> dict:
    """``c``, ``D``, ``b`` of every top mode on the ``tol = 1e-4`` window, extended."""
    fp = fp.windowed(1e-4)
    n = fp.n_levels
    extend = list(range(LAW_STEP, max_levels - n + 1, LAW_STEP))[:LAW_STEPS]
    if not extend:
        return {}
    S = slow_modes(fp, window="given", extend=extend, **ks)
    return {
        "m_lo": [w[0] for w in S.windows],
        "modes": [_mode_row(m) for m in S.top],
    }


def window_spectrum(fp: fx.FixedPoint) -> dict:
    """Zero modes (ranks of powers of ``M(0)``) and the spectral gap of ``M(0)`` beyond them
    (:func:`response.modes.spectral_gap`) on the window of ``fp``."""
    nm = fx.neutral_manifold(fp)
    return {
        "window": [int(fp.m[0]), int(fp.m[-1])],
        "zero_modes": [b.zero_modes for b in nm.per_subnetwork],
        "kernel_dims": [list(b.kernel_dims) for b in nm.per_subnetwork],
        "margin": list(nm.margin),
        "gap": spectral_gap(fp),
    }


def scan_case(c: dict) -> dict:
    """The cheap route: per window (``tol = 1e-4``, then 10 and 20 weak levels more), the
    zero modes (ranks of powers of ``M(0)``), the gap, and ``c``, ``D`` by degenerate
    perturbation theory on ``ker M(0)`` (semisimple sub-networks; no ``k`` ladder, no fit)."""
    row = dict(c, key=case_key(c), status="ok", error="")
    t0 = time.perf_counter()
    try:
        base = build(c).windowed(1e-4)
    except ValueError as e:
        row.update(status="skipped", error=str(e))
        return row
    row["K"] = stress_ratio(base)
    row["windows"] = []
    for ext in SCAN_EXTEND:
        fp = base.with_window(int(base.m[0]) - ext, int(base.m[-1]))
        T = transport(fp)
        M0, M1, M2 = T.expansion()
        nm = fx.neutral_manifold(fp)
        subs = []
        for sub, nb, gap in zip(T.subnetworks, nm.per_subnetwork, spectral_gaps(fp), strict=True):
            ix = np.ix_(sub, sub)
            semisimple = nb.kernel_dims[0] == nb.zero_modes
            c_pt, D_pt = [], []
            if semisimple and nb.zero_modes:
                c_pt, D_pt = (
                    v.tolist() for v in perturbative_modes(M0[ix], M1[ix], M2[ix], nb.zero_modes)
                )
            subs.append(
                {
                    "zero_modes": nb.zero_modes,
                    "kernel_dims": list(nb.kernel_dims),
                    "gap": gap if math.isfinite(gap) else None,
                    "c_pt": c_pt,
                    "D_pt": D_pt,
                }
            )
        row["windows"].append(
            {"window": [int(fp.m[0]), int(fp.m[-1])], "margin": list(nm.margin), "subs": subs}
        )
    row["time"] = time.perf_counter() - t0
    return row


def run_case(c: dict, with_kernel: bool, law_levels: int) -> dict:
    row = dict(c, key=case_key(c), status="ok", error="", timings={})
    t0 = time.perf_counter()
    try:
        fp = build(c)
    except ValueError as e:
        row.update(status="skipped", error=str(e))
        return row
    row.update(K=stress_ratio(fp), x0=fp.params.get("x0", 0.0), p=fp.params["p"])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        base = fp.windowed(1e-4)
        extended = base.with_window(int(base.m[0]) - 10, int(base.m[-1]))
        row["spectrum"] = [window_spectrum(base), window_spectrum(extended)]
        row["timings"]["gap"] = time.perf_counter() - t0
        # The default ladder first: the gap can open as the window grows (N = 4: 3e-5 on
        # the tol = 1e-4 window, 0.1 ten levels deeper); scaled by the gap if it fails.
        row["ladder"] = k_ladder(math.inf)
        S = None
        try:
            S = slow_modes(fp, **row["ladder"])
        except ValueError:
            row["ladder"] = k_ladder(min(s["gap"] for s in row["spectrum"]))
            try:
                S = slow_modes(fp, **row["ladder"])
            except ValueError as e:
                # No separated slow subspace on any ladder: a result; the kernel still runs.
                row.update(status="error", error=f"slow modes: {e}")
        row["timings"]["slow_modes"] = time.perf_counter() - t0
        if S is not None:
            row["windows"] = [list(w) for w in S.windows]
            row["classification"] = S.classification
            row["converged"] = S.converged
            row["zero_modes"] = list(S.zero_modes)
            row["modes"] = [_mode_row(m) for m in S.top]
            row["bottom"] = [_mode_row(m) for m in S.modes if m.side == "bottom"]
        if S is not None and not S.converged and law_levels:
            t = time.perf_counter()
            try:
                row["window_law"] = window_law(fp, law_levels, row["ladder"])
            except ValueError as e:
                row["window_law"] = {"error": str(e)}
            row["timings"]["window_law"] = time.perf_counter() - t
        if with_kernel:
            t = time.perf_counter()
            try:
                K = kernel(fp, KERNEL_DEPTH, z=list(KERNEL_Z), tol=1e-4)
                pa = analyse_peaks(
                    K.x,
                    K.z,
                    K.sigma_zz,
                    symmetric=transport(fp).mirror.symmetric,
                    elliptic=S is not None and S.classification == "elliptic",
                    fit_from_depth=0.2 * KERNEL_DEPTH,
                )
                ex = pa.exponents
                deep = pa.tracks.peaks[-1]
                top = max(p.height for p in deep) if deep else 1.0
                row["kernel"] = {
                    "n_peaks": list(ex.n_peaks),
                    "n_peaks_deepest": ex.n_peaks_deepest,
                    "directions": [
                        p.position / KERNEL_DEPTH for p in deep if p.height >= 0.01 * top
                    ],
                    "width_exponents": [
                        (t.label, None if t.width is None else t.width.value)
                        for t in ex.tracks
                        if t.n_depths >= 3
                    ],
                    "width_exponent": ex.width_exponent,
                    "transmitted": K.transmitted,
                    "max_error": K.errors.largest(),
                }
            except Exception as e:  # noqa: BLE001 -- a failed kernel is recorded, not fatal
                row["kernel"] = {"error": f"{type(e).__name__}: {e}"}
            row["timings"]["kernel"] = time.perf_counter() - t
    row["timings"]["total"] = time.perf_counter() - t0
    return row


def load_rows(path: Path) -> dict[str, dict]:
    if not path.exists():
        return {}
    rows = {}
    for line in path.read_text().splitlines():
        if line.strip():
            r = json.loads(line)
            rows[r["key"]] = r
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="N = 2, 3, one member each, no kernels")
    ap.add_argument("--out", default="docs/directions", help="output folder [docs/directions]")
    ap.add_argument("--N", default="", help="comma-separated N (default 2..10)")
    ap.add_argument("--families", default="iso,j1,j2,j3", help="families [iso,j1,j2,j3]")
    ap.add_argument("--ratios", default="0.3,0.5,0.7", help="stress ratios K [0.3,0.5,0.7]")
    ap.add_argument("--ps", default="3,10,30", help="p of iso and j3 [3,10,30]")
    ap.add_argument("--kernel-max-N", type=int, default=6, help="kernels for N <= this [6]")
    ap.add_argument("--law-levels", type=int, default=64, help="most levels of a window law [64]")
    ap.add_argument("--report-only", action="store_true", help="only redraw table and figures")
    ap.add_argument(
        "--scan",
        action="store_true",
        help="the cheap route only: zero modes, gap and perturbation theory per window",
    )
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    stem = ("scan" if args.scan else "study") + ("-quick" if args.quick else "")
    store = out / f"{stem}.jsonl"
    if args.quick:
        todo = cases([2, 3], (0.5,), (10.0,), ["iso", "j1"])
        kmax, law = 0, 0
    else:
        Ns = [int(n) for n in args.N.split(",")] if args.N else list(range(2, 11))
        ratios = [float(v) for v in args.ratios.split(",")]
        ps = [float(v) for v in args.ps.split(",")]
        todo = cases(Ns, ratios, ps, args.families.split(","))
        kmax, law = args.kernel_max_N, args.law_levels
    done = load_rows(store)
    if not args.report_only:
        for c in todo:
            if case_key(c) in done:
                continue
            t = time.perf_counter()
            if args.scan:
                row = scan_case(c)
            else:
                row = run_case(c, with_kernel=c["N"] <= kmax, law_levels=law)
            row = _clean(row)
            done[row["key"]] = row
            with store.open("a") as f:
                f.write(json.dumps(_clean(row)) + "\n")
            print(
                f"{row['key']:16s} {row['status']:8s} {str(row.get('classification', '-')):18s} "
                f"{time.perf_counter() - t:7.1f} s",
                flush=True,
            )
    rows = [done[case_key(c)] for c in todo if case_key(c) in done]
    if args.scan:
        (out / f"{stem}_table.md").write_text(scan_table(rows))
        if not args.quick:
            scan_figure(rows, out)
        return 0
    (out / f"{stem}_table.md").write_text(table(rows))
    if not args.quick:
        figures(rows, out)
    return 0


def _fmt(v, flag: bool | None = None) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    s = f"{v:.4g}"
    return s if flag is None or flag else s + "?"


def _header(cells: str) -> str:
    """A Markdown table's header row and separator, from ``"a | b | c"``."""
    return f"| {cells} |\n" + "|---" * (cells.count("|") + 1) + "|\n"


def table(rows: list[dict]) -> str:
    """Markdown table: one line per case; ``?`` marks a value not converged in the window."""
    head = _header(
        "family | N | K or p | window | kind | top slow modes: c, D (hyperbolic) or b "
        "(elliptic), power | peaks at z=100 | directions x/z | width exp."
    )
    lines = []
    for r in rows:
        k = r.get("kernel") or {}
        dirs = ", ".join(f"{d:.3g}" for d in k.get("directions", []) if d >= -1e-9)
        wexp = _fmt(k.get("width_exponent"))
        kcells = f"{k.get('n_peaks_deepest', '-')} | {dirs or '-'} | {wexp}"
        if r["status"] != "ok":
            reason = r["error"][:90]
            lines.append(
                f"| {r['family']} | {r['N']} | {r['param']:g} | - | {r['status']} "
                f"| {reason} | {kcells} |"
            )
            continue
        modes = sorted(r["modes"], key=lambda m: m["c"] if m["c"] is not None else 0)
        right = [m for m in modes if (m["c"] or 0) >= -1e-9] or modes
        cells = []
        for m in right:
            rate = m["D"] if m["D"] is not None else m["b"]
            sym = "D" if m["D"] is not None else "b"
            cells.append(
                f"{m['kind'][:4]} c={_fmt(m['c'], m['converged'])} "
                f"{sym}={_fmt(rate, m['converged'])} k^{_fmt(m['power'])}"
            )
        win = r["windows"][0]
        lines.append(
            f"| {r['family']} | {r['N']} | {r['param']:g} | {win[0]}..{win[1]} | "
            f"{r['classification']}{'' if r['converged'] else '?'} | {'; '.join(cells)} | "
            f"{kcells} |"
        )
    return head + "\n".join(lines) + "\n"


def _hyperbolic_pt(sub: dict) -> list[tuple[float, float]]:
    """``(c, D)`` of the perturbative modes whose ``c`` is not degenerate (to 1e-3) with
    another's: a degenerate pair is elliptic-like, its ``D`` is no diffusion constant."""
    cs = sub["c_pt"]
    out = []
    for c, D in zip(cs, sub["D_pt"], strict=True):
        if D is None or not math.isfinite(D):
            continue
        if sum(abs(c - o) < 1e-3 for o in cs) == 1:
            out.append((c, D))
    return out


def scan_table(rows: list[dict]) -> str:
    """Markdown: per case and window, zero modes, gap and the non-degenerate ``(c, D)``."""
    lines = []
    for r in rows:
        if r["status"] != "ok":
            lines.append(
                f"| {r['family']} | {r['N']} | {r['param']:g} | - | {r['error'][:70]} | - | - | - |"
            )
            continue
        for w in r["windows"]:
            s0 = w["subs"][0]
            zm = ", ".join(f"{s['zero_modes']} {tuple(s['kernel_dims'])}" for s in w["subs"])
            gap = min(s["gap"] for s in w["subs"] if s["gap"] is not None)
            cd = ", ".join(f"{c:.4g}: {D:.4g}" for c, D in sorted(_hyperbolic_pt(s0))) or "-"
            lines.append(
                f"| {r['family']} | {r['N']} | {r['param']:g} | {w['window'][0]}..{w['window'][1]} "
                f"| {zm} | {w['margin'][0]:.1e} / {w['margin'][1]:.1e} | {gap:.3g} | {cd} |"
            )
    head = _header(
        "family | N | K or p | window | zero modes per sub-network (ker dims) | rank margin | "
        "gap | perturbative c: D (non-degenerate modes, one sub-network)"
    )
    return head + "\n".join(lines) + "\n"


def scan_figure(rows: list[dict], out: Path) -> None:
    """Zero modes, gap and perturbative ``D`` against ``N``, one line per window extension."""
    ok = [r for r in rows if r["status"] == "ok"]
    series = sorted({(r["family"], r["param"]) for r in ok})
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.5))
    styles = ("-", "--", ":")
    for si, (fam, v) in enumerate(series):
        rs = sorted((r for r in ok if (r["family"], r["param"]) == (fam, v)), key=lambda r: r["N"])
        col = f"C{si % 10}"
        for e, ls in enumerate(styles):
            Ns = [r["N"] for r in rs if len(r["windows"]) > e]
            ws = [r["windows"][e] for r in rs if len(r["windows"]) > e]
            lab = f"{fam} {'p' if fam in ('iso', 'j3') else 'K'}={v:g}, +{SCAN_EXTEND[e]} levels"
            axes[0].plot(
                Ns,
                [w["subs"][0]["zero_modes"] for w in ws],
                ls=ls,
                marker="o",
                color=col,
                label=lab,
            )
            gaps = [min(s["gap"] for s in w["subs"] if s["gap"] is not None) for w in ws]
            axes[1].plot(Ns, gaps, ls=ls, marker="o", color=col)
            for N, w in zip(Ns, ws, strict=True):
                for _c, D in _hyperbolic_pt(w["subs"][0]):
                    if D > 0:
                        axes[2].plot(N + 0.1 * (e - 1), D, marker="o", color=col, ls="")
    axes[0].set(xlabel="N (4N directions)", ylabel="zero modes of M(0) per sub-network")
    axes[1].set(
        xlabel="N (4N directions)", ylabel="gap: smallest other |lambda| of M(0)", yscale="log"
    )
    axes[2].set(
        xlabel="N (4N directions; offsets: +0, +10, +20 weak levels)",
        ylabel="D > 0 of non-degenerate modes (perturbation theory)",
        yscale="log",
    )
    axes[0].legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(out / "scan_vs_N.png", dpi=110)
    plt.close(fig)


def figures(rows: list[dict], out: Path) -> None:
    """``c``, ``D``/``b`` and peak count against ``N``; the window law of ``D``."""
    ok = [r for r in rows if r["status"] == "ok"]
    series = sorted({(r["family"], r["param"]) for r in ok})
    fig, axes = plt.subplots(1, 4, figsize=(19, 4.5))
    for fam, v in series:
        rs = sorted((r for r in ok if (r["family"], r["param"]) == (fam, v)), key=lambda r: r["N"])
        label = f"{fam} {'p' if fam in ('iso', 'j3') else 'K'}={v:g}"
        for r in rs:
            for m in r["modes"]:
                if m["c"] is None or m["c"] < -1e-9:
                    continue
                rate = m["D"] if m["D"] is not None else m["b"]
                mk = "o" if m["kind"] == "hyperbolic" else ("s" if m["kind"] == "elliptic" else "x")
                fill = "full" if m["converged"] else "none"
                col = f"C{series.index((fam, v)) % 10}"
                axes[0].plot(r["N"], m["c"], marker=mk, fillstyle=fill, color=col, ls="")
                if rate is not None and rate > 0:
                    axes[1].plot(r["N"], rate, marker=mk, fillstyle=fill, color=col, ls="")
        ks = [
            (r["N"], r["kernel"]["n_peaks_deepest"])
            for r in rs
            if "n_peaks_deepest" in r.get("kernel", {})
        ]
        if ks:
            axes[2].plot([n for n, _ in ks], [c for _, c in ks], marker="o", label=label)
        gaps = [(r["N"], r["spectrum"][0]["gap"]) for r in rs if r.get("spectrum")]
        if gaps:
            axes[3].plot([n for n, _ in gaps], [g for _, g in gaps], marker="o", label=label)
        axes[0].plot([], [], color=f"C{series.index((fam, v)) % 10}", label=label)
    axes[0].set(xlabel="N (4N directions)", ylabel="c = x/z of top slow modes (c >= 0)")
    axes[1].set(
        xlabel="N (4N directions)", ylabel="D (o, hyperbolic) or b (s, elliptic)", yscale="log"
    )
    axes[2].set(xlabel="N (4N directions)", ylabel="peaks at z = 100")
    axes[3].set(
        xlabel="N (4N directions)", ylabel="gap: smallest non-zero |lambda| of M(0)", yscale="log"
    )
    axes[0].legend(fontsize=6, ncol=2)
    axes[0].set_title("filled: converged in the window; open: not")
    fig.tight_layout()
    fig.savefig(out / "directions_vs_N.png", dpi=110)
    plt.close(fig)

    laws = [r for r in ok if r.get("window_law", {}).get("modes")]
    if laws:
        fig, ax = plt.subplots(figsize=(6, 4.5))
        for r in laws:
            law = r["window_law"]
            n_weak = [r["windows"][0][1] - lo + 1 for lo in law["m_lo"]]
            for m in law["modes"]:
                if m["c"] is None or m["c"] < -1e-9 or m["converged"]:
                    continue
                vals = m["D_windows"] if m["D"] is not None else m["b_windows"]
                ax.plot(n_weak, vals, marker=".", label=f"{r['key']} c={m['c']:.3g}")
        ax.set(xlabel="levels in the window", ylabel="D or b on that window")
        ax.legend(fontsize=6)
        fig.tight_layout()
        fig.savefig(out / "window_law.png", dpi=110)
        plt.close(fig)


if __name__ == "__main__":
    raise SystemExit(main())
