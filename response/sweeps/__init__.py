"""Sweeps over 4N-fold families: the slow modes, kernels and far fields of many fixed points.

The stage, one module per step: the cases of a grid ``N x j x p`` or
``N x j x K`` (:func:`sweep_cases`) -> each computed by :func:`run_case` on
any executor (:mod:`response.sweeps.runner`) -> kept as it finishes in a
resumable store of JSON files (:mod:`response.sweeps.store`) -> the records
(:mod:`response.sweeps.records`) as an :class:`xarray.Dataset`
(:func:`records_to_dataset`, :mod:`response.sweeps.dataset`) -> phase maps
and slow modes against ``N`` (:mod:`response.sweeps.plot`).
"""

from .dataset import KINDS, records_to_dataset
from .plot import modes_against_n, phase_map, sweep_figure
from .records import (
    FAR_FIELD_PEAK_Z,
    FAR_FIELD_Z,
    MODE_FIELDS,
    QUANTITIES,
    STATUSES,
    SweepRecord,
    SweepSettings,
)
from .runner import run_case, sweep, sweep_cases
from .store import StoreWarning

__all__ = [
    "FAR_FIELD_PEAK_Z",
    "FAR_FIELD_Z",
    "KINDS",
    "MODE_FIELDS",
    "QUANTITIES",
    "STATUSES",
    "StoreWarning",
    "SweepRecord",
    "SweepSettings",
    "modes_against_n",
    "phase_map",
    "records_to_dataset",
    "run_case",
    "sweep",
    "sweep_cases",
    "sweep_figure",
]
