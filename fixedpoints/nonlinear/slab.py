"""The ``x``-independent nonlinear slab: which homogeneous fixed point do plate conditions select?

:func:`nonlinear_slab` solves ``cos(theta_n) dP[n,m]/dz = F[n,m](P)`` on
``0 <= z <= d`` with the ingoing densities prescribed at the plates (Socolar
2003, "Remark on boundary conditions"), by two routes through the same box
scheme (:mod:`fixedpoints.nonlinear.boxscheme`): Newton with continuation (from a
homogeneous state, first in the plate data on a short slab, then in depth)
and pseudo-transient relaxation of the full slab from rest. It reports the
stresses against depth (``sigma_zz`` and ``sigma_xz`` are constant to the
residual of the solve), the nearest homogeneous fixed point at each depth
(:mod:`fixedpoints.nonlinear.nearest`), the fixed point the bulk approaches, the
boundary-layer thicknesses, and whether the answer is unique.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.sparse.csgraph import connected_components

from fixedpoints.boltzmann import jacobian, rhs
from fixedpoints.families import anisotropic, isotropic, sixfold
from fixedpoints.fixedpoint import FixedPoint
from fixedpoints.reprs import ShortRepr
from fixedpoints.star import Star
from fixedpoints.validate import integer, positive, tolerance

from .boxscheme import BoxProblem, SolveInfo, newton, relax, smallest_singular_value
from .nearest import fit_fixed_points
from .plates import mirror_plate, plate_densities

__all__ = ["NonlinearSlab", "SelectionWarning", "closed_fixed_point", "nonlinear_slab", "slab_mesh"]

#: The two methods must agree to this, relative to the largest density.
AGREE_TOL = 1e-8

#: Newton matrices with sigma_min / max|J| below this are reported as near-singular
#: (measured: 3e-4 to 1e-2 for unique solutions with h_max = 0.5 up to d = 50).
SINGULAR_TOL = 1e-9

#: A transition layer with a Newton matrix below this (sigma_min / max|J|) is free to
#: move: measured 9e-9 (6-fold mirror plates, d = 10) and 1e-17 (d = 20), against
#: 2.6e-7 .. 1.6e-5 for the unique 8-fold BC1 slabs of d = 400 .. 50.
TRANSITION_SINGULAR_TOL = 1e-7

#: A depth is in the bulk when its distance to the nearest fixed point is below this,
#: or below 10 times the smallest distance anywhere in the slab (the weak-end closure
#: keeps the 4N-fold bulk a few 1e-3 from every family member).
LAYER_TOL = 1e-3


class SelectionWarning(UserWarning):
    """The slab's answer is not unique, not converged, or the methods disagree."""


def slab_mesh(
    depth: float, h_min: float = 0.05, h_max: float = 0.5, growth: float = 1.0
) -> np.ndarray:
    """Nodes ``0 .. depth``, spaced ``h_min`` at both plates, growing to ``h_max`` inside.

    The spacing at distance ``s`` from the nearer plate is
    ``min(h_max, h_min (1 + growth s))``: boundary layers (a few ``lambda``)
    are resolved, the bulk is not over-resolved, and halving ``h_min`` and
    ``h_max`` together halves every spacing (a clean refinement for
    Richardson-type checks).
    """
    depth = positive(depth, "depth")
    h_min, h_max = positive(h_min, "h_min"), positive(h_max, "h_max")
    growth = positive(growth, "growth")
    if h_min > h_max:
        raise ValueError(f"h_min must be <= h_max = {h_max}, got {h_min}")
    half = [0.0]
    while half[-1] < depth / 2:
        half.append(half[-1] + min(h_max, h_min * (1 + growth * half[-1])))
    n = max(len(half) - 1, 1)
    half = np.array(half[: n + 1]) * (depth / 2) / half[n]
    return np.concatenate([half, depth - half[-2::-1]])


def _components(star: Star, M: int) -> list[np.ndarray]:
    """Closed sub-networks: connected components of the Jacobian's graph at a generic ``P``."""
    P = np.random.default_rng(1).uniform(0.5, 1.5, (star.n_dirs, M))
    closure = "conservative" if star.level_shift and M >= 2 else "truncate"
    J = jacobian(star, P, closure)
    n, labels = connected_components(abs(J) + abs(J).T, directed=False)
    return [np.flatnonzero(labels == c) for c in range(n)]


