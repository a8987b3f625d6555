"""The far field against the kernel at growing depth for the 12-fold ``j = 1`` member at a cutoff.

The member (``p = 10``) at the weak-chain cutoff ``f_min = xi^-20``: the kernel of a
slab of depth ``z`` at ``z`` and at ``z / 2`` (``response.kernel``, its defaults and the
cutoff) against ``far_field`` on the kernel's x grid, ``error = max_x |far - kernel| /
max_x |kernel|`` at each. One JSON line per slab depth is appended to the record
(default ``docs/directions/farfield_cutoff_depths.jsonl``).

Usage: ``python examples/farfield_cutoff_depths.py [OUT.jsonl] [d ...]`` (default
``d = 100 300 1000 2000``).
"""

from __future__ import annotations

import json
import sys
import time
import warnings
from pathlib import Path

import numpy as np

import fixedpoints as fx
from response import far_field, kernel, slow_modes

LEVEL = -20


def main() -> None:
    out = Path(sys.argv[1] if len(sys.argv) > 1 else "docs/directions/farfield_cutoff_depths.jsonl")
    depths = [float(v) for v in sys.argv[2:]] or [100.0, 300.0, 1000.0, 2000.0]
    fp = fx.anisotropic(3, 1, 10.0)
    cutoff = fp.star.xi**LEVEL
    S = slow_modes(fp, cutoff=cutoff)
    for d in depths:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            t0 = time.perf_counter()
            K = kernel(fp, d, z=[d / 2, d], cutoff=cutoff)
            seconds = time.perf_counter() - t0
            F = far_field(fp, K.z, x=K.x, modes=S, cutoff=cutoff)
        peak = np.max(np.abs(K.sigma_zz), axis=1)
        row = {
            "label": fp.label,
            "cutoff_level": LEVEL,
            "window": list(K.settings.window),
            "depth": d,
            "z": K.z.tolist(),
            "error": (np.max(np.abs(F.sigma_zz - K.sigma_zz), axis=1) / peak).tolist(),
            "kernel_transmitted": float(K.transmitted),
            "far_transmitted": float(F.transmitted),
            "kernel_error": float(K.errors.largest()),
            "kernel_s": seconds,
            "warnings": [str(w.message).splitlines()[0] for w in caught],
        }
        with out.open("a") as f:
            f.write(json.dumps(row) + "\n")
        print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
