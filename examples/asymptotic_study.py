"""The continuum limit at asymptotic depth: the 4N-fold families as N grows, weak-chain cutoff.

Is hyperbolic response an artifact of discrete directions? This study answers at
the depth where the answer is asymptotic (the far field, ``z = 1e3 .. 1e5``),
with the weak-chain cutoff ``f_min`` as physics (the weak end of every window is
set by it, :mod:`fixedpoints.cutoff`), on the public API only
(:func:`response.sweep` with ``quantities=("modes", "far_field")``):

* ``N = 2 .. 10`` (the ``4N``-fold models);
* families ``j = 1`` and ``j = 2`` at the stress ratios
  ``K = sigma_xx / sigma_zz`` of :data:`K_GRID` (the members to compare across
  ``N``, :func:`fixedpoints.matching.stress_ratio_member`; a ``K`` below the
  lowest one a family reaches at that ``N`` is an *inadmissible* case with the
  range in its reason: ``j = 1`` reaches down to ``K = 0.17, 0.072, 0.040,
  0.025, 0.100, 0.025, 0.0097, 0.0077, 0.0062`` at ``N = 2 .. 10``, ``j = 2``
  (no member at ``N = 2``) to ``0.072, 0.040, 0.025, 0.017, 0.013, 0.0097,
  0.0077, 0.0062`` at ``N = 3 .. 10``, as
  :func:`fixedpoints.matching.stress_ratio_member` reports);
* the isotropic state (``j = 0``, ``K = 1`` only) and ``j = 3`` at the ``p`` of
  :data:`P_GRID` (normal-form members): ``j = 3`` has ``K >= 1`` wherever it is
  admissible and ``K = 1`` only at ``N = 6, 9``, so its ``K`` cannot follow the
  grid; each case records the ``K`` it has;
* cutoffs ``f_min = 1e-4, 1e-6, 1e-8`` (units of ``f0``) and ``none`` (the
  converged window of :func:`response.slow_modes`, capped at
  :data:`NONE_MAX_LEVELS` levels: a case the cap stops is *not converged*).

Each case is one JSON line of ``asymptotic.jsonl`` in the output folder, with
``N, j, K, cutoff, kind, n_peaks, width_exponent, converged`` (``n_peaks`` and
``width_exponent`` from the far field: the maxima of ``sigma_zz`` at
``z = 1e4``, the width law over ``z = 1e3 .. 1e5``), the member's ``p`` and
achieved ``K``, the top slow modes and the time. The sweeps' store
(``--store``, default ``<out>/asymptotic_store``) keeps every finished case,
so a killed run resumes, and the grid runs in parts (``--N``, ``--families``,
``--cutoffs``); the table ``asymptotic_table.md`` and the phase maps
``asymptotic_phase_<cutoff>.png`` are drawn from the jsonl at the end of
every run (``--report-only``: only that).

``--kernels`` validates the far field's peak count with full kernels at depth
1000 (:func:`response.sweep` with ``quantities=("modes", "kernel",
"far_field")``, ``depth=1000``, cutoff ``1e-4``) on the members ``--kernel-K``
(``j = 1, 2``; default 0.2, 0.5) and ``--kernel-p`` (isotropic, ``j = 3``; default 3, 10) for
``--kernel-N`` (default 2..6): ``asymptotic_kernels.jsonl`` records per case
the kernel's maxima at ``z = 1000`` and the far field's at ``z = 1000``, and
whether they agree.

``--dask ADDRESS`` runs the cases on a Dask cluster
(``distributed.Client(ADDRESS).get_executor()``) instead of ``--workers``
local processes.

Run times: see docs/physics.rst ("The continuum limit at asymptotic depth").
``--quick`` (one 8-fold ``j = 1`` member, one inadmissible ``K``, cutoff
``1e-4``) takes a few seconds.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from concurrent.futures import Executor, ProcessPoolExecutor
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402

from response import sweep  # noqa: E402
from response.sweeps.plot import KIND_COLOURS, phase_map  # noqa: E402

#: Family name: ``j`` and the swept parameter.
FAMILIES = {"iso": (0, "p"), "j1": (1, "K"), "j2": (2, "K"), "j3": (3, "p")}
#: Stress ratios of the ``j = 1, 2`` families (lowest reachable, j = 1: 0.17 at N = 2, 0.10 at
#: N = 6, 0.006 at N = 10; 0.05 is the low end that N = 4, 5, 7 .. 10 reach).
K_GRID = (0.05, 0.1, 0.2, 0.35, 0.5, 0.7, 0.9)
#: ``p`` of the isotropic state and of ``j = 3``, whose ``K`` does not follow a grid.
P_GRID = (2.0, 3.0, 10.0, 30.0, 100.0)
#: Weak-chain cutoffs ``f_min / f0``, in the order run: the cheapest, then the two ends of
#: the law of ``D`` against ``ln(f0 / f_min)``, then the middle; None: the converged window.
CUTOFFS = (1e-4, 1e-8, 1e-6, None)
#: Most levels of the converged window (``cutoff=None``): the 40-fold order is 20 per level.
NONE_MAX_LEVELS = 40
#: Kernel validation: depth and cutoff (members: ``--kernel-N``, ``--kernel-K``, ``--kernel-p``).
KERNEL_DEPTH = 1000.0
KERNEL_CUTOFF = 1e-4


def cutoff_name(cutoff: float | None) -> str:
    return "none" if cutoff is None else f"{cutoff:g}"


def case_key(family: str, N: int, value: float, cutoff: float | None) -> str:
    par = FAMILIES[family][1]
    return f"{family}-N{N}-{par}{value:g}-cut{cutoff_name(cutoff)}"


def _num(v) -> float | None:
    """A JSON number: NaN and inf as None."""
    v = float(v)
    return v if math.isfinite(v) else None


def _text(v) -> str:
    return str(v.values) if isinstance(v, xr.DataArray) else str(v)


def rows_of(ds: xr.Dataset, family: str, cutoff: float | None) -> list[dict]:
    """One JSON-ready row per case of a sweep of one family."""
    par = FAMILIES[family][1]
    rows = []
    for N in ds.N.values:
        for v in ds[par].values:
            c = ds.sel({"N": N, "j": FAMILIES[family][0], par: v})
            top = [
                {
                    "c": _num(c.c[m]),
                    "D": _num(c.D[m]),
                    "b": _num(c.b[m]),
                    "kind": _text(c.mode_kind[m]),
                    "converged": bool(c.mode_converged[m]),
                }
                for m in range(c.sizes["mode"])
                if _text(c.mode_side[m]) == "top"
            ]
            rows.append(
                {
                    "key": case_key(family, int(N), float(v), cutoff),
                    "family": family,
                    "N": int(N),
                    "j": FAMILIES[family][0],
                    "K": _num(v) if par == "K" else _num(c.stress_ratio),
                    "K_requested": _num(v) if par == "K" else None,
                    "p": _num(c.p) if par == "K" else _num(v),
                    "cutoff": cutoff,
                    "status": _text(c.status),
                    "reason": _text(c.reason),
                    "kind": _text(c.kind),
                    "n_peaks": int(c.ff_n_peaks),
                    "peak_x_over_z": [_num(x) for x in c.ff_peak_x_over_z.values if np.isfinite(x)],
                    "n_peaks_by_depth": [int(n) for n in c.ff_n_peaks_by_depth.values],
                    "width_exponent": _num(c.ff_width_exponent),
                    "width_exponent_error": _num(c.ff_width_exponent_error),
                    "converged": bool(c.converged),
                    "ff_ok": bool(c.ff_ok),
                    "ff_reason": _text(c.ff_reason),
                    "ff_transmitted": _num(c.ff_transmitted),
                    "K_achieved": _num(c.stress_ratio),
                    "n_modes": int(c.n_modes),
                    "n_top": int(c.n_top),
                    "window": [int(c.window_m_lo), int(c.window_m_hi)],
                    "top_modes": top,
                    "warnings": _text(c.warnings),
                    "seconds": _num(c.seconds),
                }
            )
    return rows


def load_rows(path: Path) -> dict[str, dict]:
    """The rows of a jsonl file by key (a later line supersedes an earlier one)."""
    if not path.is_file():
        return {}
    out = {}
    for line in path.read_text().splitlines():
        if line.strip():
            row = json.loads(line)
            out[row["key"]] = row
    return out


def append_rows(path: Path, rows: list[dict]) -> int:
    """Append the rows whose key is new or which differ from the key's latest row; return how many.

    A case recomputed after its store entry was removed (with changed code) supersedes its old
    row; a case read back from the store gives the same row and is not appended again.
    """
    have = load_rows(path)

    def same(a: dict, b: dict) -> bool:  # as written (NaN equal to NaN, tuples to lists)
        def text(r: dict) -> str:
            return json.dumps({**r, "seconds": None}, sort_keys=True)

        return text(a) == text(b)

    new = [r for r in rows if r["key"] not in have or not same(r, have[r["key"]])]
    with open(path, "a") as fh:
        for r in new:
            fh.write(json.dumps(r) + "\n")
    return len(new)


def run_grid(args, executor: Executor, out: Path) -> None:
    """Every (cutoff, family) sweep of the grid, each appended to the jsonl as it finishes."""
    path = out / "asymptotic.jsonl"
    for cutoff in args.cutoffs:
        for family in args.families:
            j, par = FAMILIES[family]
            values = args.K if par == "K" else args.p
            t0 = time.perf_counter()
            extra = {} if cutoff is not None else {"max_levels": NONE_MAX_LEVELS}
            ds = sweep(
                args.N,
                j,
                **{par: list(values)},
                quantities=("modes", "far_field"),
                cutoff=cutoff,
                executor=executor,
                store=args.store,
                progress=True,
                **extra,
            )
            n = append_rows(path, rows_of(ds, family, cutoff))
            print(
                f"{family} cutoff {cutoff_name(cutoff)}: {ds.attrs['n_cases']} cases "
                f"({ds.attrs['n_from_store']} from the store), {n} new rows, "
                f"{time.perf_counter() - t0:.1f} s",
                flush=True,
            )


def run_kernels(args, executor: Executor, out: Path) -> None:
    """The depth-1000 kernels against the far field's peak count at ``z = 1000``."""
    path = out / "asymptotic_kernels.jsonl"
    for family in args.families:
        j, par = FAMILIES[family]
        t0 = time.perf_counter()
        ds = sweep(
            args.kernel_N,
            j,
            **{par: list(args.kernel_K if par == "K" else args.kernel_p)},
            quantities=("modes", "kernel", "far_field"),
            depth=KERNEL_DEPTH,
            cutoff=KERNEL_CUTOFF,
            executor=executor,
            store=args.store,
            progress=True,
        )
        rows = []
        for row in rows_of(ds, family, KERNEL_CUTOFF):
            c = ds.sel({"N": row["N"], "j": j, par: row["K_requested"] or row["p"]})
            kernel_peaks = int(c.n_peaks)
            ff_peaks = row["n_peaks_by_depth"][0] if row["n_peaks_by_depth"] else -1
            computed = row["status"] == "ok" and row["ff_ok"] and kernel_peaks >= 0
            row.update(
                kernel_depth=KERNEL_DEPTH,
                kernel_n_peaks=kernel_peaks,
                kernel_peak_x_over_z=[_num(x) for x in c.peak_x_over_z.values if np.isfinite(x)],
                kernel_error=_num(c.kernel_error),
                kernel_converged=bool(c.kernel_converged),
                kernel_width_exponent=_num(c.width_exponent),
                kernel_transmitted=_num(c.transmitted),
                ff_n_peaks_at_kernel_depth=ff_peaks,
                agree=(kernel_peaks == ff_peaks) if computed else None,
            )
            rows.append(row)
        n = append_rows(path, rows)
        print(
            f"kernels {family}: {ds.attrs['n_cases']} cases, {n} new rows, "
            f"{time.perf_counter() - t0:.1f} s",
            flush=True,
        )


