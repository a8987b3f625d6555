"""Mesh study of the real-slab kernel: its actual mesh error against refined references.

Run from the repository root (the record ``docs/realslab/mesh_study.json`` is ``20 1e-3``,
about 14 minutes of CPU on one thread)::

    python benchmarks/realslab_mesh.py 20 1e-3

The 8-fold BC1 slab with a mirror bottom at depth ``d`` (its default mesh and
window, the nonlinear checks off), the needle load, depths ``d/10, d/2, d``, the
per-depth grids planned to ``tol`` (their errors are common to every mesh and
cancel in the differences). Each wavenumber is solved on the slab's mesh ``h``,
on every other and every fourth node (``2h``, ``4h``), and on the slab's mesh cut
2 and 4 times with the state interpolated linearly (``h/2``, ``h/4``) or by a
cubic spline (``c h/2``). The profiles ``sigma_zz(x, z)`` of each mesh (the same
grids, the same inverse FFT) are compared, relative to each depth's peak, with two
references: ``lin``, the extrapolation ``R(h/4, h/2)`` of the linearly
interpolated state, and ``cub``, ``R(c h/2, h)`` of the smooth state through the
slab's nodes; ``est`` is the plain kernel's ``errors.mesh`` on the slab's mesh.
Printed: each candidate's error per depth against each reference.
"""

from __future__ import annotations

import copy
import json
import os
import sys
import time
import warnings

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402
from scipy.interpolate import CubicSpline  # noqa: E402

import fixedpoints as fx  # noqa: E402
from fixedpoints.nonlinear import nonlinear_slab, preset  # noqa: E402
from response.bvp.boxlinear import box_spectrum, refined_mesh  # noqa: E402
from response.kernels.assembly import assemble  # noqa: E402
from response.kernels.grids import PerDepthGrid  # noqa: E402
from response.kernels.planning import plan_grids  # noqa: E402
from response.kernels.realslab import _mesh_error, _SlabSpectra, richardson, slab_load  # noqa: E402


def cubic(zn: np.ndarray, P: np.ndarray, r: int) -> tuple[np.ndarray, np.ndarray]:
    """The mesh ``zn`` cut ``r`` times, ``P`` interpolated by a cubic spline."""
    fine, _ = refined_mesh(zn, P, r)
    out = CubicSpline(zn, P.reshape(zn.size, -1), axis=0)(fine)
    return fine, out.reshape((fine.size,) + P.shape[1:])


def main() -> None:
    d, tol = int(sys.argv[1]), float(sys.argv[2])
    out = sys.argv[3] if len(sys.argv) > 3 else "docs/realslab/mesh_study.json"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        s = nonlinear_slab(
            fx.fourfold_star(2), d, preset("BC1"), "mirror", check=False, relax_check=False
        )
    problem = slab_load(s, "needle")
    z = np.array([d / 10, d / 2, d])
    zs, Ps = s.z, s.P
    meshes = {
        "2h": (zs[::2], Ps[::2]),
        "4h": (zs[::4], Ps[::4]),
        "h/2": refined_mesh(zs, Ps, 2),
        "h/4": refined_mesh(zs, Ps, 4),
        "c h/2": cubic(zs, Ps, 2),
    }
    boxes = {n: problem.boxes(*m) for n, m in meshes.items()}
    store: dict[str, list] = {n: [] for n in meshes}
    times = {n: 0.0 for n in ["h", *meshes]}

    class Recorded(_SlabSpectra):
        def solve(self, k):
            t = time.process_time()
            sol = super().solve(k)
            times["h"] += time.process_time() - t
            for n, b in boxes.items():
                t = time.process_time()
                store[n].append(box_spectrum(b, k, self.load.footprint, self.z)[0])
                times[n] += time.process_time() - t
            print("solved", k.size, {n: round(v, 1) for n, v in times.items()}, flush=True)
            return sol

    cache, grids = plan_grids(
        PerDepthGrid(tol),
        problem.plate,
        problem.load,
        z,
        float(d),
        spectra=Recorded,
        leak="double",
        boxes=problem.boxes(zs, Ps),
    )
    _, F, L = assemble(cache, grids, 1.0)
    peaks = np.abs(F[0]).max(axis=-1)
    est = _mesh_error(problem, 1, cache.solution(), z, peaks)
    f = {"h": F[0]}
    for n in meshes:
        c = copy.copy(cache)
        c._data = np.concatenate(store[n], axis=1)
        f[n] = assemble(c, grids, 1.0)[1][0]
    refs = {"lin": richardson(f["h/4"], f["h/2"]), "cub": richardson(f["c h/2"], f["h"])}
    candidates = {
        **{n: f[n] for n in ("h", "2h", "h/2", "h/4", "c h/2")},
        "R(h,2h)": richardson(f["h"], f["2h"]),
        "R(2h,4h)": richardson(f["2h"], f["4h"]),
        "R(h/2,h)": richardson(f["h/2"], f["h"]),
        "R(ch/2,h)": richardson(f["c h/2"], f["h"]),
    }
    res = {"z": z.tolist(), "est": est, "times": times, "n_k": len(cache.row), "period": L}
    for rn, ref in refs.items():
        for cn, cv in candidates.items():
            e = np.abs(cv - ref).max(axis=-1) / peaks
            res[f"{cn} vs {rn}"] = e.tolist()
            print(f"{cn:>10} vs {rn}: " + " ".join(f"{v:.2e}" for v in e), flush=True)
    print(f"estimate (plain, the slab's mesh, MESH_SAFETY included): {est:.2e}")
    with open(out, "w") as fh:
        json.dump(res, fh, indent=1)


if __name__ == "__main__":
    main()
