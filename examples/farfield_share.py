"""The top slow modes' share of the injected force against k: is it conserved as k -> 0?

The far field (:func:`response.far_field`) is the response per unit transmitted force,
the top slow modes' share ``alpha(k)`` of the injected force as ``k -> 0``. This script
solves that share afresh by an ordered Schur basis
(:func:`response.kernels.farshare.slow_share`) at the slow modes' own amplitude
wavenumber ``k_1`` and at ``k = 1e-2 .. 1e-7``, for the isotropic states (8-fold; 12-
and 16-fold at the cutoff ``1e-4``) and two members whose far field exists (8-fold
``j = 1``; 16-fold ``j = 1`` at ``K = 0.5``, cutoff ``1e-4``, hyperbolic and elliptic
modes), and compares ``alpha(k_1)`` with the eigenvector amplitudes' sum. One JSON
line per member and ``k`` in ``docs/directions/farfield_share.jsonl``
(``--out``), and a table on the terminal. A ``k`` at which the share cannot be solved
(the decaying slow eigenvalues are not the top modes' count: ``k`` below the zero
floor or above the fast modes) is recorded with its reason. Takes a few minutes.
"""

from __future__ import annotations

import argparse
import json
import time
import warnings
from pathlib import Path

import fixedpoints as fx
from response import slow_modes
from response.kernels.farshare import slow_share
from response.report.catalogue import FamilySpec

#: name: (builder, cutoff)
MEMBERS = {
    "8f-j1-p10": (lambda: fx.anisotropic(2, 1, 10.0), None),
    "16f-j1-K0.5-cut1e-4": (lambda: FamilySpec(16, j=1, K=0.5, key="x").build(1e-4), 1e-4),
    "8f-iso-p10": (lambda: fx.isotropic(2, 10.0), None),
    "12f-iso-p10-cut1e-4": (lambda: FamilySpec(12, p=10.0).build(1e-4), 1e-4),
    "16f-iso-p2-cut1e-4": (lambda: FamilySpec(16, p=2.0).build(1e-4), 1e-4),
}
KS = (1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="docs/directions", help="output folder [docs/directions]")
    args = ap.parse_args()
    path = Path(args.out) / "farfield_share.jsonl"
    rows = []
    print(f"{'member':<22} {'k':>9} {'alpha':>12} {'alpha / k':>11} {'beta':>11} {'cond':>6}")
    for name, (build, cutoff) in MEMBERS.items():
        fp = build()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            S = slow_modes(fp, cutoff=cutoff)
        k1 = min(m.sigma_k for m in S.top)
        total = S.transmitted.real / S.injected_force
        for k in (k1, *KS):
            t0 = time.perf_counter()
            row = {"member": name, "cutoff": cutoff, "window": list(S.windows[0]), "k": k,
                   "k_is_amplitudes_k": k == k1, "amplitudes_sum": total}  # fmt: skip
            try:
                s = slow_share(S, k)
            except ValueError as exc:
                row.update(alpha=None, beta=None, condition=None, reason=str(exc))
                print(f"{name:<22} {k:9.3g}  not solved: {str(exc)[:60]}")
            else:
                row.update(alpha=s.alpha, beta=s.beta, condition=s.condition, reason="")
                print(
                    f"{name:<22} {k:9.3g} {s.alpha:12.6g} {s.alpha / k:11.4g} {s.beta:11.4g} "
                    f"{s.condition:6.3g}"
                    + (f"  (the amplitudes' k: sum {total:.6g})" if k == k1 else "")
                )
            row["seconds"] = time.perf_counter() - t0
            rows.append(row)
    path.write_text("".join(json.dumps(r) + "\n" for r in rows))
    print(f"wrote {path} ({len(rows)} rows)")


if __name__ == "__main__":
    main()
