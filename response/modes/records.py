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

from fixedpoints.fixedpoint import FixedPoint
from fixedpoints.reprs import ShortRepr

__all__ = ["ModeRecord", "SlowMode", "SlowModeWarning", "SlowModes"]

_NAN = math.nan


class SlowModeWarning(RuntimeWarning):
    """The slow modes did not converge in the window of strength levels."""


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
        ``(m_lo, m_hi)`` of every window used, the fixed point's own first.
    c_windows, D_windows, b_windows : tuple of float
        The fitted values on every window (NaN where the mode was not found).
    kind_windows : tuple of str
        The kind on every window (``""`` where not found).
    converged : bool
        All windows agree on the kind, on ``c`` (absolute ``rtol``) and on
        ``D`` or ``b`` (relative ``rtol``), and every fit is resolved.
    k_valid : float
        Range of validity of the expansion: the largest ``k`` up to which the
        tracked branch matches ``-i c k - D k^2`` (``-i c k - b |k|`` when
        ``power < 3/2``) to :data:`response.modes.fits.K_VALID_RTOL`
        (:func:`response.modes.fits.validity_range`);
        ``k[0]`` (the ladder's largest ``k``) when it holds on the whole ladder,
        0 when it fails already at the smallest ``k``.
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
    injected_force : float
        ``t_z = sum_down f cos^2 theta g`` of the load.
    solvers : tuple of str
        Per sub-network of the reference window, ``"dense"`` or ``"sparse"``:
        how the eigenvalues on the ladder were computed.
    """

    fixed_point: FixedPoint
    modes: tuple[SlowMode, ...]
    zero_modes: tuple[int, ...]
    semisimple: tuple[bool, ...]
    zero_floor: tuple[float, ...]
    windows: tuple[tuple[int, int], ...]
    injected_force: float
    solvers: tuple[str, ...]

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