def _dataset(rows: list[dict], family: str) -> xr.Dataset:
    """The rows of one family and cutoff as the variables :func:`phase_map` draws."""
    j, par = FAMILIES[family]
    Ns = sorted({r["N"] for r in rows})
    vals = sorted({r["K_requested"] if par == "K" else r["p"] for r in rows})
    shape = (len(Ns), 1, len(vals))
    data = {
        "kind": np.full(shape, "", dtype=object),
        "status": np.full(shape, "not run", dtype=object),
        "converged": np.ones(shape, dtype=bool),
        "ff_ok": np.zeros(shape, dtype=bool),
        "ff_n_peaks": np.full(shape, -1, dtype=np.int32),
    }
    for r in rows:
        at = (Ns.index(r["N"]), 0, vals.index(r["K_requested"] if par == "K" else r["p"]))
        for name in data:
            data[name][at] = r["n_peaks" if name == "ff_n_peaks" else name]
    dims = ("N", "j", par)
    return xr.Dataset(
        {k: (dims, v) for k, v in data.items()},
        coords={"N": Ns, "j": [j], par: vals},
    )


def figures(rows: list[dict], out: Path) -> list[Path]:
    """One phase-map figure per cutoff: a panel per family, the kind as colour, peaks marked."""
    written = []
    for cutoff in CUTOFFS:
        name = cutoff_name(cutoff)
        sel = [r for r in rows if cutoff_name(r["cutoff"]) == name]
        fams = [f for f in FAMILIES if any(r["family"] == f for r in sel)]
        if not fams:
            continue
        fig = Figure(figsize=(max(4.2 * len(fams), 7.0), 4.8), layout="constrained")
        axes = fig.subplots(1, len(fams), squeeze=False)[0]
        for ax, fam in zip(axes, fams, strict=True):
            phase_map(_dataset([r for r in sel if r["family"] == fam], fam), FAMILIES[fam][0], ax)
            if FAMILIES[fam][1] == "p":
                ax.set_title(f"{ax.get_title()} (K not movable: swept p)", fontsize=9)
        what = "converged window" if cutoff is None else rf"cutoff $f_{{min}} = {name}\,f_0$"
        fig.suptitle(
            f"Far-field response type ({what})\ntext: maxima of $\\sigma_{{zz}}$ at $z = 10^4$, "
            "? = slow modes not converged",
            fontsize=10,
        )
        handles = [Patch(color=c, label=k) for k, c in KIND_COLOURS.items()]
        ncols = len(handles) if len(fams) > 1 else 3
        fig.legend(handles=handles, loc="outside lower center", ncols=ncols, fontsize=8)
        path = out / f"asymptotic_phase_{name}.png"
        fig.savefig(path, dpi=110)
        written.append(path)
    return written


