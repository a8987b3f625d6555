"""Wavenumber grid descriptions: what a kernel is asked to be computed on.

:class:`UniformGrid` is one grid ``k_j = 2 pi j / L`` for every depth, all
wavenumbers up to the Nyquist one of the x-spacing, its period doubled (at
most ``max_doublings`` times) while the periodic images exceed ``image_tol``.
:class:`PerDepthGrid` asks for one adaptively refined grid per depth, against
a tolerance ``tol`` (the refinement: :mod:`response.kernels.planning`). Both
start from the one period policy, :func:`starting_period`.

The grid stage, one module per step: a description (here) is planned and
solved (:func:`response.kernels.planning.plan_grids`, on the nested
wavenumbers of :class:`response.kernels.spectra.SpectrumCache`), and every
depth's profile is put on one common x grid
(:func:`response.kernels.assembly.assemble`), refusing beforehand what would
not fit in memory (:mod:`response.kernels.memory`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fixedpoints.validate import integer, positive, real, tolerance

__all__ = ["Grid", "GridWarning", "PerDepthGrid", "UniformGrid", "starting_period"]


class GridWarning(RuntimeWarning):
    """A per-depth grid did not reach its tolerance within the allowed refinements."""


@dataclass(frozen=True)
class UniformGrid:
    """One wavenumber grid for every depth: ``k_j = 2 pi j / L``, ``j = 0 .. n_x / 2``.

    Attributes
    ----------
    period : float, optional
        x-period ``L`` (units of ``lambda``). Default: :func:`starting_period`
        of the deepest requested depth, ``factor max(1, |speed|) max(z, 2 w0, 2)``.
    dx : float, optional
        Largest x-spacing; ``n_x = L / dx`` is rounded up to a power of two.
        Default ``min(w0, min z, 1) / 4`` (``w0 = 0``: ``min(min z, 1) / 4``).
    image_tol : float
        Periodic-images bound (:func:`response.kernels.assembly.images_estimate`,
        relative to the peak): the period is doubled while the estimate exceeds
        it, and a :class:`GridWarning` says when it still does.
    max_doublings : int, optional
        Most doublings of the period; default 3 when ``period`` is None and 0
        when it is given (a given period is used as it is).
    factor, speed : float
        The default period's factor and the fastest peak speed ``|x / z|``
        expected (peaks at ``x = c z`` need ``L > 2 |c| z``).
    """

    period: float | None = None
    dx: float | None = None
    image_tol: float = 1e-4
    max_doublings: int | None = None
    factor: float = 16.0
    speed: float = 0.0

    def __post_init__(self) -> None:
        for name in ("period", "dx"):
            if getattr(self, name) is not None:
                positive(getattr(self, name), name)
        positive(self.image_tol, "image_tol")
        positive(self.factor, "factor")
        real(self.speed, "speed")
        if self.max_doublings is not None:
            integer(self.max_doublings, "max_doublings", lo=0)

    @property
    def doublings(self) -> int:
        """Doublings allowed (``max_doublings`` with its default resolved)."""
        if self.max_doublings is not None:
            return int(self.max_doublings)
        return 3 if self.period is None else 0


@dataclass(frozen=True)
class PerDepthGrid:
    """One adaptively refined wavenumber grid per depth (see :mod:`response.kernels.planning`).

    Attributes
    ----------
    tol : float
        Target error relative to each depth's peak, in ``(0, 1)``: ``tol / 4``
        for the k-truncation, ``tol / 2`` for the periodic images.
    dx : float, optional
        x-spacing of the output profiles; default ``min(w0, z, 1) / 4`` per depth.
    period : float, optional
        Starting period of every depth's grid; default :func:`starting_period`
        per depth with factor 4, ``max(8, 8 w0, 4 z)``.
    """

    tol: float
    dx: float | None = None
    period: float | None = None

    def __post_init__(self) -> None:
        tolerance(self.tol)
        for name in ("period", "dx"):
            if getattr(self, name) is not None:
                positive(getattr(self, name), name)


#: A grid description: what :func:`response.kernels.planning.plan_grids` and
#: :func:`response.kernels.build.kernel` accept.
Grid = UniformGrid | PerDepthGrid


def starting_period(z, w0: float, factor: float, speed: float = 0.0) -> np.ndarray | float:
    """The one period policy: ``L = factor max(1, |speed|) max(z, 2 w0, 2)``.

    A kernel at depth ``z`` is spread over ``|x| ~ max(1, |c|) z`` (``c`` the
    fastest peak speed), a footprint of width ``w0`` over a few ``w0``; the
    factor leaves room for the tails. Uniform grids use ``factor = 16`` on the
    deepest depth, per-depth grids ``factor = 4`` on every depth (their period
    then doubles as the images estimate requires).
    """
    floor = max(2.0 * float(w0), 2.0)
    return factor * max(1.0, abs(float(speed))) * np.maximum(np.asarray(z, dtype=float), floor)
