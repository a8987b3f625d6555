"""The solved nonlinear slab and what it selects: :class:`NonlinearSlab`.

The record :func:`fixedpoints.nonlinear_slab` returns: the densities on the
mesh, the stresses, the nearest homogeneous fixed point at each depth, the
bulk, the layers, the status and the checks, with the selected fixed point
(:meth:`NonlinearSlab.bulk_fixed_point`), an ``xarray`` view and a plot.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from fixedpoints.families import anisotropic, isotropic, sixfold
from fixedpoints.fixedpoint import FixedPoint
from fixedpoints.reprs import ShortRepr
from fixedpoints.star import Star

from .selection import NEAR_TOL

__all__ = ["NonlinearSlab"]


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
        branch); ``"not converged"``; ``"methods disagree"``; ``"window not
        converged"`` (the strong end could not be grown until its top level
        carries less than ``window_tol`` of the stress, or extending an end
        changes ``sigma_zz`` or the bulk by more than ``window_tol``);
        ``"drifting"`` (no homogeneous fixed point is approached: the bulk
        stays ``NEAR_TOL`` or more from the nearest member, and is not at rest).
    messages : tuple of str
        What the checks found.
    convergence : dict
        Iterations, factorisations (``newton_factorisations``, every Newton
        solve counted, and ``relax_factorisations``) and residuals of both
        methods, their difference (``methods_difference``, on the mesh with twice
        the spacing, where the relaxation runs),
        ``sigma_min`` of the Newton matrix; (4N-fold) the window ``(m_lo,
        m_hi)``, the solves it took to grow the strong end and its top level's
        share of the stress; and with ``check=True`` the mesh error and the
        window errors at both ends of ``sigma_zz`` and of the bulk parameters
        (:func:`fixedpoints.nonlinear.window.check_ends`).
    alternatives : tuple of ndarray
        Other solutions found (densities shaped like ``P``) when the answer
        is not unique.
    bottom : str
        The bottom plate's kind: ``"absorbing"``, ``"prescribed"`` (given
        densities), ``"mirror"`` (the reflection of the top plate's) or
        ``"reflecting"`` (specular). The linear response about the slab
        (:func:`response.kernel`) takes its perturbation's bottom condition from it.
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
    bottom: str = "prescribed"

    @property
    def unique(self) -> bool:
        """True when the checks found one, well-conditioned answer."""
        return self.status == "unique"

    def bulk_fixed_point(self) -> FixedPoint:
        """The homogeneous fixed point the bulk approaches, from its fitted parameters.

        Raises
        ------
        ValueError
            When the answer is not unique (the bulk is then not one fixed point),
            in particular when it is ``"drifting"``: the nearest member is
            ``NEAR_TOL`` or more away, so no member is selected.
        """
        if self.status == "drifting":
            raise ValueError(
                f"the slab's answer is 'drifting': its bulk stays {self.bulk['distance']:.3g} "
                f"from the nearest homogeneous fixed point, beyond NEAR_TOL = {NEAR_TOL:g}, so "
                "no fixed point is selected"
            )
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
