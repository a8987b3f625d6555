"""The family catalogue: which fixed point a report family is, and the default report's families."""

from __future__ import annotations

from dataclasses import dataclass

import fixedpoints as fx
from fixedpoints.fixedpoint import FixedPoint
from fixedpoints.matching import stress_ratio_member
from fixedpoints.validate import integer, positive

__all__ = ["FEATURES", "MATCHED_P", "FamilySpec", "default_families"]

#: ``p`` of a member matched by its stress ratio (:attr:`FamilySpec.K`) when
#: :attr:`FamilySpec.p` is None, as in :func:`fixedpoints.matching.stress_ratio_member`.
MATCHED_P = 10.0

#: What the features of a family's figures are, keyed by :attr:`FamilySpec.key`: one line
#: each, drawn under the family's figures and listed under the summary table. The numbers
#: and their evidence are in docs/physics.rst, "What the 8-fold kernels show" (p = 10).
FEATURES: dict[str, str] = {
    "8f-iso": (
        "halo: the true linear response of this degenerate point (where the j-families "
        "branch off), not an artefact; its variance is 0.24 d^3 at every depth, so its width "
        "grows like d^1.5 and not with z: the width exponent fits the near peak only"
    ),
    "8f-j3": (
        "outer stripes: bottom reflections, back up along the bottom-controlled |c| = 1.19, "
        "1.10 modes; the c = 32.8 mode holds only for k < 1.1e-4 and makes no peak"
    ),
    "8f-j5": (
        "negative lobe: the slow mode c = 0.91 (D = 3.0) starts with negative vertical force "
        "(-0.064 of the injected 0.60): the kernel perturbs a pre-stressed state; the lobe is "
        "-0.157 of the peak at every depth, and the total force is the same at every depth"
    ),
    "8f-j7": (
        "second stripe: bottom reflection, up along the bottom-controlled modes c = -1.19, "
        "-1.10, meeting the surface at 2.29 d + 13..27; c = 32.8 holds only for k < 1.1e-4 "
        "(0.3 % of the force, no peak)"
    ),
}


@dataclass(frozen=True)
class FamilySpec:
    """Which fixed point a family is.

    Attributes
    ----------
    model : int
        Number of directions: 6 (the 6-fold star) or ``4N``.
    j : int or None
        ``None`` (or 0) for the isotropic point; else the anisotropic family ``j``.
    a : float or None
        6-fold ``P_down`` (6-fold only).
    p : float or None
        4N-fold ``p > 1`` (4N-fold only). With ``K``: the ``p`` of the matched
        member (the ``p=`` of :func:`fixedpoints.matching.stress_ratio_member`,
        which places the ladder on the closed form; ``None``: :data:`MATCHED_P`).
    symmetric : bool or None
        Passed to :func:`fixedpoints.anisotropic` (``None``: the paper's labels).
    key : str
        Short name, also the family's folder in the report.
    K : float or None
        4N-fold only: the stress ratio ``K = sigma_xx / sigma_zz > 0`` of the
        member, which :meth:`build` then finds with
        :func:`fixedpoints.matching.stress_ratio_member` instead of taking the
        normal form ``q0 = x0 = 1`` at ``p``; the default key ends in
        ``-K<K>``. The isotropic point (``j`` None or 0) has ``K = 1`` only.
    """

    model: int
    j: int | None = None
    a: float | None = None
    p: float | None = None
    symmetric: bool | None = None
    key: str = ""
    K: float | None = None

    def __post_init__(self) -> None:
        if not self.key:
            object.__setattr__(self, "key", self._default_key())

    def _default_key(self) -> str:
        if self.model == 6:
            return f"6f-a{self.a:g}"
        base = f"{self.model}f-" + ("iso" if not self.j else f"j{self.j}")
        if self.j and self.symmetric is False and self.j < self.model // 2:
            base += "-anti"
        if self.K is not None:
            base += f"-K{self.K:g}"
        return base

    @property
    def N(self) -> int | None:
        """``N`` of a ``4N``-fold model (``None`` for 6-fold)."""
        return None if self.model == 6 else self.model // 4

    def build(self, tol: float) -> FixedPoint:
        """The fixed point, on the window of levels that ``tol`` picks.

        With ``K``: the member of family ``j`` whose stress ratio is ``K``
        (:func:`fixedpoints.matching.stress_ratio_member`), or the isotropic
        point when ``j`` is None or 0 and ``K = 1``.

        Raises
        ------
        ValueError, TypeError
            For invalid parameters (from the :mod:`fixedpoints` constructors),
            a ``K`` on the 6-fold star or ``K != 1`` at the isotropic point,
            and a ``K`` that no admissible member of the family reaches (the
            message gives the range reached).
        """
        if self.model == 6:
            if self.K is not None:
                raise ValueError(f"K selects a 4N-fold member, not a 6-fold one, got K = {self.K}")
            return fx.sixfold(self.a)
        if self.model % 4 or self.model < 8:
            raise ValueError(f"model must be 6 or 4N with N >= 2, got {self.model}")
        if self.K is not None:
            return self._matched(tol)
        if not self.j:
            return fx.isotropic(self.N, self.p, tol=tol)
        return fx.anisotropic(self.N, self.j, self.p, self.symmetric, tol=tol)

    def _matched(self, tol: float) -> FixedPoint:
        """The member with stress ratio ``K`` (see :meth:`build`)."""
        K = positive(self.K, "K")
        p = MATCHED_P if self.p is None else self.p
        if not self.j:
            if K != 1.0:
                raise ValueError(
                    "K must be 1 at the isotropic point (j = 0: sigma_xx = sigma_zz on the "
                    f"4N-fold star), got {K:g}"
                )
            return fx.isotropic(self.N, p, tol=tol)
        integer(self.j, "j", lo=1, hi=self.model - 1)  # before the ratio's own checks
        return stress_ratio_member(self.N, self.j, K, p=p, symmetric=self.symmetric, tol=tol)


def default_families(p: float = 10.0) -> list[FamilySpec]:
    """The default report: 6-fold a = 1, 1.5, 2, 3; every 8-fold and 12-fold family.

    8-fold: isotropic, symmetric ``j = 1, 2, 3`` and antisymmetric ``j = 4 .. 7``
    (``j = 2, 4, 6`` are inadmissible at any ``p``). 12-fold: symmetric
    ``j = 1 .. 5`` and antisymmetric ``j = 6 .. 11``; ``j = 3, 9``
    (``zeta_j = 0``) and ``j = 6`` (``|zeta_j| = 2`` with ``q0 = x0 = 1``) are
    inadmissible. Inadmissible members are listed as skipped, with
    ``fp.issues`` as the reason.
    """
    specs = [FamilySpec(6, a=a) for a in (1.0, 1.5, 2.0, 3.0)]
    specs.append(FamilySpec(8, p=p))
    specs += [FamilySpec(8, j=j, p=p) for j in range(1, 8)]
    specs += [FamilySpec(12, j=j, p=p) for j in range(1, 12)]
    return specs
