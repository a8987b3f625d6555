"""The nonlinear slab's default call against one plain Newton continuation, phase by phase.

Run from the repository root (about 2 minutes for the default cases on the
shared 2-core machine at load 8 to 10, most of it ``d = 400``)::

    python benchmarks/nonlinear_slab.py                          # BC1 at d = 100 and 400
    python benchmarks/nonlinear_slab.py --cases small --repeat 3  # the small cases, seconds each
    python benchmarks/nonlinear_slab.py --out new.jsonl          # also write the records
    python benchmarks/nonlinear_slab.py --compare old.jsonl      # differences from old records
    python benchmarks/nonlinear_slab.py --lu --cases "BC1 d=100" # natural vs COLAMD order

For each case :func:`fixedpoints.nonlinear_slab` runs with its defaults (both
window ends chosen and checked, relaxation, the mesh check; what the CLI and the
docs' tables run), and then the baseline: one plain Newton continuation
(:func:`fixedpoints.nonlinear.slab._continue` through ``_newton`` without a guess:
from the homogeneous start, plate data on a short slab, then depth, each step
Newton on the library's box scheme) on the mesh and the window the default call
ended with, at the same ``tol``; so both solve the same discrete equations to
the same residual, and the baseline's ``sigma_zz`` is printed against the
default's. The default call's times per phase come from its ``progress`` lines
(each follows the work it reports): the strong end's first solve on the mesh
with twice the spacing, Newton on the slab's mesh, the relaxation from rest (on the
mesh with twice the spacing), the smallest singular value, the mesh check (Newton's
solution on the mesh with twice the spacing, which the relaxation is compared with too;
from the first solve's, so nearly free) and the window check.

Printed: one row per case with the medians over ``--repeat`` runs of the
baseline's and the default's wall-clock seconds and CPU seconds
(``time.process_time``, this process only: steadier on the loaded machine),
their ratios (from medians of the same run), the LU factorisations of each,
and the load (``os.getloadavg``) before and after; then the phases of the
default's last run. ``--out`` writes one
JSON record per case (status, window, ``sigma_zz``, bulk, the checks' errors,
times); ``--compare`` reads such records (written by an older checkout, say)
and prints the relative differences of ``sigma_zz`` and the bulk parameters and
whether the statuses agree, and those of the window and mesh errors.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import statistics
import time
import warnings
from pathlib import Path

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import fixedpoints as fx  # noqa: E402
from fixedpoints.nonlinear import slab as _slab  # noqa: E402

#: name -> (model, top, bottom, depth); BC1 is ``preset("BC1")`` over a mirror bottom.
CASES = {
    "BC1 d=100": ("8-fold", "BC1", "mirror", 100.0),
    "BC1 d=400": ("8-fold", "BC1", "mirror", 400.0),
    "BC1 d=20": ("8-fold", "BC1", "mirror", 20.0),
    "BC2-equal d=20": ("8-fold", "BC2-equal", "mirror", 20.0),
    "6-fold d=20": ("6-fold", {0: 2.0, 1: 3.0}, None, 20.0),
}

GROUPS = {
    "default": ["BC1 d=100", "BC1 d=400"],
    "small": ["BC1 d=20", "BC2-equal d=20", "6-fold d=20"],
}

#: The bulk parameters compared between records.
PARAMETERS = ("a", "theta0", "p", "x0")


def _problem(name: str):
    model, top, bottom, depth = CASES[name]
    star = fx.sixfold_star() if model == "6-fold" else fx.fourfold_star(2)
    plate = fx.nonlinear.preset(top) if isinstance(top, str) else top
    return star, plate, bottom, depth


def _phase(line: str) -> str:
    """The phase a progress line reports: its prefix, without the window."""
    if line.startswith("relaxation"):
        return "relaxation" if line.startswith("relaxation:") else "(start of the relaxation)"
    if line.startswith("smallest singular value"):
        return "smallest singular value"
    if ": " not in line or not line.split(": ")[0].startswith(("strong end", "window", "mesh")):
        return "Newton on the slab's mesh"
    return re.sub(r", levels -?\d+\.\.-?\d+", "", line.split(": ")[0])


def _clocks() -> tuple[float, float]:
    return time.perf_counter(), time.process_time()


def default_call(name: str) -> tuple[tuple[float, float], dict, object]:
    """The default call: (wall, CPU) seconds, (wall, CPU) seconds per phase, the record."""
    star, top, bottom, depth = _problem(name)
    phases: dict[str, tuple[float, float]] = {}
    last = [_clocks()]

    def add(key: str) -> None:
        now = _clocks()
        old = phases.get(key, (0.0, 0.0))
        phases[key] = (old[0] + now[0] - last[0][0], old[1] + now[1] - last[0][1])
        last[0] = now

    start = _clocks()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", fx.SelectionWarning)
        r = fx.nonlinear_slab(star, depth, top, bottom, progress=lambda line: add(_phase(line)))
    end = _clocks()
    add("(after the last line)")
    return (end[0] - start[0], end[1] - start[1]), phases, r


def plain_continuation(name: str, r) -> tuple[tuple[float, float], int, float]:
    """One Newton continuation on the default's final mesh and window.

    Returns (wall, CPU) seconds, the LU factorisations and ``sigma_zz``.
    """
    star, top, bottom, depth = _problem(name)
    mesh = {"h_min": 0.05, "h_max": 0.5}
    plates = _slab._plates(star, top, bottom, r.m)
    start = _clocks()
    P, parts = _slab._newton(star, r.m, plates, depth, mesh, 1e-12)
    end = _clocks()
    seconds = (end[0] - start[0], end[1] - start[1])
    if not all(info.converged for _, info in parts):
        raise RuntimeError(f"{name}: the plain continuation did not converge")
    lus = sum(getattr(info, "factorisations", 0) for _, info in parts)
    return seconds, lus, float(star.stress(r.m, P[:1])[0][0])


def lu_orders(name: str, repeat: int) -> None:
    """SuperLU with the natural and the COLAMD column order on one Newton matrix of the case.

    The matrix: the slab's default window from the plates, the mesh with twice the
    default spacing, at the start state times a random factor in 0.5 .. 1.5.
    """
    import numpy as np
    import scipy.sparse.linalg as spla

    from fixedpoints.nonlinear.boxscheme import BoxProblem
    from fixedpoints.nonlinear.mesh import slab_mesh
    from fixedpoints.nonlinear.window import initial_window

    star, top, bottom, depth = _problem(name)
    m = initial_window(star, top, None, 1e-4)
    plates = _slab._plates(star, top, bottom, m)
    chains = next(c for c in _slab._components(star, m.size) if plates[0].ravel()[c].any())
    z = slab_mesh(depth, h_min=0.1, h_max=1.0)
    pr = BoxProblem(star, z, m.size, chains, *plates)
    rest = pr.pack(np.repeat(_slab._start(star, m, plates[0]).P[None], z.size, axis=0))
    J = pr.jacobian(rest * np.random.default_rng(0).uniform(0.5, 1.5, rest.size))
    for order in ("NATURAL", "COLAMD"):
        times, lu = [], None
        for _ in range(repeat):
            t0 = time.perf_counter()
            lu = spla.splu(J, permc_spec=order)
            times.append(time.perf_counter() - t0)
        print(
            f"{name}: {z.size} nodes, {pr.K} unknowns a node, {order}: "
            f"{statistics.median(times):.2f} s a factorisation (median of {repeat}), "
            f"L + U {lu.L.nnz + lu.U.nnz:.3g} entries"
        )


def record(name: str, r, seconds: float) -> dict:
    """What ``--out`` writes and ``--compare`` reads for one case."""
    c = r.convergence

    def number(v):
        return float(v) if math.isfinite(float(v)) else str(v)

    return {
        "case": name,
        "status": r.status,
        "window": [int(r.m[0]), int(r.m[-1])],
        "nodes": int(r.z.size),
        "sigma_zz": float(r.sigma_zz[0]),
        "bulk": {k: number(r.bulk[k]) for k in PARAMETERS if k in r.bulk},
        "bulk_family": r.bulk["family"],
        "mesh_error_sigma_zz": number(c.get("mesh_error_sigma_zz", math.nan)),
        "window_error_sigma_zz": number(c.get("window_error_sigma_zz", math.nan)),
        "methods_difference": number(c["methods_difference"]),
        "sigma_min": number(c["sigma_min"]),
        "newton_factorisations": c.get("newton_factorisations"),
        "relax_factorisations": c.get("relax_factorisations"),
        "seconds": round(seconds, 2),
    }


def compare(records: list[dict], old_path: Path) -> None:
    """Relative differences of ``sigma_zz`` and the bulk from the records in ``old_path``."""
    old = {rec["case"]: rec for rec in map(json.loads, old_path.read_text().splitlines())}
    print(f"\nagainst {old_path}:")
    print(
        "| case | status (old / new) | sigma_zz rel. diff | bulk rel. diff | sigma_min rel. diff "
        "| window error rel. diff | mesh error rel. diff |"
    )
    print("|---|---|---|---|---|---|---|")
    for rec in records:
        ref = old.get(rec["case"])
        if ref is None:
            continue
        ds = abs(rec["sigma_zz"] - ref["sigma_zz"]) / abs(ref["sigma_zz"])
        db = max(
            (
                abs(v - ref["bulk"][k]) / max(1.0, abs(ref["bulk"][k]))
                for k, v in rec["bulk"].items()
                if isinstance(v, float) and isinstance(ref["bulk"].get(k), float)
            ),
            default=0.0,
        )
        sm = abs(rec["sigma_min"] - ref["sigma_min"]) / abs(ref["sigma_min"])
        status = f"{ref['status']} / {rec['status']}"
        errors = [
            _relative(rec[key], ref[key])
            for key in ("window_error_sigma_zz", "mesh_error_sigma_zz")
        ]
        print(
            f"| {rec['case']} | {status} | {ds:.2g} | {db:.2g} | {sm:.2g} | "
            + " | ".join(f"{e:.2g}" for e in errors)
            + " |"
        )


def _relative(new: float | str, old: float | str) -> float:
    """``|new - old| / |old|`` of two recorded numbers (NaN where either is not finite)."""
    if isinstance(new, str) or isinstance(old, str):
        return 0.0 if new == old else math.nan
    return abs(new - old) / abs(old) if old else abs(new)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--cases", default="default", help="default, small, all, or a case name")
    parser.add_argument("--repeat", type=int, default=1, help="runs per case (medians)")
    parser.add_argument("--out", type=Path, help="JSON lines file for the records")
    parser.add_argument("--compare", type=Path, help="records to compare with")
    parser.add_argument("--no-baseline", action="store_true", help="the default call only")
    parser.add_argument("--lu", action="store_true", help="only time the LU column orders")
    args = parser.parse_args()
    names = (
        list(CASES)
        if args.cases == "all"
        else GROUPS.get(args.cases, [c.strip() for c in args.cases.split(",")])
    )
    if args.lu:
        for name in names:
            lu_orders(name, max(args.repeat, 3))
        return
    rows, records, phase_tables = [], [], {}
    for name in names:
        load0 = os.getloadavg()[0]
        plain, default = [], []
        for _ in range(args.repeat):
            seconds, phases, r = default_call(name)
            default.append(seconds)
            if not args.no_baseline:
                t, lus, s_zz = plain_continuation(name, r)
                plain.append(t)
        phase_tables[name] = phases
        records.append(record(name, r, statistics.median(w for w, _ in default)))
        c = r.convergence
        lus_default = (c.get("newton_factorisations") or 0) + (c.get("relax_factorisations") or 0)
        t_plain, c_plain = (
            (statistics.median(w for w, _ in plain), statistics.median(c for _, c in plain))
            if plain
            else (math.nan, math.nan)
        )
        t_default = statistics.median(w for w, _ in default)
        c_default = statistics.median(c for _, c in default)
        row = (
            f"| {name} | {r.z.size} | {r.m[0]}..{r.m[-1]} | {t_plain:.1f} ({c_plain:.1f}) | "
            f"{t_default:.1f} ({c_default:.1f}) | {t_default / t_plain:.2f} "
            f"({c_default / c_plain:.2f}) | "
            + (f"{lus} | " if plain else "- | ")
            + f"{lus_default} | {r.status} | "
            + (f"{abs(s_zz - r.sigma_zz[0]) / abs(r.sigma_zz[0]):.1e} | " if plain else "- | ")
            + f"{load0:.1f} / {os.getloadavg()[0]:.1f} |"
        )
        rows.append(row)
        print(row, flush=True)
    threads = os.environ["OPENBLAS_NUM_THREADS"]
    print(f"\nmedians of {args.repeat} run(s); OPENBLAS_NUM_THREADS={threads}")
    print(
        "| case | nodes | window | plain continuation s (CPU) | default call s (CPU) | "
        "ratio (CPU) | "
        "LUs plain | LUs default | status | sigma_zz plain vs default | load before / after |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    print("\n".join(rows))
    for name, phases in phase_tables.items():
        print(f"\n{name}, the default call's phases (last run):")
        for key, (wall, cpu) in phases.items():
            print(f"  {key:45s} {wall:7.1f} s wall {cpu:7.1f} s CPU")
    if args.out:
        args.out.write_text("".join(json.dumps(rec) + "\n" for rec in records))
    if args.compare:
        compare(records, args.compare)


if __name__ == "__main__":
    main()
