"""The slabs the docs quote, recomputed with the default window: which fixed point each selects.

For every case (the 8-fold BC1, BC2 and BC2-equal plates with mirror bottoms,
BC1 over an absorbing bottom, and the 6-fold top ``{0: 2, 1: 3}`` over an
absorbing bottom) at the depths the docs use, :func:`fixedpoints.nonlinear_slab`
with its default window (both ends chosen and checked) gives the status, the
window ``(m_lo, m_hi)``, ``sigma_zz``, the nearest fixed point in the bulk and
its distance, the window errors at the weak and the strong end, the mesh error
and the run time. One JSON record per slab goes to ``--out`` (default
``docs/selection/answers.jsonl``) as soon as it is computed, and a Markdown
table is printed at the end.

Usage::

    python examples/selection_answers.py                 # all cases (hours on 2 cores)
    python examples/selection_answers.py --quick         # small depths, a loose window
    python examples/selection_answers.py --cases BC2 --depths 100

``--quick`` solves each case at ``d = 4`` with ``window_tol = 1e-2`` and writes
``selection_answers_quick.jsonl`` unless ``--out`` is given.
"""

from __future__ import annotations

import argparse
import json
import math
import time
import warnings
from pathlib import Path

import fixedpoints as fx

#: The cases: name -> (model, top, bottom, depths), the depths of the docs' tables.
CASES = {
    "BC1": ("8-fold", "BC1", "mirror", (50.0, 100.0, 200.0, 400.0)),
    "BC2": ("8-fold", "BC2", "mirror", (50.0, 100.0, 200.0)),
    "BC2-equal": ("8-fold", "BC2-equal", "mirror", (50.0, 100.0, 200.0)),
    "BC1-absorbing": ("8-fold", "BC1", None, (20.0, 50.0, 100.0)),
    "6-fold {0: 2, 1: 3}": ("6-fold", {0: 2.0, 1: 3.0}, None, (20.0,)),
}

#: Bulk parameters reported per model.
PARAMETERS = {"6-fold": ("a", "theta0"), "8-fold": ("j", "p", "x0", "phase")}

ROOT = Path(__file__).resolve().parents[1]


def _number(value):
    """A JSON-safe number: NaN and infinities as strings."""
    if isinstance(value, bool):
        return value
    value = float(value)
    return value if math.isfinite(value) else str(value)


def solve(name: str, depth: float, args) -> dict:
    """One slab of case ``name`` at ``depth``: its record."""
    model, top, bottom, _ = CASES[name]
    star = fx.sixfold_star() if model == "6-fold" else fx.fourfold_star(2)
    plate = fx.nonlinear.preset(top) if isinstance(top, str) else top
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", fx.SelectionWarning)
        r = fx.nonlinear_slab(
            star,
            depth,
            plate,
            bottom,
            window_tol=args.window_tol,
            h_max=args.h_max,
            relax_check=not args.no_relax,
        )
    seconds = time.perf_counter() - t0
    c = r.convergence
    bulk = {k: _number(r.bulk[k]) for k in PARAMETERS[model] if k in r.bulk}
    return {
        "case": name,
        "top": top if isinstance(top, str) else {str(k): v for k, v in top.items()},
        "bottom": bottom or "absorbing",
        "depth": depth,
        "h_max": args.h_max,
        "window_tol": args.window_tol,
        "levels": [int(r.m[0]), int(r.m[-1])],
        "status": r.status,
        "sigma_zz": float(r.sigma_zz[0]),
        "bulk": {"family": r.bulk["family"], **bulk, "z": _number(r.bulk["z"])},
        "distance": _number(r.bulk["distance"]),
        "window_error_weak": _number(c.get("window_error_weak_sigma_zz", math.nan)),
        "window_error_strong": _number(c.get("window_error_strong_sigma_zz", math.nan)),
        "window_error_weak_bulk": {
            k: _number(v) for k, v in c.get("window_error_weak_bulk", {}).items()
        },
        "window_error_strong_bulk": {
            k: _number(v) for k, v in c.get("window_error_strong_bulk", {}).items()
        },
        "window_converged": c.get("window_converged"),
        "window_solves": c.get("window_solves", 0),
        "strong_end_share": _number(c.get("strong_end_share", math.nan)),
        "mesh_error": _number(c.get("mesh_error_sigma_zz", math.nan)),
        "mesh_error_bulk": {k: _number(v) for k, v in c.get("mesh_error_bulk", {}).items()},
        "methods_difference": _number(c["methods_difference"]),
        "sigma_min": _number(c["sigma_min"]),
        "newton_iterations": c["newton_iterations"],
        "seconds": round(seconds, 1),
        "messages": list(r.messages),
    }