def _fmt(v, digits: int = 3) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.{digits}g}"
    return str(v)


def table(rows: list[dict], kernels: list[dict]) -> str:
    """The markdown table of every case, then the kernel validation."""
    lines = [
        "# The continuum limit at asymptotic depth",
        "",
        "Written by examples/asymptotic_study.py from asymptotic.jsonl (far field at "
        "z = 1e3 .. 1e5 from the slow modes; peaks at z = 1e4). `?`: slow modes not "
        "converged between windows.",
        "",
        "| cutoff | family | N | K req. | K | p | status | kind | peaks | x/z | width exp. | "
        "top modes: c, D or b | s |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    order = {cutoff_name(c): i for i, c in enumerate((*LAW_CUTOFFS, None))}
    fam_order = list(FAMILIES)
    for r in sorted(
        rows,
        key=lambda r: (
            order[cutoff_name(r["cutoff"])],
            fam_order.index(r["family"]),
            r["N"],
            r["K_requested"] or r["p"] or 0.0,
        ),
    ):
        ok = r["status"] == "ok"
        kind = (r["kind"] + ("" if r["converged"] else "?")) if ok else r["status"]
        if ok and not r["ff_ok"]:
            peaks = "no far field: " + r["ff_reason"][:60]
        else:
            peaks = _fmt(r["n_peaks"]) if ok else r["reason"][:60]
        modes = "; ".join(
            f"{m['kind'][:4]} c={_fmt(m['c'])} "
            + (f"D={_fmt(m['D'])}" if m["kind"] == "hyperbolic" else f"b={_fmt(m['b'])}")
            + ("" if m["converged"] else "?")
            for m in r["top_modes"]
        )
        width = (
            "-"
            if r["width_exponent"] is None
            else f"{r['width_exponent']:.3f}±{_fmt(r['width_exponent_error'], 1)}"
        )
        lines.append(
            f"| {cutoff_name(r['cutoff'])} | {r['family']} | {r['N']} | {_fmt(r['K_requested'])} "
            f"| {_fmt(r['K_achieved'])} | {_fmt(r['p'])} | {r['status']} | {kind} | {peaks} | "
            f"{', '.join(f'{x:.3f}' for x in r['peak_x_over_z']) or '-'} | {width} | "
            f"{modes or '-'} | {_fmt(r['seconds'], 2)} |"
        )
    if kernels:
        lines += [
            "",
            f"## Kernels at depth {KERNEL_DEPTH:g} against the far field at z = {KERNEL_DEPTH:g}",
            "",
            "| family | N | K req. | p | kind | kernel peaks | far-field peaks | agree | "
            "kernel x/z | far-field x/z (z = 1e4) | kernel error |",
            "|---|---|---|---|---|---|---|---|---|---|---|",
        ]
        for r in sorted(kernels, key=lambda r: (fam_order.index(r["family"]), r["N"], r["key"])):
            lines.append(
                f"| {r['family']} | {r['N']} | {_fmt(r['K_requested'])} | {_fmt(r['p'])} | "
                f"{r['kind'] or r['status']} | {_fmt(r['kernel_n_peaks'])} | "
                f"{_fmt(r['ff_n_peaks_at_kernel_depth'])} | {_fmt(r['agree'])} | "
                f"{', '.join(f'{x:.3f}' for x in r['kernel_peak_x_over_z']) or '-'} | "
                f"{', '.join(f'{x:.3f}' for x in r['peak_x_over_z']) or '-'} | "
                f"{_fmt(r['kernel_error'], 2)} |"
            )
    return "\n".join(lines) + "\n"


def _member(r: dict) -> tuple:
    return (list(FAMILIES).index(r["family"]), r["N"], r["K_requested"] or r["p"])


def _cell(r: dict | None) -> str:
    """A case in one word: its kind (``?``: modes not converged) and far-field maxima."""
    if r is None:
        return "not run"
    if r["status"] != "ok":
        return r["status"]
    kind = r["kind"] + ("" if r["converged"] else "?")
    return f"{kind}, {r['n_peaks']} pk" if r["ff_ok"] else f"{kind}, no far field"


def kinds_table(rows: list[dict]) -> str:
    """Per member: the kind and far-field maxima at every cutoff, side by side."""
    by = {(_member(r), cutoff_name(r["cutoff"])): r for r in rows}
    members = sorted({_member(r) for r in rows})
    names = [cutoff_name(c) for c in (*LAW_CUTOFFS, None)]
    lines = [
        "## Kind and far-field maxima (z = 1e4) per member and cutoff",
        "",
        "| family | N | K or p | " + " | ".join(f"cutoff {n}" for n in names) + " |",
        "|---|---|---|" + "---|" * len(names),
    ]
    for m in members:
        fam = list(FAMILIES)[m[0]]
        cells = " | ".join(_cell(by.get((m, n))) for n in names)
        lines.append(f"| {fam} | {m[1]} | {m[2]:g} | {cells} |")
    return "\n".join(lines) + "\n"


#: Two top hyperbolic modes at neighbouring cutoffs are one mode when their ``c`` agree to this.
C_MATCH = 0.02
#: ``D`` has converged as ``f_min -> 0`` when it moves by less than this (relative) from
#: ``f_min = 1e-6`` to ``1e-8``.
D_RTOL = 1e-2
#: The cutoffs of the law of ``D`` against ``ln(f0 / f_min)``.
LAW_CUTOFFS = (1e-4, 1e-6, 1e-8)


def d_law(rows: list[dict]) -> list[dict]:
    """``D`` of each top hyperbolic mode against ``ln(f0 / f_min)`` at :data:`LAW_CUTOFFS`.

    A mode of the ``1e-4`` case is followed to the others by the nearest ``c`` within
    :data:`C_MATCH`, and kept where it is converged between windows at every cutoff. Its
    slopes ``dD / d ln(f0/f_min)`` on the two steps, and per weak level (``-dD / dm_lo``
    over the windows' weak ends, the levels ``f_m = xi^m >= f_min`` being integers:
    ``ln(f0/f_min) / ln xi`` levels up to rounding), say whether it converges (the last step
    below :data:`D_RTOL`) or grows (a law).
    """
    by = {(_member(r), cutoff_name(r["cutoff"])): r for r in rows}
    out = []
    for m in sorted({_member(r) for r in rows}):
        cases = [by.get((m, cutoff_name(c))) for c in LAW_CUTOFFS]
        if any(c is None or c["status"] != "ok" for c in cases):
            continue
        hyp = [[t for t in c["top_modes"] if t["kind"] == "hyperbolic"] for c in cases]
        for t in hyp[0]:
            chain = [t]
            for later in hyp[1:]:
                near = min(later, key=lambda u: abs(u["c"] - chain[-1]["c"]), default=None)
                if near is None or abs(near["c"] - chain[-1]["c"]) > C_MATCH:
                    break
                chain.append(near)
            if len(chain) < len(LAW_CUTOFFS) or t["c"] < -1e-12:
                continue  # followed at every cutoff; one of each mirror pair
            if not all(u["converged"] for u in chain):
                continue  # D of a mode the window does not converge is no law
            ell = [math.log(1 / c) for c in LAW_CUTOFFS]
            D = [u["D"] for u in chain]
            slopes = [(D[i + 1] - D[i]) / (ell[i + 1] - ell[i]) for i in range(len(D) - 1)]
            m_lo = [c["window"][0] for c in cases]
            per_level = [(D[i + 1] - D[i]) / (m_lo[i] - m_lo[i + 1]) for i in range(len(D) - 1)]
            converged = abs(D[-1] - D[-2]) <= D_RTOL * abs(D[-1])
            out.append(
                {
                    "family": list(FAMILIES)[m[0]],
                    "N": m[1],
                    "K_or_p": m[2],
                    "c": [u["c"] for u in chain],
                    "D": D,
                    "ln_f0_over_fmin": ell,
                    "slopes": slopes,
                    "m_lo": m_lo,
                    "slope_per_level": per_level,
                    "converged": converged,
                    "modes_converged": [u["converged"] for u in chain],
                }
            )
    return out


def law_table(law: list[dict]) -> str:
    lines = [
        "## D of the top hyperbolic modes against ln(f0/f_min), f_min = 1e-4, 1e-6, 1e-8",
        "",
        "| family | N | K or p | c (1e-4) | D (1e-4, 1e-6, 1e-8) | dD/dln(f0/f_min) "
        "(two steps) | per weak level | converges |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in law:
        lines.append(
            f"| {r['family']} | {r['N']} | {r['K_or_p']:g} | {r['c'][0]:.4g} | "
            f"{', '.join(f'{d:.4g}' for d in r['D'])} | "
            f"{', '.join(f'{v:.3g}' for v in r['slopes'])} | "
            f"{', '.join(f'{v:.3g}' for v in r['slope_per_level'])} | "
            f"{'yes' if r['converged'] else 'no'} |"
        )
    return "\n".join(lines) + "\n"


def report(out: Path) -> None:
    rows = list(load_rows(out / "asymptotic.jsonl").values())
    kernels = list(load_rows(out / "asymptotic_kernels.jsonl").values())
    law = d_law(rows)
    with open(out / "asymptotic_dlaw.jsonl", "w") as fh:
        for r in law:
            fh.write(json.dumps(r) + "\n")
    text = table(rows, kernels)
    (out / "asymptotic_table.md").write_text("\n".join([text, kinds_table(rows), law_table(law)]))
    for path in figures(rows, out):
        print(f"wrote {path}")
    print(f"wrote {out / 'asymptotic_table.md'} ({len(rows)} cases, {len(kernels)} kernels)")


def _floats(text: str) -> tuple[float, ...]:
    return tuple(float(v) for v in text.split(",") if v.strip())


def _cutoffs(text: str) -> tuple[float | None, ...]:
    return tuple(None if v.strip() == "none" else float(v) for v in text.split(",") if v.strip())


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="docs/directions", help="output folder [docs/directions]")
    ap.add_argument("--store", default=None, help="sweep store [<out>/asymptotic_store]")
    ap.add_argument("--N", default="2,3,4,5,6,7,8,9,10", help="comma-separated N [2..10]")
    ap.add_argument("--families", default="j1,j2,iso,j3", help="families [j1,j2,iso,j3]")
    ap.add_argument("--K", default=",".join(f"{k:g}" for k in K_GRID), help="K of j1, j2")
    ap.add_argument("--p", default=",".join(f"{p:g}" for p in P_GRID), help="p of iso, j3")
    ap.add_argument("--cutoffs", default="1e-4,1e-8,1e-6,none", help="f_min/f0, or none")
    ap.add_argument("--workers", type=int, default=2, help="local processes [2]")
    ap.add_argument("--dask", default=None, help="a Dask scheduler address instead of --workers")
    ap.add_argument("--kernels", action="store_true", help="only the depth-1000 kernel check")
    ap.add_argument("--kernel-N", default="2,3,4,5,6", help="N of the kernel check [2..6]")
    ap.add_argument("--kernel-K", default="0.2,0.5", help="K of j1, j2 in the kernel check")
    ap.add_argument("--kernel-p", default="3,10", help="p of iso, j3 in the kernel check")
    ap.add_argument("--report-only", action="store_true", help="only the table and figures")
    ap.add_argument("--quick", action="store_true", help="8-fold j = 1, K = 0.1 and 0.5, 1e-4")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    args.store = Path(args.store) if args.store else out / "asymptotic_store"
    args.N = [int(v) for v in args.N.split(",")]
    args.kernel_N = [int(v) for v in args.kernel_N.split(",")]
    args.families = [f.strip() for f in args.families.split(",")]
    bad = [f for f in args.families if f not in FAMILIES]
    if bad:
        ap.error(f"--families must be among {list(FAMILIES)}, got {bad}")
    args.K, args.p, args.cutoffs = _floats(args.K), _floats(args.p), _cutoffs(args.cutoffs)
    args.kernel_K, args.kernel_p = _floats(args.kernel_K), _floats(args.kernel_p)
    if args.quick:
        args.N, args.families, args.K, args.cutoffs, args.workers = (
            [2],
            ["j1"],
            (0.1, 0.5),
            (1e-4,),
            1,
        )
    t0 = time.perf_counter()
    if not args.report_only:
        if args.dask:
            from distributed import Client

            client = Client(args.dask)
            executor = client.get_executor()
        else:
            executor = ProcessPoolExecutor(max_workers=args.workers)
        try:
            (run_kernels if args.kernels else run_grid)(args, executor, out)
        finally:
            executor.shutdown()
    report(out)
    print(f"run time {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