def _start(star: Star, m: np.ndarray, top: np.ndarray) -> FixedPoint:
    """The homogeneous state the continuation starts from.

    6-fold: the isotropic point ``a = 1``. 4N-fold: the isotropic point whose
    density on the strongest loaded level is ``1/e`` (``p = e^(2^-m)``).
    """
    if not star.level_shift:
        return sixfold(1.0)
    loaded = np.flatnonzero(top.max(axis=0) > 0)
    m_top = int(m[loaded[-1]]) if loaded.size else int(m[-1]) - 2
    fp = isotropic(star.n_dirs // 4, math.exp(2.0**-m_top), s=star.s)
    return fp.with_window(int(m[0]), int(m[-1]))


def _remap(z_old: np.ndarray, P_old: np.ndarray, z_new: np.ndarray) -> np.ndarray:
    """Densities ``P_old`` on the mesh ``z_old`` interpolated onto ``z_new``, column by column.

    Onto a deeper slab (the continuation in depth) both plates' layers are kept
    and the middle is filled with the densities at ``d_old / 2``; onto a slab
    of the same depth (``z_new[-1] == z_old[-1]``) every query depth is
    ``z_new`` itself, so this is plain linear interpolation.
    """
    d_old, d_new = z_old[-1], z_new[-1]
    zq = np.where(
        z_new <= d_old / 2,
        z_new,
        np.where(z_new >= d_new - d_old / 2, z_new - (d_new - d_old), d_old / 2),
    )
    flat = P_old.reshape(z_old.size, -1)
    out = np.stack([np.interp(zq, z_old, flat[:, k]) for k in range(flat.shape[1])], axis=1)
    return out.reshape((z_new.size,) + P_old.shape[1:])


def _continue(
    problem_at: Callable[[np.ndarray, np.ndarray, np.ndarray], BoxProblem],
    star: Star,
    m: np.ndarray,
    top: np.ndarray,
    bottom: np.ndarray,
    depth: float,
    mesh: dict[str, float],
    tol: float,
    tell: Callable[[str], None],
) -> tuple[np.ndarray, np.ndarray, SolveInfo]:
    """Newton with continuation: plate data on a short slab, then depth.

    Returns the densities, their mesh (the last one reached) and what happened;
    ``tell`` hears how far it got after every Newton solve.
    """
    fp = _start(star, m, top)
    d0 = min(depth, 4.0)
    z = slab_mesh(d0, **mesh)
    P = np.repeat(fp.P[None], z.size, axis=0)
    top0 = fp.P * (star.cos > 0)[:, None]
    bot0 = fp.P * (star.cos < 0)[:, None]
    s, ds, steps = 0.0, 1.0, 0
    info = SolveInfo(True, 0, 0.0, "")
    # Plate data: (1 - s) * the start's ingoing densities + s * the given ones.
    while s < 1.0:
        s_try = min(1.0, s + ds)
        pr = problem_at(z, (1 - s_try) * top0 + s_try * top, (1 - s_try) * bot0 + s_try * bottom)
        x, info = newton(pr, pr.pack(P), tol=tol)
        steps += info.iterations
        tell(f"plate data {s_try:.3g}/1, Newton iteration {steps}, residual {info.residual:.1e}")
        if info.converged:
            s, P = s_try, pr.full(x)
            ds = min(2 * ds, 1.0)
        else:
            ds /= 4
            if ds < 1e-4:
                stalled = f"continuation in the plate data stalled at s = {s:.4g}"
                return P, z, SolveInfo(False, steps, info.residual, stalled)
    d = d0
    dd = d0
    while d < depth:
        d_try = min(depth, d + dd)
        z_new = slab_mesh(d_try, **mesh)
        pr = problem_at(z_new, top, bottom)
        x, info = newton(pr, pr.pack(_remap(z, P, z_new)), tol=tol)
        steps += info.iterations
        tell(f"depth {d_try:.4g}/{depth:g}, Newton iteration {steps}, residual {info.residual:.1e}")
        if info.converged:
            d, z, P = d_try, z_new, pr.full(x)
            dd *= 2
        else:
            dd /= 4
            if dd < 1e-2:
                stalled = f"continuation in depth stalled at d = {d:.4g}"
                return P, z, SolveInfo(False, steps, info.residual, stalled)
    return P, z, SolveInfo(True, steps, info.residual, "converged")


@dataclass(frozen=True, repr=False)
class NonlinearSlab(ShortRepr):
    """The solution of the ``x``-independent nonlinear slab and what it selects.

    Attributes
    ----------
    label : str
        Model, depth and plate conditions in a line.
    star : Star
        The model.
    depth : float
        Slab thickness ``d``.
    m : ndarray of int
        The window of levels.
    z : ndarray
        Nodes of the mesh, ``0 .. d``.
    P : ndarray, shape (len(z), n_dirs, len(m))
        Densities, depth first (Newton's solution).
    sigma_zz, sigma_xz, sigma_xx : ndarray
        Stresses ``sum f_m n_a n_b P[n, m]`` at each node.
    drift : dict
        ``max_z |sigma - sigma(0)| / max|sigma_zz|`` for ``"zz"`` and ``"xz"``
        (zero up to the residual of the solve: a conservation check).
    nearest : dict of ndarray
        The nearest homogeneous fixed point at each depth
        (:func:`fixedpoints.nonlinear.nearest.fit_fixed_points`): ``family``,
        ``distance`` and the fitted parameters.
    bulk : dict
        The fixed point the bulk approaches: the fit at the depth ``z`` of
        smallest distance (``family``, parameters, ``distance``, ``z``).
    layers : tuple of float
        Thicknesses of the top and bottom boundary layers: the depth range
        next to each plate where the distance to the nearest fixed point
        exceeds ``max(LAYER_TOL, 10 * bulk["distance"])``.
    status : str
        ``"unique"``; ``"non-unique"`` (different solutions found, a
        mirror-symmetric problem with an asymmetric solution, or a transition
        layer between two fixed points that is free to move); ``"transition"``
        (the two halves of the slab approach different fixed points, but the
        Newton matrix is not near-singular: the layer is pinned, and the
        bulk is not one fixed point); ``"singular"``
        (near-singular Newton matrix: a family of solutions, or one about to
        branch); ``"not converged"``; ``"methods disagree"``.
    messages : tuple of str
        What the checks found.
    convergence : dict
        Iterations and residuals of both methods, their difference,
        ``sigma_min`` of the Newton matrix, and the mesh and window errors of
        ``sigma_zz`` and of the bulk parameters when ``check=True``.
    alternatives : tuple of ndarray
        Other solutions found (densities shaped like ``P``) when the answer
        is not unique.
    """

    label: str
    star: Star = field(repr=False)
    depth: float
    m: np.ndarray
    z: np.ndarray
    P: np.ndarray
    sigma_zz: np.ndarray
    sigma_xz: np.ndarray
    sigma_xx: np.ndarray
    drift: dict[str, float]
    nearest: dict[str, np.ndarray] = field(repr=False)
    bulk: dict[str, Any]
    layers: tuple[float, float]
    status: str
    messages: tuple[str, ...]
    convergence: dict[str, Any] = field(repr=False)
    alternatives: tuple[np.ndarray, ...] = field(default=(), repr=False)

    @property
    def unique(self) -> bool:
        """True when the checks found one, well-conditioned answer."""
        return self.status == "unique"

    def bulk_fixed_point(self) -> FixedPoint:
        """The homogeneous fixed point the bulk approaches, from its fitted parameters.

        Raises
        ------
        ValueError
            When the answer is not unique (the bulk is then not one fixed point).
        """
        if not self.unique:
            raise ValueError(
                f"the slab's answer is {self.status!r}: no single fixed point is selected"
            )
        b = self.bulk
        if not self.star.level_shift:
            return sixfold(b["a"], b["theta0"])
        N = self.star.n_dirs // 4
        if b["j"] == 0:
            return isotropic(N, b["p"], s=self.star.s)
        j = int(b["j"])
        if j < 2 * N:
            return anisotropic(N, j, b["p"], phase=b["phase"], x0=b["x0"], s=self.star.s)
        return anisotropic(N, j, b["p"], x0=b["x0"], s=self.star.s)

    def to_xarray(self):
        """The densities, stresses and nearest fixed points as an ``xarray.Dataset`` on ``z``."""
        import xarray as xr

        n = np.arange(1, self.star.n_dirs + 1)
        data = {
            "P": (
                ("z", "n", "m"),
                self.P,
                {"long_name": "chain density P[n, m]", "units": "1/lambda"},
            ),
            "sigma_zz": ("z", self.sigma_zz),
            "sigma_xz": ("z", self.sigma_xz),
            "sigma_xx": ("z", self.sigma_xx),
        }
        for key, value in self.nearest.items():
            data[f"nearest_{key}"] = (
                "z",
                np.asarray(value, dtype=str if key == "family" else float),
            )
        attrs = {"label": self.label, "status": self.status, "depth": self.depth}
        attrs.update(
            {f"bulk_{k}": (v if isinstance(v, str) else float(v)) for k, v in self.bulk.items()}
        )
        attrs["layer_top"], attrs["layer_bottom"] = map(float, self.layers)
        return xr.Dataset(data, coords={"z": self.z, "n": n, "m": self.m}, attrs=attrs)

    def plot(self, ax=None, *, what: str = "densities"):
        """Densities (``what="densities"``) or the distance to the nearest fixed point
        (``what="distance"``) against ``z``.

        Returns the axes.
        """
        import matplotlib.pyplot as plt

        if what not in ("densities", "distance"):
            raise ValueError(f"what must be 'densities' or 'distance', got {what!r}")
        if ax is None:
            _, ax = plt.subplots()
        if what == "distance":
            ax.semilogy(self.z, self.nearest["distance"])
            ax.set_ylabel("distance to the nearest fixed point")
        else:
            f = self.star.levels(self.m)
            share = (self.P * f).max(axis=0)
            biggest = np.argsort(share.ravel())[::-1][:8]
            floor = 1e-8 * float(self.P.max())  # densities below are drawn at the floor
            for flat in biggest:
                n, k = np.unravel_index(flat, share.shape)
                name = f"n={(n + 1) % self.star.n_dirs}" + (
                    f", m={self.m[k]}" if self.star.level_shift else ""
                )
                ax.semilogy(self.z, np.maximum(self.P[:, n, k], floor), label=name)
            ax.set_ylim(floor, None)
            ax.set_ylabel("density P[n, m] (paper's n)")
            ax.legend(fontsize="small")
        ax.set_xlabel("depth z / lambda")
        ax.set_title(self.label, fontsize="small")
        return ax


#: Fixed points nearer than this (stress-weighted distance) count as approached.
NEAR_TOL = 0.05


def _transition(star: Star, m: np.ndarray, P: np.ndarray, nearest: dict, z: np.ndarray) -> str:
    """A transition layer between two different fixed points, one in each half of the slab.

    Both conservation laws hold across such a layer, so nothing but the
    (exponentially weak) pull of the plates fixes where it sits. The states
    nearest to a fixed point in the two halves are compared: if they differ
    (stress-weighted) by more than ``max(1e-2, 10 x`` their distances to
    their fixed points), they lie near two different fixed points. Returns a
    message, or ``""`` when the two halves approach the same fixed point.
    """
    dist = np.where(np.isfinite(nearest["distance"]), nearest["distance"], np.inf)
    half = z <= z[-1] / 2
    i1 = int(np.argmin(np.where(half, dist, np.inf)))
    i2 = int(np.argmin(np.where(~half, dist, np.inf)))
    if not (dist[i1] < NEAR_TOL and dist[i2] < NEAR_TOL):
        return ""
    f = star.levels(m)
    gap = float(np.sum(f * np.abs(P[i1] - P[i2])) / np.sum(f * P[i1]))
    if gap <= max(1e-2, 10 * max(dist[i1], dist[i2])):
        return ""
    keys = ("a", "theta0") if not star.level_shift else ("j", "p", "x0", "phase")
    what = [", ".join(f"{k}={nearest[k][i]:.4g}" for k in keys) for i in (i1, i2)]
    return (
        f"the slab passes from one fixed point ({what[0]} at z={z[i1]:.3g}) to another "
        f"({what[1]} at z={z[i2]:.3g}; the states differ by {gap:.3g}) with the same "
        "stresses"
    )


def _bulk(
    nearest: dict[str, np.ndarray], z: np.ndarray
) -> tuple[dict[str, Any], tuple[float, float]]:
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


def nonlinear_slab(
    model: Star,
    depth: float,
    top: Mapping | np.ndarray,
    bottom: Mapping | np.ndarray | str | None = None,
    *,
    levels: tuple[int, int] | None = None,
    window_tol: float = 1e-4,
    h_min: float = 0.05,
    h_max: float = 0.5,
    tol: float = 1e-12,
    check: bool = True,
    relax_check: bool = True,
    progress: Callable[[str], None] | None = None,
) -> NonlinearSlab:
    """Solve the ``x``-independent nonlinear slab and find the fixed point its bulk selects.

    Parameters
    ----------
    model : Star
        :func:`fixedpoints.sixfold_star` or :func:`fixedpoints.fourfold_star`.
    depth : float
        Slab thickness ``d > 0`` (units of ``lambda``).
    top : mapping or ndarray
        Ingoing (downward) densities at ``z = 0``: ``{(n, m): value}``
        (6-fold: ``{n: value}``) in the paper's indexing, ``theta_n = (n -
        1/2) pi/(2N)`` with ``n`` modulo ``4N``, so ``n = 0, 1`` are the two
        downward directions next to the vertical (array index
        ``(n - 1) mod n_dirs``; :mod:`fixedpoints.nonlinear.plates`), or an array of
        shape ``(n_dirs, len(levels))``. Densities not given are zero.
    bottom : mapping, ndarray, "mirror", "reflecting" or None
        Ingoing (upward) densities at ``z = d`` as for ``top``; ``None``: an
        absorbing bottom (all zero); ``"mirror"``: the reflection of ``top``
        through the horizontal (the paper's BC1/BC2 bottoms); ``"reflecting"``:
        a specular plate, each upward chain leaves with the density of the
        downward chain with the same angle that arrives there.
    levels : (int, int), optional
        The window ``(m_lo, m_hi)`` (4N-fold only). Default: from the
        strongest loaded level ``m*``, ``m_hi = m* + 3`` and ``m_lo`` the level
        where ``xi^(m_lo - m*) < window_tol``.
    window_tol : float
        Stress tolerance of the default window's weak end.
    h_min, h_max : float
        Mesh spacing at the plates and in the bulk (:func:`slab_mesh`).
    tol : float
        Residual tolerance of both solvers, relative to the largest prescribed density.
    relax_check : bool
        Also solve by pseudo-transient relaxation and compare (default). With
        ``False`` only Newton runs, and the methods are not compared.
    check : bool
        Also solve on the mesh with twice the spacing and (4N-fold) on a
        window two levels shorter at the weak end, and report the changes of
        ``sigma_zz`` and of the bulk parameters in ``convergence``.
    progress : callable, optional
        Called with a status line as the solve goes on (the depth the
        continuation tries, its Newton iterations so far and residual; the
        relaxation; the same for the ``check`` re-solves). Changes nothing else.

    Returns
    -------
    NonlinearSlab

    Warns
    -----
    SelectionWarning
        When the answer is not unique, the Newton matrix is near-singular, a
        method did not converge, or the methods disagree.

    Notes
    -----
    Both solvers use the box scheme of :mod:`fixedpoints.nonlinear.boxscheme` on each
    closed sub-network of chains separately, with the conservative weak-end
    closure of :func:`fixedpoints.boltzmann.rhs`, so ``sigma_zz`` and
    ``sigma_xz`` are constant in ``z`` to the residual. Non-uniqueness is
    looked for three ways: Newton (continuation) and relaxation (from rest)
    reaching different solutions; a problem symmetric under the reflection
    ``z -> d - z`` (``bottom`` the mirror of ``top``) whose solution is not
    symmetric, so that its reflection is a second solution; and a Newton
    matrix whose smallest singular value is below :data:`SINGULAR_TOL`.
    """
    if not isinstance(model, Star):
        raise TypeError(
            f"model must be a Star (sixfold_star() or fourfold_star(N)), got {type(model).__name__}"
        )
    if progress is not None and not callable(progress):
        raise TypeError(f"progress must be callable or None, got {type(progress).__name__}")
    tell = progress if progress is not None else (lambda text: None)
    star = model
    depth = positive(depth, "depth")
    tol = tolerance(tol, "tol")
    window_tol = tolerance(window_tol, "window_tol")
    if isinstance(bottom, str) and bottom not in ("mirror", "reflecting"):
        raise ValueError(
            f"bottom must be a mapping, an array, 'mirror', 'reflecting' or None, got {bottom!r}"
        )
    m = _window(star, top, levels, window_tol)
    P_top = plate_densities(star, top, m, "top")
    if not P_top.any():
        raise ValueError("top must prescribe at least one positive ingoing density")
    reflect = None
    if isinstance(bottom, str):
        P_bot = mirror_plate(star, P_top) if bottom == "mirror" else np.zeros_like(P_top)
        if bottom == "reflecting":
            reflect = mirror_plate(star, np.arange(star.n_dirs))
    else:
        P_bot = plate_densities(star, bottom, m, "bottom")
    mesh = {"h_min": h_min, "h_max": h_max}
    z_final = slab_mesh(depth, **mesh)
    M = m.size
    # A specular plate links each upward chain to a downward one of the other
    # sub-network (4N-fold): solve them together.
    components = [np.arange(star.n_dirs * M)] if reflect is not None else _components(star, M)
    label = _label(star, depth, top, bottom)

    P_newton = np.zeros((z_final.size, star.n_dirs, M))
    P_relax = np.zeros_like(P_newton)
    infos: dict[str, list] = {"newton": [], "relax": []}
    messages: list[str] = []
    sigma_min = np.inf
    for chains in components:

        def problem_at(z, t, b, chains=chains):
            return BoxProblem(star, z, M, chains, t, b, reflect)

        if not (P_top.ravel()[chains].any() or P_bot.ravel()[chains].any()):
            continue  # an unloaded sub-network stays empty
        Pn, zn, info_n = _continue(problem_at, star, m, P_top, P_bot, depth, mesh, tol, tell)
        pr = problem_at(z_final, P_top, P_bot)
        if relax_check or not info_n.converged:
            tell(f"relaxation of the slab of depth {depth:g} from rest")
            fp = _start(star, m, P_top)
            xr, info_r = relax(pr, pr.pack(np.repeat(fp.P[None], z_final.size, axis=0)), tol=tol)
        else:
            xr, info_r = pr.pack(Pn), SolveInfo(True, 0, info_n.residual, "not run")
        if info_n.converged:
            xn = pr.pack(Pn)
        elif info_r.converged:
            # Continuation failed: Newton from the relaxed state, so that the
            # Newton matrix at a solution can still be examined.
            messages.append(
                f"Newton continuation failed ({info_n.message}); "
                "Newton restarted from the relaxed solution"
            )
            xn, info_n = newton(pr, xr, tol=tol)
        else:
            xn = pr.pack(_remap(zn, Pn, z_final))
        if info_n.converged:
            sigma_min = min(sigma_min, smallest_singular_value(pr, xn))
        P_newton.reshape(z_final.size, -1)[:, chains] = xn.reshape(z_final.size, -1)
        P_relax.reshape(z_final.size, -1)[:, chains] = xr.reshape(z_final.size, -1)
        infos["newton"].append(info_n)
        infos["relax"].append(info_r)

    converged_n = all(i.converged for i in infos["newton"])
    converged_r = all(i.converged for i in infos["relax"])
    scale = float(P_newton.max())
    difference = float(np.max(np.abs(P_newton - P_relax)) / scale)
    alternatives: list[np.ndarray] = []
    status = "unique"
    if not converged_n:
        status = "not converged"
        messages.append(
            "Newton: " + "; ".join(i.message for i in infos["newton"] if not i.converged)
        )
    if not converged_r:
        messages.append(
            "relaxation: " + "; ".join(i.message for i in infos["relax"] if not i.converged)
        )
    if converged_n and converged_r and difference > AGREE_TOL:
        status = "non-unique"
        alternatives.append(P_relax)
        messages.append(
            "Newton and relaxation reached different solutions "
            f"(max difference {difference:.3g} of the largest density)"
        )
    if isinstance(bottom, str) and bottom == "mirror" and converged_n:
        flipped = mirror_plate(star, np.moveaxis(P_newton[::-1], 0, 1))
        flipped = np.moveaxis(flipped, 0, 1)
        z_mirror = depth - z_final[::-1]
        flipped = _remap(z_mirror, flipped, z_final)
        asym = float(np.max(np.abs(flipped - P_newton)) / scale)
        if asym > 1e3 * AGREE_TOL:
            status = "non-unique"
            alternatives.append(flipped)
            messages.append(
                f"the plate conditions are mirror images but the solution is not symmetric under "
                f"z -> d - z (difference {asym:.3g}): its reflection is a second solution"
            )
    nearest = fit_fixed_points(star, m, P_newton)
    transition = _transition(star, m, P_newton, nearest, z_final)
    if converged_n and transition and status == "unique":
        # Free to move (near-singular Newton matrix): a family. Otherwise the
        # layer is pinned (by symmetry, say) but the bulk is still not one point.
        free = sigma_min < TRANSITION_SINGULAR_TOL
        status = "non-unique" if free else "transition"
        messages.append(
            transition
            + (
                ": the transition layer between them can sit anywhere but for an "
                "exponentially weak pull of the plates"
                if free
                else ": the layer is pinned (the Newton matrix is not near-singular), "
                "but no single fixed point is selected"
            )
            + f" (sigma_min / max|J| = {sigma_min:.2g})"
        )
    if converged_n and sigma_min < SINGULAR_TOL and status == "unique":
        status = "singular"
        messages.append(
            f"near-singular Newton matrix (sigma_min / max|J| = {sigma_min:.3g}): a family of "
            "solutions (a transition layer free to move) or a branch point"
        )
    if converged_n and not converged_r and status == "unique":
        status = "methods disagree"
    sigma_zz, sigma_xz, sigma_xx = star.stress(m, P_newton)
    s_ref = float(np.max(np.abs(sigma_zz)))
    drift = {
        "zz": float(np.max(np.abs(sigma_zz - sigma_zz[0])) / s_ref),
        "xz": float(np.max(np.abs(sigma_xz - sigma_xz[0])) / s_ref),
    }
    bulk, layers = _bulk(nearest, z_final)
    convergence: dict[str, Any] = {
        "newton_iterations": sum(i.iterations for i in infos["newton"]),
        "newton_residual": max((i.residual for i in infos["newton"]), default=0.0),
        "relax_steps": sum(i.iterations for i in infos["relax"]),
        "relax_residual": max((i.residual for i in infos["relax"]), default=0.0),
        "methods_difference": difference,
        "sigma_min": float(sigma_min),
        "nodes": int(z_final.size),
    }
    if check and status == "unique":
        convergence.update(
            _refinement(
                star,
                depth,
                top,
                bottom,
                m,
                levels,
                window_tol,
                h_min,
                h_max,
                tol,
                sigma_zz[0],
                bulk,
                tell,
            )
        )
    if status != "unique":
        warnings.warn(f"{label}: {status}: " + " ".join(messages), SelectionWarning, stacklevel=2)
    return NonlinearSlab(
        label=label,
        star=star,
        depth=depth,
        m=m,
        z=z_final,
        P=P_newton,
        sigma_zz=sigma_zz,
        sigma_xz=sigma_xz,
        sigma_xx=sigma_xx,
        drift=drift,
        nearest=nearest,
        bulk=bulk,
        layers=layers,
        status=status,
        messages=tuple(messages),
        convergence=convergence,
        alternatives=tuple(alternatives),
    )


def _window(star: Star, top, levels, window_tol: float) -> np.ndarray:
    if not star.level_shift:
        if levels is not None and tuple(levels) != (0, 0):
            raise ValueError(
                f"the 6-fold model has the single level m = 0, got levels = {levels!r}"
            )
        return np.array([0])
    if levels is not None:
        if len(levels) != 2:
            raise ValueError(f"levels must be a pair (m_lo, m_hi), got {levels!r}")
        m_lo, m_hi = integer(levels[0], "levels[0] (m_lo)"), integer(levels[1], "levels[1] (m_hi)")
        if m_hi < m_lo + 3:
            raise ValueError(
                f"levels must span at least 4 levels (m_hi >= m_lo + 3), got {levels!r}"
            )
        return np.arange(m_lo, m_hi + 1)
    if not isinstance(top, Mapping):
        raise ValueError(
            "an array top needs levels=(m_lo, m_hi) to say which levels its columns are"
        )
    loaded = [integer(k[1], "top level m") for k in top if isinstance(k, tuple) and len(k) == 2]
    if not loaded:
        raise TypeError("top keys must be (n, m) pairs for the 4N-fold model")
    m_star = max(loaded)
    m_lo = min(min(loaded), m_star - math.ceil(math.log(1 / window_tol) / math.log(star.xi)))
    return np.arange(m_lo, m_star + 4)


def _label(star: Star, depth: float, top, bottom) -> str:
    def text(spec) -> str:
        if spec is None:
            return "absorbing"
        if isinstance(spec, str):
            return spec
        if isinstance(spec, Mapping):
            return "{" + ", ".join(f"{k}: {v:g}" for k, v in spec.items()) + "}"
        return "array"

    return f"{star.n_dirs}-fold slab d={depth:g}, top {text(top)}, bottom {text(bottom)}"


def _refinement(
    star, depth, top, bottom, m, levels, window_tol, h_min, h_max, tol, s_zz, bulk, tell
) -> dict:
    """Changes of ``sigma_zz`` and the bulk on twice the spacing and two weak levels fewer."""
    out = {}
    keys = [k for k in ("a", "theta0", "p", "x0") if k in bulk]
    variants = {
        "mesh": {
            "levels": (int(m[0]), int(m[-1])) if star.level_shift else None,
            "h_min": 2 * h_min,
            "h_max": 2 * h_max,
        }
    }
    if star.level_shift:
        variants["window"] = {"levels": (int(m[0]) + 2, int(m[-1])), "h_min": h_min, "h_max": h_max}
    for name, kw in variants.items():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", SelectionWarning)
            other = nonlinear_slab(
                star,
                depth,
                top,
                bottom,
                window_tol=window_tol,
                tol=tol,
                check=False,
                relax_check=False,
                progress=lambda text, name=name: tell(f"{name} check: {text}"),
                **kw,
            )
        out[f"{name}_error_sigma_zz"] = float(abs(other.sigma_zz[0] - s_zz) / abs(s_zz))
        out[f"{name}_error_bulk"] = {
            k: float(abs(other.bulk.get(k, np.nan) - bulk[k])) for k in keys
        }
    return out


def closed_fixed_point(
    fixed_point: FixedPoint, *, tol: float = 1e-13, max_iter: int = 50
) -> FixedPoint:
    """The homogeneous fixed point of the closed window nearest to ``fixed_point``.

    A family member is an exact fixed point of the infinite ladder, not of
    the window closed conservatively (:func:`fixedpoints.boltzmann.rhs`),
    whose last levels differ. Gauss-Newton with least-squares steps (the
    Jacobian is singular along the family) moves it onto
    ``F_closed(P) = 0``; a slab whose plates carry its ingoing densities then
    sits exactly on it, and its linear response (with the conservative
    closure of :func:`fixedpoints.boltzmann.jacobian`) is the exact
    linearisation of the nonlinear slab. 6-fold points are returned unchanged.
    The step is halved until ``|F|`` falls (measured: the full step from the
    8-fold ``j = 1``, ``p = 10`` member overshoots by seven orders).

    Raises
    ------
    ValueError
        If the iteration does not reach ``max |F| <= tol * max P``.
    """
    if not fixed_point.star.level_shift:
        return fixed_point
    star, P = fixed_point.star, np.array(fixed_point.P, dtype=float)
    scale = float(P.max())
    F = rhs(star, P, closure="conservative")
    for _ in range(max_iter):
        if np.max(np.abs(F)) <= tol * scale:
            break
        J = jacobian(star, P, "conservative").toarray()
        step = np.linalg.lstsq(J, -F.ravel(), rcond=1e-13)[0].reshape(P.shape)
        t, norm = 1.0, np.linalg.norm(F)
        while t > 1e-8:  # halve the step until |F| falls
            P_new = np.maximum(P + t * step, 0.0)
            F_new = rhs(star, P_new, closure="conservative")
            if np.linalg.norm(F_new) < (1 - 1e-4 * t) * norm:
                break
            t /= 2
        P, F = P_new, F_new
    else:
        raise ValueError(f"{fixed_point.label}: no fixed point of the closed window found near it")
    change = float(
        np.max(np.abs(P - fixed_point.P) * fixed_point.f) / np.max(fixed_point.P * fixed_point.f)
    )
    return dataclasses.replace(
        fixed_point,
        label=fixed_point.label + " (closed window)",
        P=P,
        remarks=fixed_point.remarks
        + (f"moved onto the closed window's fixed point (stress-weighted change {change:.2g})",),
    )
