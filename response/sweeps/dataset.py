"""A sweep's records as an :class:`xarray.Dataset`: one dimension per swept parameter.

:func:`records_to_dataset` turns the :class:`response.sweeps.records.SweepRecord` of
every case of a grid ``N x j x p`` into arrays over ``(N, j, p)``, and the
slow modes (and kernel maxima) of each case into arrays padded along ``mode``
(and ``peak``). Values are plain numbers, flags and strings with a
``long_name`` each, and the settings are attributes, so the dataset saves to
netCDF as it is.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from importlib.metadata import version
from typing import TYPE_CHECKING, Any, get_type_hints

import numpy as np

from fixedpoints.validate import choice
from response.modes import ModeRecord

from .records import SweepRecord, SweepSettings

if TYPE_CHECKING:
    import xarray as xr

__all__ = ["KINDS", "records_to_dataset"]

#: Response types (:attr:`response.modes.records.SlowModes.classification`).
KINDS = ("hyperbolic", "elliptic", "ill-posed", "mixed", "bottom-controlled")

_NAN = float("nan")

#: The variables of a case (dims ``N, j, p``), by name: their long names. Each holds
#: the :class:`SweepRecord` field of its name (but those in :data:`_FIELDS`), its
#: numpy type by the field's type (:data:`_TYPES`).
_CASE_VARS: dict[str, str] = {
    "status": "ok, inadmissible (member has issues), invalid "
    "(parameters refused) or error (a computation raised)",
    "reason": "why the status is not ok",
    "label": "the fixed point",
    "stress_ratio": "sigma_xx / sigma_zz of the fixed point",
    "x0": "x0 of the member at q0 = 1 (NaN: isotropic)",
    "normal_p": "p of the member's normal form q0 = x0 = 1 (NaN: rescaling undefined)",
    "kind": "response type: " + ", ".join(KINDS),
    "n_modes": "slow modes (eigenvalues of M(k) that vanish at k = 0)",
    "n_top": "slow modes controlled from the top",
    "converged": "every slow mode agrees between windows",
    "transmitted_modes": "vertical force carried by the slow modes / injected",
    "warnings": "every distinct warning of the case, ' | '-separated",
    "seconds": "wall time of the case",
}

#: The variables of a case with the kernel, as :data:`_CASE_VARS`.
_KERNEL_VARS: dict[str, str] = {
    "transmitted": "kernel's transmitted vertical force fraction",
    "kernel_error": "largest error estimate of the kernel (relative)",
    "kernel_converged": "kernel_error <= tol",
    "n_peaks": "maxima of sigma_zz at the deepest depth",
    "width_exponent": "main peak track: width ~ z^b",
    "width_exponent_error": "standard error of width_exponent",
    "position_exponent": "main peak track: |x| ~ z^a",
    "position_exponent_error": "standard error of position_exponent",
    "peaks_converged": "width exponent error < 0.05 from >= 3 depths",
}

#: The variables of a case with the far field, as :data:`_CASE_VARS`.
_FAR_FIELD_VARS: dict[str, str] = {
    "ff_ok": "the far field exists (no ill-posed top-controlled mode, force transmitted)",
    "ff_reason": "why the far field does not exist",
    "ff_transmitted": "slow modes' transmitted vertical force fraction (far field)",
    "ff_n_peaks": "maxima of the far field's sigma_zz at z = 1e4",
    "ff_width_exponent": "far field's main peak track: width ~ z^b, z = 1e3 .. 1e5",
    "ff_width_exponent_error": "standard error of ff_width_exponent",
    "ff_peaks_converged": "far field's width exponent error < 0.05 from >= 3 depths",
}

#: The variables of a slow mode (dims ``N, j, p, mode``), as :data:`_CASE_VARS`: each
#: holds the :class:`response.modes.ModeRecord` field of its name without ``mode_``.
_MODE_VARS: dict[str, str] = {
    "c": "peak direction x/z: Im lambda = -c k + ...",
    "D": "Re lambda = -D k^2 + ... (hyperbolic)",
    "b": "Re lambda = -b |k| + ... (elliptic)",
    "mode_kind": "hyperbolic, elliptic or ill-posed",
    "mode_side": "boundary that controls the mode: top or bottom",
    "mode_power": "fitted p of |Re lambda| ~ k^p",
    "mode_converged": "c and D or b agree between windows",
    "mode_subnetwork": "sub-network of the mode",
}

#: The record field of a variable named otherwise.
_FIELDS = {"kind": "classification", "transmitted": "kernel_transmitted"}

#: A record field's numpy type and missing value, by the field's type: floats (NaN),
#: counts (-1), flags (False) and strings (empty; a tuple of them is joined by ' | ').
_TYPES: dict[Any, tuple[type, Any]] = {
    float: (np.float64, _NAN),
    int: (np.int32, -1),
    bool: (np.bool_, False),
    str: (object, ""),
    tuple[str, ...]: (object, ""),
}


def _column(record: type, name: str) -> tuple[str, type, Any]:
    """The field of ``record`` that variable ``name`` holds, its numpy type and missing value."""
    field = _FIELDS.get(name, name.removeprefix("mode_"))
    return (field, *_TYPES[get_type_hints(record)[field]])


#: The third dimension of a sweep: its name and long name.
_PARAMETERS = {
    "p": "family parameter p",
    "K": "stress ratio K = sigma_xx/sigma_zz (requested)",
}


def records_to_dataset(
    records: Sequence[SweepRecord],
    N: Sequence[int],
    j: Sequence[int],
    p: Sequence[float],
    settings: SweepSettings,
    *,
    parameter: str = "p",
) -> xr.Dataset:
    """The records of the grid ``N x j x p`` (in that order) as an :class:`xarray.Dataset`.

    With ``parameter="K"`` the third argument holds the stress ratios
    ``K = sigma_xx / sigma_zz`` of the cases and the third dimension is
    ``K`` (the requested values; each case's ``stress_ratio`` is the one
    achieved), with the member's ``p`` as a per-case variable ``p``.

    Per case (dims ``N, j, p``): ``status`` and ``reason``, ``label``,
    ``stress_ratio``, ``x0``, ``normal_p``, ``kind``, ``n_modes``, ``n_top``, ``converged``,
    ``transmitted_modes``, ``window_m_lo``, ``window_m_hi``, ``seconds``;
    per slow mode (dims ``N, j, p, mode``, padded to the most modes of any
    case): ``c``, ``D``, ``b``, ``mode_kind``, ``mode_side``, ``mode_power``,
    ``mode_converged``, ``mode_subnetwork``; with the kernel also
    ``transmitted``, ``kernel_error``, ``kernel_converged``, ``n_peaks``,
    ``width_exponent(_error)``, ``position_exponent(_error)``,
    ``peaks_converged`` and ``peak_x_over_z`` (dims ``N, j, p, peak``); with
    the far field ``ff_ok``, ``ff_reason``, ``ff_transmitted``,
    ``ff_n_peaks``, ``ff_width_exponent(_error)``, ``ff_peaks_converged`` and
    ``ff_peak_x_over_z`` (dims ``N, j, p, ff_peak``) and
    ``ff_n_peaks_by_depth`` (dims ``N, j, p, ff_z``).
    Where a value is missing (a case not ok, a padded mode) floats are NaN,
    counts -1, flags False and strings empty; ``status`` says why. Every
    variable has a ``long_name``; the settings are attributes, so
    ``ds.to_netcdf(path)`` works as it is.
    """
    import xarray as xr

    parameter = choice(parameter, "parameter", tuple(_PARAMETERS))
    shape = (len(N), len(j), len(p))
    if len(records) != math.prod(shape):
        raise ValueError(f"need {math.prod(shape)} records for the grid, got {len(records)}")
    grid = np.empty(shape, dtype=object)
    for i, rec in enumerate(records):
        grid[np.unravel_index(i, shape)] = rec
    dims = ("N", "j", parameter)
    data: dict[str, Any] = {}

    def fill(spec: dict[str, str]) -> None:
        for name, text in spec.items():
            field, dtype, _ = _column(SweepRecord, name)
            arr = np.empty(shape, dtype=dtype)
            for idx, rec in np.ndenumerate(grid):
                v = getattr(rec, field)
                arr[idx] = " | ".join(v) if isinstance(v, tuple) else v
            data[name] = (dims, arr, {"long_name": text})

    fill(_CASE_VARS)
    if parameter == "K":
        fill({"p": "p of the member, matched at this p (NaN: none built)"})
    for end, pos in (("lo", 0), ("hi", 1)):
        arr = np.array(
            [r.window[pos] if r.n_modes >= 0 else -1 for r in grid.ravel()], dtype=np.int32
        ).reshape(shape)
        data[f"window_m_{end}"] = (dims, arr, {"long_name": f"m_{end} of the slow modes' window"})

    n_mode = max([1] + [len(r.modes) for r in records])
    for name, text in _MODE_VARS.items():
        field, dtype, missing = _column(ModeRecord, name)
        arr = np.full((*shape, n_mode), missing, dtype=dtype)
        for idx, rec in np.ndenumerate(grid):
            for m, mode in enumerate(rec.modes):
                arr[(*idx, m)] = getattr(mode, field)
        data[name] = ((*dims, "mode"), arr, {"long_name": text})

    coords: dict[str, Any] = {}

    def peaks(name: str, dim: str, text: str) -> None:
        """The positions ``name`` of every case, padded with NaN along ``dim``."""
        n_peak = max([1] + [len(getattr(r, name)) for r in records])
        arr = np.full((*shape, n_peak), _NAN)
        for idx, rec in np.ndenumerate(grid):
            arr[idx][: len(getattr(rec, name))] = getattr(rec, name)
        data[name] = ((*dims, dim), arr, {"long_name": text})
        coords[dim] = (dim, np.arange(n_peak, dtype=np.int32))

    if "kernel" in settings.quantities:
        fill(_KERNEL_VARS)
        peaks("peak_x_over_z", "peak", "maxima of sigma_zz at the deepest depth: x / z, increasing")
    if "far_field" in settings.quantities:
        fill(_FAR_FIELD_VARS)
        peaks(
            "ff_peak_x_over_z",
            "ff_peak",
            "maxima of the far field's sigma_zz at z = 1e4: x / z, increasing",
        )
        arr = np.full((*shape, len(settings.far_field_z)), -1, dtype=np.int32)
        for idx, rec in np.ndenumerate(grid):
            arr[idx][: len(rec.ff_n_peaks_by_depth)] = rec.ff_n_peaks_by_depth
        data["ff_n_peaks_by_depth"] = (
            (*dims, "ff_z"),
            arr,
            {"long_name": "maxima of the far field's sigma_zz at each far-field depth"},
        )
        coords["ff_z"] = ("ff_z", np.asarray(settings.far_field_z), {"long_name": "far-field z"})

    coords |= {
        "N": ("N", np.asarray(N, dtype=np.int32), {"long_name": "4N-fold model"}),
        "j": ("j", np.asarray(j, dtype=np.int32), {"long_name": "family j (0: isotropic)"}),
        parameter: (parameter, np.asarray(p, dtype=float), {"long_name": _PARAMETERS[parameter]}),
        "n_dirs": ("N", 4 * np.asarray(N, dtype=np.int32), {"long_name": "directions 4N"}),
        "mode": ("mode", np.arange(n_mode, dtype=np.int32)),
    }
    attrs = {
        "title": f"DFCN sweep: {_what(settings.quantities)} of 4N-fold families",
        "dfcn_version": _version(),
        "missing_values": "float NaN, count -1, flag False (0), string empty; see status/reason",
        "n_cases": len(records),
        "n_ok": sum(r.status == "ok" for r in records),
        "parameter": parameter,
    }
    for f in dataclasses.fields(settings):
        v = getattr(settings, f.name)
        if v is None:  # an unset optional setting (cutoff): netCDF has no None
            continue
        attrs[f.name] = (
            ",".join(f"{x:g}" if isinstance(x, float) else x for x in v)
            if isinstance(v, tuple)
            else v
        )
    return xr.Dataset(data, coords=coords, attrs=attrs)


def _what(quantities: tuple[str, ...]) -> str:
    """``"slow modes"``, ``"slow modes and kernels"``, ``"slow modes, kernels and far fields"``."""
    names = {"modes": "slow modes", "kernel": "kernels", "far_field": "far fields"}
    parts = [names[q] for q in quantities]
    return parts[0] if len(parts) == 1 else ", ".join(parts[:-1]) + " and " + parts[-1]


def _version() -> str:
    try:
        return version("dfcn")
    except Exception:  # noqa: BLE001
        return "unknown"
