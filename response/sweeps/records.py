"""The records a sweep passes from its runner to its store and its dataset.

:class:`SweepSettings` (what every case computes) and :class:`SweepRecord`
(what one case found, its slow modes as :class:`response.modes.records.ModeRecord`
keeping the fields :data:`MODE_FIELDS`). :meth:`SweepRecord.to_dict` and
:meth:`SweepRecord.from_dict` are the store's JSON form
(:mod:`response.sweeps.store`); :func:`response.sweeps.dataset.records_to_dataset`
turns the records into arrays.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from fixedpoints.reprs import ShortRepr
from response.modes import MAX_SLOW_LEVELS, ModeRecord

__all__ = [
    "FAR_FIELD_PEAK_Z",
    "FAR_FIELD_Z",
    "MODE_FIELDS",
    "QUANTITIES",
    "STATUSES",
    "SweepRecord",
    "SweepSettings",
]

#: What a case can compute: the slow modes always, the kernel and its peaks, and the far
#: field (:func:`response.far_field`) from the case's own slow modes and its peaks, on request.
QUANTITIES = ("modes", "kernel", "far_field")
#: Depths of the far field (units of ``lambda``): nine geometric from ``1e3`` to ``1e5``
#: (a factor ``10^(1/4)`` apart), where every fast mode has decayed; the width law is
#: fitted over all of them. Five depths (a factor ``10^(1/2)``) are too few for the peak
#: tracks: on the 8-fold ``j = 1`` member at ``p = 10`` the track of the ``c = 0.84`` peak at
#: ``z = 1e3`` is linked to the ``c = 0.03`` one at ``10^3.5`` (width exponent 0.535 +- 0.020
#: of a mislinked track, against 0.5000 on nine depths).
FAR_FIELD_Z = tuple(10.0 ** (3.0 + 0.25 * i) for i in range(9))
#: The far field's depth of the peak count and directions (one of :data:`FAR_FIELD_Z`).
FAR_FIELD_PEAK_Z = 1e4
#: ``status`` of a case.
STATUSES = ("ok", "inadmissible", "invalid", "error")
#: The fields of a slow mode that a sweep keeps, in the order of its store's files.
MODE_FIELDS = ("subnetwork", "side", "kind", "power", "c", "D", "b", "converged", "n_fit")

_NAN = float("nan")


@dataclass(frozen=True)
class SweepSettings:
    """What every case of a sweep computes, and how (:func:`response.sweeps.runner.sweep`).

    ``cutoff`` is the weak-chain cutoff ``f_min`` of every case (None: none,
    the weak end a truncation); while None it is left out of a case's identity
    in the store and of the dataset's attributes, so that stores and datasets
    made without it are the same as before it existed. ``far_field_z`` holds
    the far field's depths (:data:`FAR_FIELD_Z`) when ``"far_field"`` is in
    ``quantities``, and is None, left out alike, otherwise.
    """

    quantities: tuple[str, ...] = ("modes",)
    tol: float = 1e-4
    window: str = "converge"
    extend: int = 10
    rtol: float = 1e-3
    max_levels: int = MAX_SLOW_LEVELS
    depth: float = 100.0
    n_z: int = 12
    cutoff: float | None = field(default=None, metadata={"omit_none": True})
    far_field_z: tuple[float, ...] | None = field(default=None, metadata={"omit_none": True})

    def depths(self) -> np.ndarray:
        """The kernel's depths: ``n_z`` geometric from 1 to ``depth``."""
        return np.geomspace(1.0, self.depth, self.n_z)


