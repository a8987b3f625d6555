"""Records of the slow modes: :class:`SlowMode`, :class:`SlowModes` and the plain ModeRecord.

:func:`response.modes.slow.slow_modes` returns a :class:`SlowModes`, one
:class:`SlowMode` per slow branch (see :mod:`response.modes.slow` for the
theory). :class:`ModeRecord` is the one serialisable form of a slow mode:
plain Python values, ``to_dict``/``from_dict``, the whole record in the
report's ``summary.json`` and the fields a sweep keeps
(:data:`response.sweeps.records.MODE_FIELDS`) in its store and dataset.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from fixedpoints.fixedpoint import FixedPoint
from fixedpoints.reprs import ShortRepr
from fixedpoints.validate import positive, tolerance

__all__ = ["ModeRecord", "SlowMode", "SlowModeWarning", "SlowModes", "mode_differences"]

_NAN = math.nan


class SlowModeWarning(RuntimeWarning):
    """A slow mode is not resolved on the ladder, or not converged in the window of levels."""


@dataclass(frozen=True, repr=False)
class SlowMode(ShortRepr):
    """One slow branch ``lambda(k) -> 0`` of a sub-network.

    Attributes
    ----------
    subnetwork : int
        Index into ``Transport.subnetworks`` of the fixed point's own window.
    side : {"top", "bottom"}
        Boundary that controls the mode (see the notes of :mod:`response.modes.slow`).
    kind : {"hyperbolic", "elliptic", "ill-posed"}
        ``"ill-posed"``: anti-diffusive (``D`` or ``b`` of the wrong sign) for
        its controlling side; ``power`` tells whether it is ``k^2`` or ``|k|``.
    power : float
        Fitted exponent ``p`` of ``|Re lambda| ~ k^p``.
    c : float
        Peak direction ``x/z``: ``Im lambda = -c k + ...``.
    D : float
        ``Re lambda = -D k^2 + ...``; NaN when ``power < 3/2``.
    b : float
        ``Re lambda = -b |k| + ...``; NaN when ``power >= 3/2``.
    c_pt, D_pt : float
        The same from degenerate perturbation theory on ``ker M(0)``; NaN
        where the zero eigenvalue is not semisimple or the first order is
        degenerate.
    sigma_zz : complex
        Contribution ``a_j sum f cos^2 theta v_j`` of this mode to
        ``sigma_hat_zz`` as ``k -> 0``, for the load of :func:`response.modes.slow.slow_modes`
        (0 for bottom-controlled modes); ``Im`` is ``O(k)``.
    sigma_k : float
        The ladder ``k`` at which ``sigma_zz`` was evaluated.
    k : tuple of float
        The ladder of wavenumbers.
    eigenvalues : tuple of complex
        ``lambda(k)`` along the ladder (own window).
    n_fit : int
        Ladder points both resolved and asymptotic.
    resolved : bool
        ``n_fit >= 4``; otherwise the fit used the best 4 points and its
        values are not to be trusted. Where perturbation theory applies
        (``D_pt`` finite), an unresolved mode takes ``kind``, ``power = 2``,
        ``c`` and ``D`` from it instead (with a :class:`SlowModeWarning`): for
        the 6-fold ``a >= 3e4`` the slow ``Re lambda = -D k^2`` stays below the
        rounding floor ``10 e0`` of ``M(0)`` wherever the branch is asymptotic
        (``D ~ 2.3 / a^2``, ``e0 ~ eps a``), so no ladder resolves it.
    windows : tuple of (int, int)
        ``(m_lo, m_hi)`` of every window used, the fixed point's own first,
        then those extended at the weak end, then at the strong end
        (:attr:`SlowModes.window_ends` names the end of each).
    c_windows, D_windows, b_windows : tuple of float
        The fitted values on every window (NaN where the mode was not found),
        as fitted: where perturbation theory replaces an unresolved fit (see
        ``resolved``), the mode's ``c`` and ``D`` differ from the first.
    kind_windows : tuple of str
        The kind of the fit on every window (``""`` where not found).
    converged : bool
        The fit is resolved and ``unconverged`` is empty: at both ends every
        window agrees on the kind, on ``c`` (absolute ``rtol``) and on ``D``
        or ``b`` (relative ``rtol``), with every fit resolved.
    k_valid : float
        Range of validity of the expansion: the largest ``k`` up to which the
        tracked branch matches ``-i c k - D k^2`` (``-i c k - b |k|`` when
        ``power < 3/2``) to :data:`response.modes.fits.K_VALID_RTOL`
        (:func:`response.modes.fits.validity_range`);
        ``k[0]`` (the ladder's largest ``k``) when it holds on the whole ladder,
        0 when it fails already at the smallest ``k``.
    unconverged : tuple of str
        The ends (``"weak"``, ``"strong"``) at which the mode is not shown
        converged: the windows extended there differ from the reference (or
        lost the mode, or changed the number of zero modes), or no window
        was compared there (``window="given"`` with ``extend=()`` or
        ``strong=()``). Empty for a converged mode and for the 6-fold model
        (a single level, nothing to truncate).
    changes : tuple of float
        ``(weak, strong)``: the largest spread of ``c`` (absolute), ``D`` and
        ``b`` (relative) between the reference and the windows of that end;
        inf where the mode was lost or changed kind, NaN where no window of
        that end and not the reference resolve it, 0 where no window was
        compared.
    D_drift, b_drift : float
        Change of ``D`` (``b``) per added level between the reference and its
        first weak extension, ``(D_ext - D) / levels``; NaN where there is no
        weak extension, either fit is unresolved or the value is undefined. A mode that does not
        converge as the weak end deepens (the 12-fold ``j = 1`` modes) keeps
        a drift of the same size on every window.
    """

    subnetwork: int
    side: str
    kind: str
    power: float
    c: float
    D: float
    b: float
    c_pt: float
    D_pt: float
    sigma_zz: complex
    sigma_k: float
    k: tuple[float, ...]
    eigenvalues: tuple[complex, ...]
    n_fit: int
    resolved: bool
    windows: tuple[tuple[int, int], ...]
    c_windows: tuple[float, ...]
    D_windows: tuple[float, ...]
    b_windows: tuple[float, ...]
    kind_windows: tuple[str, ...]
    converged: bool
    k_valid: float
    unconverged: tuple[str, ...]
    changes: tuple[float, float]
    D_drift: float
    b_drift: float


@dataclass(frozen=True, repr=False)
class SlowModes(ShortRepr):
    """All slow modes of a fixed point, with a family-level summary.

    Attributes
    ----------
    fixed_point : FixedPoint
        The fixed point on its own window.
    modes : tuple of SlowMode
        Sorted by sub-network, then side (top first), then ``c``.
    zero_modes : tuple of int
        Per sub-network, ``dim ker M(0)^r`` where it stops growing (the
        algebraic multiplicity of the zero eigenvalue).
    semisimple : tuple of bool
        Per sub-network, ``dim ker M(0) == dim ker M(0)^r``.
    zero_floor : tuple of float
        Per sub-network, the size ``e0`` the zero eigenvalues have in
        floating point.
    windows : tuple of (int, int)
        Windows used for the convergence check, own first.
    window_ends : tuple of str
        What each of ``windows`` is: ``"reference"`` (the first), ``"weak"``
        or ``"strong"`` (the end at which it extends the reference), or
        ``"both"`` (both ends at once: ``window="converge"`` where that
        changes nothing, see :mod:`response.modes.policy`).
    injected_force : float
        ``t_z = sum_down f cos^2 theta g`` of the load.
    solvers : tuple of str
        Per sub-network of the reference window, ``"dense"`` or ``"sparse"``:
        how the eigenvalues on the ladder were computed.
    cutoff : float or None
        The weak-chain cutoff ``f_min`` (units of ``f0``) that set the weak end
        of the window (:mod:`fixedpoints.cutoff`), None where the weak end is a
        truncation chosen by the window policy.
    """

    fixed_point: FixedPoint
    modes: tuple[SlowMode, ...]
    zero_modes: tuple[int, ...]
    semisimple: tuple[bool, ...]
    zero_floor: tuple[float, ...]
    windows: tuple[tuple[int, int], ...]
    injected_force: float
    solvers: tuple[str, ...]
    window_ends: tuple[str, ...]
    cutoff: float | None = None

    def __len__(self) -> int:
        return len(self.modes)

    def __iter__(self) -> Iterator[SlowMode]:
        return iter(self.modes)

    def __getitem__(self, i: int) -> SlowMode:
        return self.modes[i]

    @property
    def top(self) -> tuple[SlowMode, ...]:
        """The top-controlled slow modes (those a surface load excites)."""
        return tuple(m for m in self.modes if m.side == "top")

    @property
    def classification(self) -> str:
        """``"ill-posed"`` if any mode is; ``"bottom-controlled"`` if no slow mode is
        controlled from the top; otherwise ``"hyperbolic"``, ``"elliptic"`` or
        ``"mixed"`` after the kinds of the top-controlled modes."""
        if any(m.kind == "ill-posed" for m in self.modes):
            return "ill-posed"
        kinds = {m.kind for m in self.top}
        if not kinds:
            return "bottom-controlled"
        return kinds.pop() if len(kinds) == 1 else "mixed"

    @property
    def directions(self) -> tuple[float, ...]:
        """Peak directions ``x/z = c`` of the top-controlled hyperbolic modes, sorted."""
        return tuple(sorted(m.c for m in self.top if m.kind == "hyperbolic"))

    @property
    def converged(self) -> bool:
        """Every mode converged in the window."""
        return all(m.converged for m in self.modes)

    @property
    def transmitted(self) -> complex:
        """``sum_j sigma_zz_j``: the vertical force the slow modes carry to depth."""
        return complex(sum(m.sigma_zz for m in self.modes))


@dataclass(frozen=True, repr=False, kw_only=True)
class ModeRecord(ShortRepr):
    """One slow mode (:class:`SlowMode`) as plain values, in the order of ``summary.json``.

    A record may keep only some fields (``ModeRecord.of(mode, keep)``, as a
    sweep does); the others hold their default, meaning *not kept*: NaN,
    None or ``()``. Floats are Python floats (NaN where not defined), flags
    Python bools, the per-window values tuples.

    Attributes
    ----------
    c, D, b, kind, side, power, subnetwork, c_pt, D_pt, n_fit, resolved, converged
        As in :class:`SlowMode`.
    c_windows, D_windows, b_windows : tuple of float
        As in :class:`SlowMode`.
    k_valid : float or None
        :attr:`SlowMode.k_valid`: up to which ``k`` the expansion holds (None:
        not kept).
    unconverged : tuple of str
        As in :class:`SlowMode` (``()`` also when not kept).
    D_drift, b_drift : float
        As in :class:`SlowMode`.
    """

    c: float
    D: float
    b: float
    kind: str
    side: str
    power: float
    subnetwork: int
    c_pt: float = _NAN
    D_pt: float = _NAN
    n_fit: int
    resolved: bool | None = None
    converged: bool
    c_windows: tuple[float, ...] = ()
    D_windows: tuple[float, ...] = ()
    b_windows: tuple[float, ...] = ()
    k_valid: float | None = None
    unconverged: tuple[str, ...] = ()
    D_drift: float = _NAN
    b_drift: float = _NAN

    @classmethod
    def of(cls, mode: SlowMode, keep: Sequence[str] | None = None) -> ModeRecord:
        """The record of ``mode``: every field, or only those named in ``keep``."""
        values = {
            "c": float(mode.c),
            "D": float(mode.D),
            "b": float(mode.b),
            "kind": str(mode.kind),
            "side": str(mode.side),
            "power": float(mode.power),
            "subnetwork": int(mode.subnetwork),
            "c_pt": float(mode.c_pt),
            "D_pt": float(mode.D_pt),
            "n_fit": int(mode.n_fit),
            "resolved": bool(mode.resolved),
            "converged": bool(mode.converged),
            "c_windows": tuple(float(v) for v in mode.c_windows),
            "D_windows": tuple(float(v) for v in mode.D_windows),
            "b_windows": tuple(float(v) for v in mode.b_windows),
            "k_valid": float(mode.k_valid),
            "unconverged": tuple(str(e) for e in mode.unconverged),
            "D_drift": float(mode.D_drift),
            "b_drift": float(mode.b_drift),
        }
        return cls(**(values if keep is None else {name: values[name] for name in keep}))

    def to_dict(self, keep: Sequence[str] | None = None) -> dict[str, Any]:
        """JSON-ready fields (tuples as lists): all in declaration order, or ``keep`` in its own."""
        names = [f.name for f in fields(self)] if keep is None else keep
        values = {name: getattr(self, name) for name in names}
        return {name: list(v) if isinstance(v, tuple) else v for name, v in values.items()}

    @classmethod
    def from_dict(cls, values: dict[str, Any]) -> ModeRecord:
        """The record back from :meth:`to_dict` (lists as tuples); fields not given keep defaults.

        Raises
        ------
        TypeError
            If ``values`` names a field the record does not have, or lacks one
            without a default.
        """
        return cls(**{name: tuple(v) if isinstance(v, list) else v for name, v in values.items()})


def mode_differences(
    modes: Sequence[ModeRecord],
    reference: Sequence[ModeRecord],
    *,
    c_rtol: float = 1e-3,
    c_scale: float = 1e-2,
    rate_rtol: float = 1e-2,
) -> list[str]:
    """How the slow modes ``modes`` differ from a ``reference`` set (empty: they agree).

    The two sets agree when they have as many modes controlled from each
    side, and the modes paired side by side by their ``c`` (the assignment
    minimising the total ``|c - c_ref|``) have the same kind, and:

    * where the reference mode is converged:
      ``|c - c_ref| <= c_rtol max(|c_ref|, c_scale)`` (``c_scale`` keeps the
      relative test meaningful for ``c ~ 0``, whose fits are
      rounding-level), ``D`` (or ``b``) within ``rate_rtol`` of the
      reference's, relative, and the mode converged too;
    * where it is not (its window or its fit did not converge, so that its
      values are those of one window among others): the mode is not
      converged either, so that no value is claimed that the reference could
      not confirm.

    Parameters
    ----------
    modes, reference : sequence of ModeRecord
        :meth:`ModeRecord.of` of each :class:`SlowMode`, or records read back
        with :meth:`ModeRecord.from_dict`.
    c_rtol, c_scale, rate_rtol : float, keyword-only
        The tolerances above (``c_rtol``, ``rate_rtol`` in ``(0, 1)``, ``c_scale > 0``).

    Returns
    -------
    list of str
        One line per difference.
    """
    c_rtol, rate_rtol = tolerance(c_rtol, "c_rtol"), tolerance(rate_rtol, "rate_rtol")
    c_scale = positive(c_scale, "c_scale")
    pairs = []
    for side in sorted({m.side for m in (*modes, *reference)}):
        mine = [m for m in modes if m.side == side]
        theirs = [r for r in reference if r.side == side]
        if len(mine) != len(theirs):
            return [f"{len(mine)} {side}-controlled modes against {len(theirs)} in the reference"]
        if mine:
            c = np.array([m.c for m in mine], dtype=float)
            c_ref = np.array([r.c for r in theirs], dtype=float)
            from scipy.optimize import linear_sum_assignment  # not at import: start-up

            rows, cols = linear_sum_assignment(np.abs(c_ref[:, None] - c[None, :]))
            pairs += [
                (theirs[i], mine[j]) for i, j in zip(rows.tolist(), cols.tolist(), strict=True)
            ]
    out = []
    for r, m in pairs:
        name = f"mode c = {r.c:.6g} ({r.kind}, {r.side})"
        if m.kind != r.kind:
            out.append(f"{name}: {m.kind}")
        if r.converged:
            if not abs(m.c - r.c) <= c_rtol * max(abs(r.c), c_scale):
                out.append(f"{name}: c = {m.c:.6g}")
            rate, rate_ref = (m.D, r.D) if math.isfinite(r.D) else (m.b, r.b)
            if not abs(rate - rate_ref) <= rate_rtol * abs(rate_ref):
                out.append(f"{name}: D or b = {rate:.6g} against {rate_ref:.6g}")
            if not m.converged:
                out.append(f"{name}: not converged (unconverged at {', '.join(m.unconverged)})")
        elif m.converged:
            out.append(f"{name}: converged, where the reference is not")
    return out
