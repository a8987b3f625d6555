"""The homogeneous fixed point nearest to a slab's densities at one depth.

Every homogeneous family is linear in the logarithm of the densities:

* 6-fold: ``log P_n = A cos(theta_n - theta0) = u cos(theta_n) + v sin(theta_n)``;
* 4N-fold isotropic: ``log P[n, m] = -u 2^m`` (``u = log p``);
* 4N-fold ``j``-family: ``log P[n, m] = -u 2^m + zeta_j^m (v1 sqrt2 cos(j theta_n)
  + v2 sqrt2 sin(j theta_n))`` (``u = q0 log p``, ``x0 e_n = (v1 cos + v2 sin)
  sqrt2 / log p``; Socolar 2003, Eqs. 3.12-3.15),

so each fit is a weighted linear least-squares problem in ``log P``. The
weights are the stress each density carries, ``f_m P[n, m]``, on the levels
away from the window's closed weak end (the closure changes the last levels).
The distance reported is the stress-weighted relative difference
``sum f_m |P - P_fit| / sum f_m P``.
"""

from __future__ import annotations

import math

import numpy as np

from fixedpoints.families import zeta
from fixedpoints.star import Star

__all__ = ["fit_fixed_points", "CLOSURE_LEVELS"]

#: Levels at the weak end left out of the fit (the closure acts on two of them).
CLOSURE_LEVELS = 3

#: Densities below this are not fitted (their logarithm carries no information).
_FLOOR = 1e-200


def _candidates(star: Star) -> list[tuple[str, int, float]]:
    """Families to fit: ``("isotropic", 0, 2)`` and every ``j``-pair with ``|zeta_j| > 1``."""
    out = [("isotropic", 0, 2.0)]
    N = star.n_dirs // 4
    for j in range(1, 2 * N + 1):
        z = zeta(N, j, star.s)
        if abs(z) > 1:
            out.append(("anisotropic", j, z))
    return out


def fit_fixed_points(star: Star, m: np.ndarray, P: np.ndarray) -> dict[str, np.ndarray]:
    """Fit the nearest homogeneous fixed point at every depth.

    Parameters
    ----------
    star : Star
        The model.
    m : ndarray of int
        The window's levels.
    P : ndarray, shape (n_z, n_dirs, n_levels)
        Densities at each depth.

    Returns
    -------
    dict of ndarray (length ``n_z`` each)
        ``family`` (str), ``distance`` and the parameters: 6-fold ``a``
        (``P`` of the downward chains of the mirror-symmetric member with the
        same ``|A|``, i.e. ``exp(A cos 30deg)``), ``A``, ``theta0``; 4N-fold
        ``j`` (0: isotropic), ``p`` (normal form ``q0 = 1``), ``x0`` and
        ``phase`` (``e_n = sqrt2 cos(j theta_n - phase)``; for ``j = 2N``,
        ``e_n = (-1)^n`` and ``phase = pi/2``). Depths where no
        density is positive get ``family = "none"`` and NaN parameters.
    """
    n_z = P.shape[0]
    th = star.theta
    f = star.levels(m)
    keep = np.ones(m.size, bool)
    if star.level_shift and m.size > CLOSURE_LEVELS + 2:
        keep[:CLOSURE_LEVELS] = False
    out: dict[str, np.ndarray] = {
        "family": np.full(n_z, "none", dtype=object),
        "distance": np.full(n_z, np.nan),
    }
    names = ("a", "A", "theta0") if not star.level_shift else ("j", "p", "x0", "phase")
    for name in names:
        out[name] = np.full(n_z, np.nan)
    for iz in range(n_z):
        Pz = P[iz][:, keep]
        fz = f[keep]
        mask = Pz > _FLOOR
        if mask.sum() < 3:
            continue
        weight = np.sqrt((fz[None, :] * Pz)[mask])
        logP = np.log(Pz[mask])
        n_idx, m_idx = np.nonzero(mask)
        best = None
        if not star.level_shift:
            X = np.column_stack([np.cos(th[n_idx]), np.sin(th[n_idx])])
            families = [("sixfold", X)]
        else:
            mm = m[keep][m_idx].astype(float)
            families = []
            for fam, j, z in _candidates(star):
                cols = [-np.exp2(mm)]
                if j:
                    zm = np.sign(z) ** mm * abs(z) ** mm
                    cols += [zm * math.sqrt(2) * np.cos(j * th[n_idx])]
                    cols += [zm * math.sqrt(2) * np.sin(j * th[n_idx])]
                families.append((fam, np.column_stack(cols), j))
        for item in families:
            fam, X = item[0], item[1]
            coef, *_ = np.linalg.lstsq(X * weight[:, None], logP * weight, rcond=None)
            with np.errstate(over="ignore"):
                fit = np.zeros_like(Pz)
                fit[mask] = np.exp(X @ coef)
            dist = float(np.sum(fz[None, :] * np.abs(Pz - fit)) / np.sum(fz[None, :] * Pz))
            if best is None or dist < best[0] * (1 - 1e-9):
                best = (dist, fam, coef, item[2] if len(item) > 2 else None)
        dist, fam, coef, j = best
        out["family"][iz] = fam
        out["distance"][iz] = dist
        if not star.level_shift:
            A = math.hypot(coef[0], coef[1])
            out["A"][iz] = A
            out["theta0"][iz] = math.atan2(coef[1], coef[0])
            out["a"][iz] = math.exp(A * math.cos(math.pi / 6))
        else:
            u = coef[0]
            out["j"][iz] = j or 0
            out["p"][iz] = math.exp(u) if u > 0 else np.nan
            if j == star.n_dirs // 2:
                # sqrt2 sin(2N theta_n) = -sqrt2 (-1)^n: the paper's e_n = (-1)^n
                out["x0"][iz] = -math.sqrt(2) * coef[2] / u if u > 0 else np.nan
                out["phase"][iz] = math.pi / 2
            elif j:
                amp = math.hypot(coef[1], coef[2])
                out["x0"][iz] = amp / u if u > 0 else np.nan
                out["phase"][iz] = math.atan2(coef[2], coef[1])
            else:
                out["x0"][iz] = 0.0
                out["phase"][iz] = 0.0
    return out
