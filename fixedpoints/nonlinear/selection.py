"""What a solved slab selects: the bulk's fixed point, the boundary layers, transitions, drift.

From the nearest homogeneous fixed point at every depth
(:func:`fixedpoints.nonlinear.nearest.fit_fixed_points`): :func:`bulk_and_layers`
takes the fit where the distance is smallest as the bulk and measures the
layers next to the plates; :func:`transition` says whether the two halves
of the slab approach two different fixed points; :func:`drifting` whether
the slab approaches any fixed point at all (:func:`rate`: whether its bulk is at rest).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from fixedpoints.star import Star

__all__ = [
    "DRIFT_GAP",
    "GAP_TOL",
    "LAYER_TOL",
    "NEAR_TOL",
    "REST_RATE",
    "bulk_and_layers",
    "drifting",
    "rate",
    "transition",
]

#: Fixed points nearer than this (stress-weighted distance) count as approached.
NEAR_TOL = 0.05

#: A depth is in the bulk when its distance to the nearest fixed point is below this,
#: or below 10 times the smallest distance anywhere in the slab (the weak-end closure
#: keeps the 4N-fold bulk a few 1e-3 from every family member).
LAYER_TOL = 1e-3

#: States of the two halves that differ by less than this are the same state (the
#: asymmetry the mirror check of :func:`fixedpoints.nonlinear_slab` tolerates).
GAP_TOL = 1e-5

#: A slab that approaches one fixed point algebraically drifts along the family,
#: off it by the square of how far it has still to go, so the states of its two
#: halves differ by about the square root of their distance to the family: measured
#: ``gap^2 / distance = 0.82 .. 1.08`` for the 6-fold tops ``{0: 1, 1: 3}`` and
#: ``{0: 1, 1: 2}`` over an absorbing bottom at ``d = 20 .. 200`` (the gap falls like
#: ``1/d``, the distance like ``1/d^2``). A transition between two fixed points
#: keeps its gap while the distance falls: ``4.5`` (6-fold mirror plates ``b = 1.2``,
#: ``d = 10``, the two layers overlapping) to ``5.6e5``, and ``10`` for the 8-fold
#: BC2 slab at ``d = 50``. The halves differ when ``gap > DRIFT_GAP sqrt(distance)``.
DRIFT_GAP = 2.0

#: A bulk state whose densities change by less than this per unit depth
#: (stress-weighted, relative) is at rest: a homogeneous fixed point of the closed
#: window, approached whatever its distance to the family members of the infinite
#: ladder (a slab on the closed 8-fold ``j = 1``, ``p = 10`` member of the window
#: ``m = -11 .. 3`` changes by 1e-10 and lies 0.051 from the family; the drifting
#: 8-fold BC1 slab over an absorbing bottom changes by 7e-3 at ``d = 50``).
REST_RATE = 1e-8


def bulk_and_layers(
    nearest: dict[str, np.ndarray], z: np.ndarray
) -> tuple[dict[str, Any], tuple[float, float]]:
    """The bulk (the fit at the depth of smallest distance, with its ``z``) and the layers.

    The layers are the depth ranges next to each plate where the distance
    exceeds ``max(LAYER_TOL, 10 * bulk["distance"])``; NaN when no depth is fitted.
    """
    dist = nearest["distance"]
    if not np.any(np.isfinite(dist)):
        return {"family": "none", "distance": np.nan, "z": np.nan}, (np.nan, np.nan)
    i = int(np.nanargmin(dist))
    bulk = {k: (v[i] if k == "family" else float(v[i])) for k, v in nearest.items()}
    bulk["z"] = float(z[i])
    near = np.flatnonzero(dist < max(LAYER_TOL, 10 * bulk["distance"]))
    if near.size == 0:
        return bulk, (np.nan, np.nan)
    return bulk, (float(z[near[0]]), float(z[-1] - z[near[-1]]))


def transition(star: Star, m: np.ndarray, P: np.ndarray, nearest: dict, z: np.ndarray) -> str:
    """A transition between two different fixed points, one in each half of the slab.

    Both conservation laws hold across such a layer, so nothing but the
    (exponentially weak) pull of the plates fixes where it sits. The states
    nearest to a fixed point in the two halves are compared: they lie near
    two different fixed points when both are within :data:`NEAR_TOL` of one
    and they differ (stress-weighted) by more than :data:`GAP_TOL`, 10 times
    their distances to their fixed points, and ``DRIFT_GAP sqrt(distance)``
    (what a slab approaching one fixed point algebraically drifts by, at any
    depth). Returns a message, or ``""`` when the two halves approach the same
    fixed point.
    """
    dist = np.where(np.isfinite(nearest["distance"]), nearest["distance"], np.inf)
    half = z <= z[-1] / 2
    i1 = int(np.argmin(np.where(half, dist, np.inf)))
    i2 = int(np.argmin(np.where(~half, dist, np.inf)))
    far = max(dist[i1], dist[i2])
    if not far < NEAR_TOL:
        return ""
    f = star.levels(m)
    gap = float(np.sum(f * np.abs(P[i1] - P[i2])) / np.sum(f * P[i1]))
    if gap <= max(GAP_TOL, 10 * far, DRIFT_GAP * math.sqrt(far)):
        return ""
    keys = ("a", "theta0") if not star.level_shift else ("j", "p", "x0", "phase")
    what = [", ".join(f"{k}={nearest[k][i]:.4g}" for k in keys) for i in (i1, i2)]
    return (
        f"the slab passes from one fixed point ({what[0]} at z={z[i1]:.3g}) to another "
        f"({what[1]} at z={z[i2]:.3g}; the states differ by {gap:.3g}, "
        f"gap^2 / distance = {gap**2 / far:.3g}) with the same stresses"
    )


def rate(star: Star, m: np.ndarray, P: np.ndarray, z: np.ndarray, i: int) -> float:
    """How fast the state changes at node ``i``: ``sum f |dP/dz| / sum f P`` (central)."""
    lo, hi = max(i - 1, 0), min(i + 1, z.size - 1)
    f = star.levels(m)
    return float(np.sum(f * np.abs(P[hi] - P[lo])) / np.sum(f * P[i]) / (z[hi] - z[lo]))


def drifting(star: Star, m: np.ndarray, P: np.ndarray, z: np.ndarray, bulk: dict[str, Any]) -> str:
    """Why no homogeneous fixed point is approached.

    The bulk (the state nearest to a family member) is :data:`NEAR_TOL` or more
    from it, and not at rest (it changes faster than :data:`REST_RATE`).
    Returns a message, or ``""`` when a fixed point is approached.
    """
    dist = bulk["distance"]
    if dist < NEAR_TOL:
        return ""
    i = int(np.argmin(np.abs(z - bulk["z"])))
    change = rate(star, m, P, z, i)
    if change < REST_RATE:
        return ""
    keys = [k for k in ("a", "theta0", "j", "p", "x0", "phase") if k in bulk]
    what = ", ".join(f"{k}={bulk[k]:.4g}" for k in keys)
    return (
        "no homogeneous fixed point is approached: the state nearest to one "
        f"(at z={bulk['z']:.3g}, {bulk['family']} {what}) is {dist:.3g} from it, "
        f"beyond NEAR_TOL = {NEAR_TOL:g}, and still changes ({change:.2g} per unit depth)"
    )