@dataclass(frozen=True, repr=False)
class SweepRecord(ShortRepr):
    """What one case of a sweep found.

    Attributes
    ----------
    key : str
        The case's name (also its file name in the store).
    N, j : int
        ``4N``-fold model, family ``j`` (0: isotropic).
    p : float
        The family parameter ``p`` of the member (for a ``K`` case: the
        ``p`` it was matched at, :data:`response.report.catalogue.MATCHED_P`; NaN
        where no member was built).
    status : {"ok", "inadmissible", "invalid", "error"}
        ``"invalid"``: the constructors refuse the parameters; ``"inadmissible"``:
        the member has ``issues``, or no admissible member of the family has
        the requested ``K``; ``"error"``: a computation raised.
    reason : str
        Why the status is not ``"ok"`` (empty otherwise).
    label : str
        The fixed point's label.
    stress_ratio : float
        ``sigma_xx / sigma_zz`` of the fixed point on its window (for a ``K``
        case: the ``K`` achieved, within
        :data:`fixedpoints.matching.RATIO_RTOL` of the request).
    K : float
        The requested stress ratio (NaN for a ``p`` case).
    x0 : float
        The member's ``x0`` at ``q0 = 1`` (1 for a ``p`` case; NaN for the
        isotropic point and where no member was built).
    normal_p : float
        ``p`` of the member's normal form ``q0 = x0 = 1``
        (:func:`fixedpoints.normal_form`; the member's own ``p`` when it is
        in normal form or isotropic; NaN where the rescaling is undefined,
        ``zeta_j <= 0``).
    classification : str
        One of :data:`response.sweeps.dataset.KINDS` (empty where not computed).
    n_modes, n_top : int
        Slow modes, and those controlled from the top (-1 where not computed).
    converged : bool
        Every slow mode agrees between windows (:attr:`response.SlowModes.converged`).
    window : tuple of int
        ``(m_lo, m_hi)`` of the slow modes' reference window.
    transmitted_modes : float
        Vertical force carried by the slow modes over the injected one.
    modes : tuple of ModeRecord
        Every slow mode, in the order of :func:`response.slow_modes`, with the
        fields :data:`MODE_FIELDS`.
    kernel_transmitted, kernel_error : float
        The kernel's transmitted fraction and largest error estimate
        (:meth:`response.KernelErrors.largest`); NaN without a kernel.
    kernel_converged : bool
        ``kernel_error <= tol``.
    n_peaks : int
        Maxima of ``sigma_zz`` at the deepest depth (-1 without a kernel).
    peak_x_over_z : tuple of float
        Their positions over the depth, increasing.
    width_exponent, width_exponent_error, position_exponent, position_exponent_error : float
        The main peak track's ``width ~ z^b`` and ``|x| ~ z^a`` (NaN where not fitted).
    peaks_converged : bool
        :attr:`response.peaks.analysis.PeakExponents.converged`.
    ff_ok : bool
        The far field was computed (``quantities`` with ``"far_field"``).
    ff_reason : str
        Why not, where :func:`response.far_field` raised (ill-posed
        top-controlled modes, no transmitted force, a grid beyond the size
        limits); empty otherwise.
    ff_transmitted : float
        The slow modes' share of the injected force (the far field's ``transmitted``).
    ff_n_peaks : int
        Maxima of the far field's ``sigma_zz`` at :data:`FAR_FIELD_PEAK_Z` (-1 without it).
    ff_peak_x_over_z : tuple of float
        Their positions over that depth, increasing.
    ff_n_peaks_by_depth : tuple of int
        Maxima at each depth of :data:`FAR_FIELD_Z` (the first, ``z = 1e3``, to
        compare with a kernel of depth 1000).
    ff_width_exponent, ff_width_exponent_error : float
        The main peak track's ``width ~ z^b`` over :data:`FAR_FIELD_Z`
        (:func:`response.analyse_peaks`; 1/2 for drifting Gaussians, 1 for
        Poisson profiles), and its standard error.
    ff_peaks_converged : bool
        :attr:`response.peaks.analysis.PeakExponents.converged` of the far field's fit.
    warnings : tuple of str
        Every distinct warning the case raised, ``"Category: message"``.
    seconds : float
        Wall time of the case.
    """

    key: str
    N: int
    j: int
    p: float
    status: str
    reason: str = ""
    label: str = ""
    stress_ratio: float = _NAN
    K: float = _NAN
    x0: float = _NAN
    normal_p: float = _NAN
    classification: str = ""
    n_modes: int = -1
    n_top: int = -1
    converged: bool = False
    window: tuple[int, int] = (0, 0)
    transmitted_modes: float = _NAN
    modes: tuple[ModeRecord, ...] = ()
    kernel_transmitted: float = _NAN
    kernel_error: float = _NAN
    kernel_converged: bool = False
    n_peaks: int = -1
    peak_x_over_z: tuple[float, ...] = ()
    width_exponent: float = _NAN
    width_exponent_error: float = _NAN
    position_exponent: float = _NAN
    position_exponent_error: float = _NAN
    peaks_converged: bool = False
    ff_ok: bool = False
    ff_reason: str = ""
    ff_transmitted: float = _NAN
    ff_n_peaks: int = -1
    ff_peak_x_over_z: tuple[float, ...] = ()
    ff_n_peaks_by_depth: tuple[int, ...] = ()
    ff_width_exponent: float = _NAN
    ff_width_exponent_error: float = _NAN
    ff_peaks_converged: bool = False
    warnings: tuple[str, ...] = ()
    seconds: float = _NAN

    def to_dict(self) -> dict[str, Any]:
        """The fields as a JSON-ready dict (tuples as lists), the form the store keeps."""
        out = {f.name: getattr(self, f.name) for f in fields(self)}
        out["modes"] = [m.to_dict(MODE_FIELDS) for m in self.modes]
        return {name: list(v) if isinstance(v, tuple) else v for name, v in out.items()}

    @classmethod
    def from_dict(cls, values: dict[str, Any]) -> SweepRecord:
        """The record back from :meth:`to_dict` (a file of :mod:`response.sweeps.store`)."""
        out = dict(values)
        out["modes"] = tuple(ModeRecord.from_dict(m) for m in out.get("modes", ()))
        for name in (f.name for f in fields(cls) if f.type.startswith("tuple")):
            if name in out and name != "modes":
                out[name] = tuple(out[name])
        return cls(**out)
