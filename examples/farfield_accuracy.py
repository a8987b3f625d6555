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
``z = 100 300 1000``).
"""

from __future__ import annotations

import argparse
import json
import time
import warnings
from pathlib import Path

import numpy as np

from response import far_field, kernel, slow_modes
from response.report.catalogue import default_families


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="docs/directions/farfield_accuracy.jsonl")
    parser.add_argument("--families", default="", help="comma-separated keys (default: all)")
    parser.add_argument("z", nargs="*", type=float, default=[100.0, 300.0, 1000.0])
    args = parser.parse_args()
    out, depths = Path(args.out), args.z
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
