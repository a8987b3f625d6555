"""Reference kernels for tests/test_farfield.py: full kernels too costly for the test suite.

For each member below and each depth ``z`` in ``DEPTHS``, the kernel of a slab of
depth ``z`` at ``z`` (``response.kernel`` with its defaults, ``tol = 1e-4``,
``w0 = 1``, and the member's cutoff) is written to ``tests/data/farfield_reference.json``
as its x grid and ``sigma_zz`` where ``|sigma_zz| >= 1e-4`` of the peak, on at most
about 800 of the grid's points (8
significant digits: the far field's errors tested are 1e-2 and more), with its
transmitted fraction and error estimate.
The test recomputes only the slow modes and the far field and compares them
with these profiles. It takes about 4 minutes on the shared 2-core machine.

Usage: ``python examples/farfield_reference.py``.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

import fixedpoints as fx
from response import kernel

OUT = Path(__file__).resolve().parents[1] / "tests" / "data" / "farfield_reference.json"

#: Depths of the reference kernels (each the slab's depth and the depth compared).
DEPTHS = (100.0, 500.0)

#: name: (fixed point, cutoff as a level m: f_min = xi^m, or None)
MEMBERS = {
    "8-fold j=1": (lambda: fx.anisotropic(2, 1, 10.0), None),
    "12-fold j=1 cutoff xi^-20": (lambda: fx.anisotropic(3, 1, 10.0), -20),
}


#: The profiles are kept where ``|sigma_zz|`` is at least this fraction of the peak (the
#: far field's largest differences, 1e-2 of the peak and more, are at the peaks).
SUPPORT = 1e-4


#: At most about this many x points are kept per profile (every n-th point of the grid:
#: the profiles are smooth on that scale, widths of 50 to 200 x points at least).
KEEP_POINTS = 800


def _support(profile: np.ndarray) -> slice:
    """Every n-th x point from the first to the last where ``|profile| >= SUPPORT * peak``."""
    big = np.flatnonzero(np.abs(profile) >= SUPPORT * np.max(np.abs(profile)))
    step = max(1, -(-(int(big[-1]) + 1 - int(big[0])) // KEEP_POINTS))
    return slice(int(big[0]), int(big[-1]) + 1, step)


def main() -> None:
    records = {}
    for name, (build, level) in MEMBERS.items():
        fp = build()
        cutoff = None if level is None else fp.star.xi**level
        rows = []
        for z in DEPTHS:
            t0 = time.perf_counter()
            K = kernel(fp, z, z=[z], cutoff=cutoff)
            keep = _support(K.sigma_zz[0])
            rows.append(
                {
                    "z": z,
                    "x": [float(f"{v:.8g}") for v in K.x[keep]],
                    "sigma_zz": [float(f"{v:.8g}") for v in K.sigma_zz[0, keep]],
                    "transmitted": float(K.transmitted),
                    "kernel_error": float(K.errors.largest()),
                    "window": list(K.settings.window),
                    "seconds": time.perf_counter() - t0,
                }
            )
            print(name, z, rows[-1]["kernel_error"], rows[-1]["seconds"], np.size(K.x), flush=True)
        records[name] = {"label": fp.label, "cutoff_level": level, "kernels": rows}
    OUT.parent.mkdir(exist_ok=True)
    OUT.write_text(json.dumps(records) + "\n")


if __name__ == "__main__":
    main()
