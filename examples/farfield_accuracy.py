"""How close the far field of the slow modes is to the full kernel, family by family.

For every admissible family of the default report (``default_families()``, or
those whose keys ``--families`` lists) and each depth
``z`` asked for, the kernel of a slab of depth ``z`` at ``z`` (``response.kernel``,
its defaults: ``tol = 1e-4``, ``w0 = 1``) is compared with
``far_field(fp, z, x=K.x, modes=slow_modes(fp))`` on the kernel's x grid:
``error = max_x |far - kernel| / max_x |kernel|``, and the transmitted fractions
of both. One JSON line per (family, z) is appended to the record as soon as it is
computed, so an interrupted run keeps what it measured.

Usage: ``python examples/farfield_accuracy.py [--out OUT.jsonl] [--families K1,K2]
[z ...]`` (default ``docs/directions/farfield_accuracy.jsonl``, every family,
``z = 100 300 1000``); ``--table`` prints the record's table of docs/numerics.rst.
The record there was made by ``--families`` of the 6-fold ones at ``z = 100 300
1000 3000`` and of every other at ``z = 100 300``.
"""

from __future__ import annotations

import argparse
import json
import math
import time
import warnings
from pathlib import Path

import numpy as np

from response import far_field, kernel, slow_modes
from response.report.catalogue import default_families


def table(record: Path) -> str:
    """The record as the rst table of docs/numerics.rst ("The far field"), families in the
    default report's order; "within 1 %" is the first depth measured within 1 %, else an
    extrapolation by the last two depths' power (where the slab transmits what the half
    space does, or its excess over it decays), else why not."""
    rows = [json.loads(line) for line in record.read_text().splitlines() if line.strip()]
    by: dict[str, list[dict]] = {}
    for r in rows:
        by.setdefault(r["family"], []).append(r)
    order = [spec.key for spec in default_families() if spec.key in by]

    def pct(v: float) -> str:
        return f"{100 * v:.1f}" if v < 0.995 else f"{100 * v:.0f}"

    out = [
        ".. list-table:: Far field against the kernel of a slab of depth z at z, default "
        "families (error in % of the peak; n/m: not measured)",
        "   :header-rows: 1",
        "",
        "   * - member",
        "     - top modes",
        "     - z = 100",
        "     - 300",
        "     - 1000",
        "     - 3000",
        "     - transmitted, half space / slab (z = 300)",
        "     - within 1 %",
    ]
    for f in order:
        rs = {r["z"]: r for r in by[f] if "error" in r}
        zs = sorted(rs)
        first = by[f][0]
        kinds = ", ".join(first["kinds"]) + ("" if first["modes_converged"] else " (not converged)")
        cells = [pct(rs[z]["error"]) if z in rs else "n/m" for z in (100.0, 300.0, 1000.0, 3000.0)]
        r3 = rs.get(300.0, rs[zs[-1]])
        tr = f"{r3['far_transmitted']:.3g} / {r3['kernel_transmitted']:.3g}"
        gaps = [abs(rs[z]["far_transmitted"] - rs[z]["kernel_transmitted"]) for z in zs]
        # the slab's excess over the half space decays with depth where the two agree deep down
        same = gaps[-1] < 1e-9 or (len(gaps) > 1 and gaps[-1] < gaps[0] / 3)
        hit = [z for z in zs if rs[z]["error"] <= 0.01]
        if hit:
            w = f"from z = {hit[0]:g}"
        elif not same:
            w = "no: the half space is not the slab"
        elif len(zs) >= 3:
            e1, e2 = rs[zs[-2]]["error"], rs[zs[-1]]["error"]
            p = math.log(e1 / e2) / math.log(zs[-1] / zs[-2])
            if p < 0.1:
                w = f"no: the error stays at {pct(e2)} %"
            else:
                z1 = zs[-1] * (e2 / 0.01) ** (1 / p)
                w = f"about z = {float(f'{z1:.2g}'):g} (extrapolated as z^-{p:.2f})"
        else:
            w = f"not by z = {zs[-1]:g}"
        out += [f"   * - {first['label']}", f"     - {kinds}"]
        out += [f"     - {c}" for c in cells] + [f"     - {tr}", f"     - {w}"]
    return "\n".join(out)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="docs/directions/farfield_accuracy.jsonl")
    parser.add_argument("--families", default="", help="comma-separated keys (default: all)")
    parser.add_argument("--table", action="store_true", help="print the record's rst table")
    parser.add_argument("z", nargs="*", type=float, default=[100.0, 300.0, 1000.0])
    args = parser.parse_args()
    out, depths = Path(args.out), args.z
    if args.table:
        print(table(out))
        return
    keys = set(filter(None, args.families.split(",")))
    for spec in default_families():
        if keys and spec.key not in keys:
            continue
        fp = spec.build(1e-13)
        if not fp.admissible:
            continue
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            t0 = time.perf_counter()
            S = slow_modes(fp)
            t_modes = time.perf_counter() - t0
        kinds = sorted({m.kind for m in S.top})
        for z in depths:
            row = {"family": spec.key, "label": fp.label, "z": z, "kinds": kinds}
            row["n_bottom"] = sum(m.side == "bottom" for m in S)
            row["modes_converged"] = bool(S.converged)
            row["modes_warnings"] = len(caught)
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    t0 = time.perf_counter()
                    K = kernel(fp, z, z=[z])
                    row["kernel_s"] = time.perf_counter() - t0
                    t0 = time.perf_counter()
                    F = far_field(fp, K.z, x=K.x, modes=S)
                    row["far_field_s"] = time.perf_counter() - t0
                peak = float(np.max(np.abs(K.sigma_zz)))
                row["error"] = float(np.max(np.abs(F.sigma_zz - K.sigma_zz)) / peak)
                row["kernel_transmitted"] = float(K.transmitted)
                row["far_transmitted"] = float(F.transmitted)
                row["kernel_error"] = float(K.errors.largest())
            except (ValueError, MemoryError) as exc:
                row["failed"] = f"{type(exc).__name__}: {str(exc).splitlines()[0]}"
            row["modes_s"] = t_modes
            with out.open("a") as f:
                f.write(json.dumps(row) + "\n")
            print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