def _member(rec: dict) -> str:
    b = rec["bulk"]
    if "a" in b:
        return f"a = {b['a']:.6g}, theta0 = {b['theta0']:.4g}"
    if b.get("j") == 0:
        return f"isotropic, p = {b['p']:.6g}"
    return f"j = {b['j']:g}, p = {b['p']:.5g}, x0 = {b['x0']:.4g}, phase = {b['phase']:.3g}"


def _cell(value) -> str:
    return value if isinstance(value, str) else f"{value:.2g}"


def table(records: list[dict]) -> str:
    """The records as a Markdown table."""
    head = (
        "| case | bottom | d | window | status | sigma_zz | nearest fixed point | distance "
        "| window error weak / strong | mesh error | time |"
    )
    rows = [head, "|" + "---|" * 11]
    for rec in records:
        rows.append(
            f"| {rec['case']} | {rec['bottom']} | {rec['depth']:g} | "
            f"{rec['levels'][0]}..{rec['levels'][1]} | {rec['status']} | "
            f"{rec['sigma_zz']:.7g} | {_member(rec)} | {_cell(rec['distance'])} | "
            f"{_cell(rec['window_error_weak'])} / {_cell(rec['window_error_strong'])} | "
            f"{_cell(rec['mesh_error'])} | {rec['seconds']:.0f} s |"
        )
    return "\n".join(rows)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="d = 4, window_tol = 1e-2")
    parser.add_argument("--cases", nargs="+", choices=sorted(CASES), help="default: all")
    parser.add_argument("--depths", type=float, nargs="+", help="default: the docs' depths")
    parser.add_argument("--h-max", type=float, default=1.0, help="bulk spacing (docs: 1)")
    parser.add_argument("--window-tol", type=float, help="default 1e-4 (quick: 1e-2)")
    parser.add_argument("--no-relax", action="store_true", help="Newton only")
    parser.add_argument("--out", type=Path, help="JSON lines file")
    args = parser.parse_args(argv)
    if args.window_tol is None:
        args.window_tol = 1e-2 if args.quick else 1e-4
    if args.out is None:
        args.out = (
            Path("selection_answers_quick.jsonl")
            if args.quick
            else ROOT / "docs" / "selection" / "answers.jsonl"
        )
    args.out.parent.mkdir(parents=True, exist_ok=True)
    records = []
    with args.out.open("w") as out:
        for name in args.cases or list(CASES):
            depths = args.depths or ((4.0,) if args.quick else CASES[name][3])
            for depth in depths:
                rec = solve(name, depth, args)
                records.append(rec)
                out.write(json.dumps(rec) + "\n")
                out.flush()
                print(
                    f"{name} d={depth:g}: {rec['status']}, m = {rec['levels'][0]}.."
                    f"{rec['levels'][1]}, sigma_zz = {rec['sigma_zz']:.7g}, {_member(rec)}, "
                    f"distance {_cell(rec['distance'])}, window error "
                    f"{_cell(rec['window_error_weak'])} / {_cell(rec['window_error_strong'])}, "
                    f"mesh error {_cell(rec['mesh_error'])}, {rec['seconds']:.0f} s",
                    flush=True,
                )
    print()
    print(table(records))
    print(f"\nwrote {len(records)} records to {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
