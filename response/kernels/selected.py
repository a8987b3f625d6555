"""The response of the state a nonlinear slab selects (plate conditions -> kernel).

Two linear responses belong to a solved slab (:func:`fixedpoints.nonlinear_slab`):

* ``kind="real"`` (the default): the response about the slab's own
  ``z``-dependent state ``P(z)``, boundary layers and bottom included
  (:func:`response.kernels.realslab.slab_kernel`); its depth is the slab's;
* ``kind="homogeneous"``: the homogeneous kernel of the fixed point the bulk is
  nearest to (:meth:`~fixedpoints.nonlinear.NonlinearSlab.bulk_fixed_point`,
  on the slab's window of levels), in a slab of its own of depth ``depth``
  (:func:`response.kernel`), which exists only where the bulk selects one
  (status ``"unique"``).

:func:`selected_response` returns a :class:`SelectedResponse` that says which.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from fixedpoints.fixedpoint import FixedPoint
from fixedpoints.nonlinear import NonlinearSlab
from fixedpoints.validate import choice, depths, instance, positive

from .build import kernel
from .realslab import _mapping_load, slab_kernel
from .result import Kernel

__all__ = ["KINDS", "SelectedResponse", "selected_response"]

#: The responses :func:`selected_response` computes.
KINDS = ("real", "homogeneous")


@dataclass(frozen=True, eq=False)
class SelectedResponse:
    """A slab's linear response and what it is the response of.

    Attributes
    ----------
    kind : {"real", "homogeneous"}
        ``"real"``: about the slab's ``z``-dependent state; ``"homogeneous"``:
        about the fixed point its bulk is nearest to.
    kernel : Kernel
        The kernel (``kernel.fixed_point`` is the state linearised about).
    slab : NonlinearSlab
        The slab whose response it is.
    depth : float
        The kernel's deepest depth: the slab's own (``"real"``) or the
        homogeneous slab's.
    """

    kind: str
    kernel: Kernel
    slab: NonlinearSlab
    depth: float

    @property
    def state(self) -> NonlinearSlab | FixedPoint:
        """The state linearised about."""
        return self.kernel.fixed_point

    def describe(self) -> str:
        """Which response this is, and about what state."""
        if self.kind == "real":
            return (
                f"the real-slab kernel, about the z-dependent state of {self.slab.label} "
                f"(bottom at d = {float(self.slab.depth):g})"
            )
        return (
            f"the homogeneous kernel of the nearest fixed point {self.state.label} "
            f"(slab depth {self.depth:g})"
        )

    def to_dict(self) -> dict:
        """Plain values: the kind, the states and the kernel's headline numbers."""
        return {
            "kind": self.kind,
            "slab": self.slab.label,
            "state": self.state.label,
            "depth": self.depth,
            "transmitted": float(self.kernel.transmitted),
            "refine": self.kernel.settings.refine,
            "extrapolated": self.kernel.settings.extrapolated,
            "n_k_solved": int(self.kernel.settings.n_k_solved),
            "errors": self.kernel.errors.to_dict(),
        }


def selected_response(
    slab: NonlinearSlab,
    depth: float | None = None,
    z=None,
    *,
    kind: str = "real",
    load: str | Mapping | np.ndarray = "needle",
    **kernel_options,
) -> SelectedResponse:
    """The linear response of a solved slab: about its own state, or its bulk's fixed point.

    Parameters
    ----------
    slab : NonlinearSlab
        A converged solve of :func:`fixedpoints.nonlinear_slab`.
    depth : float, optional
        The kernel's deepest depth, default the slab's. ``kind="real"``: the
        profiles are those inside the slab down to ``depth <= slab.depth``
        (its bottom stays at ``slab.depth``); ``kind="homogeneous"``: the
        depth of the fixed point's own slab (any positive depth).
    z : array_like, optional
        Depths in ``[0, depth]``; default 100 depths ``depth/100 .. depth``.
    kind : {"real", "homogeneous"}
        Which response (module docstring).
    load : mapping, str or array_like
        As :func:`response.kernels.realslab.slab_kernel` takes it: a plate
        mapping ``{(n, m): weight}`` (6-fold ``{n: weight}``) means the same
        chains for both kinds (the fixed point is taken on the slab's window);
        a name (``"needle"``) is resolved on each state's own densities.
    **kernel_options
        Passed to the kernel (``tol``, ``grid``, ``w0``, ...).

    Raises
    ------
    TypeError
        For a ``slab`` that is not a NonlinearSlab.
    ValueError
        For an unknown ``kind``, a ``depth`` beyond the slab's (``"real"``),
        a slab whose solve has not converged, a load on chains that are not
        ingoing, NaN weights, and (``"homogeneous"``) a slab whose answer is
        not unique: its bulk selects no fixed point.
    """
    instance(slab, "slab", NonlinearSlab)
    kind = choice(kind, "kind", KINDS)
    d = float(slab.depth) if depth is None else positive(depth, "depth")
    if kind == "real":
        if d > float(slab.depth):
            raise ValueError(
                f"depth must lie in (0, {float(slab.depth):g}] for the real-slab kernel (its "
                f"bottom is the slab's, at d = {float(slab.depth):g}), got {d:g}; pass "
                "kind='homogeneous' for a fixed point's slab of another depth"
            )
        zz = np.linspace(d / 100, d, 100) if z is None else depths(z, d)
        K = slab_kernel(slab, zz, load, **kernel_options)
        return SelectedResponse("real", K, slab, d)
    if slab.status == "not converged" or not np.all(np.isfinite(slab.P)):
        raise ValueError(
            f"{slab.label}: the slab's solve has not converged (status {slab.status!r}); it "
            "selects no fixed point"
        )
    fp = slab.bulk_fixed_point()
    options = dict(kernel_options)
    if slab.star.level_shift:
        fp = fp.with_window(int(slab.m[0]), int(slab.m[-1]))
        options.setdefault("window", "given")
    spec = _mapping_load(slab, load) if isinstance(load, Mapping) else load
    return SelectedResponse("homogeneous", kernel(fp, d, z, spec, **options), slab, d)
