"""The weak-chain cutoff ``f_min``: the weak end as a parameter of the model."""

from __future__ import annotations

import math
import warnings
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

import fixedpoints as fx
from fixedpoints.cutoff import cutoff_level, with_cutoff
from response import kernel, slow_modes, sweep
from response.report.catalogue import FamilySpec
from response.sweeps.records import SweepSettings
from response.sweeps.store import case_path


@pytest.fixture(scope="module")
def j1():
    return fx.anisotropic(2, 1, 10.0)


def test_the_levels_kept_are_those_with_f_m_at_least_f_min(j1):
    xi = j1.star.xi
    # xi**m computed in floating point keeps the level m; between levels the next one up.
    assert cutoff_level(j1, xi**-20, 3) == -20
    assert cutoff_level(j1, 0.999 * xi**-20, 3) == -20
    assert cutoff_level(j1, 1.001 * xi**-20, 3) == -19
    assert cutoff_level(j1, 1.0, 3) == 0
    fp = with_cutoff(j1, xi**-7, 3)
    assert list(fp.m[[0, -1]]) == [-7, 3]
    assert np.all(fp.f >= xi**-7 * (1 - 1e-12))


@pytest.mark.parametrize(
    "bad, error, words",
    [
        (0.0, ValueError, "cutoff must lie in (0, 2]"),
        (-1.0, ValueError, "cutoff must lie in (0, 2]"),
        (2.5, ValueError, "cutoff must lie in (0, 2]"),  # one level only: m = 3, f = 2.83
        (float("nan"), ValueError, "cutoff must be finite"),
        ("0.1", TypeError, "cutoff must be a real number"),
        (True, TypeError, "cutoff must be a real number"),
    ],
)
def test_bad_cutoffs_are_refused_by_every_entry_point(j1, bad, error, words):
    with pytest.raises(error, match=words.replace("(", r"\(").replace("]", r"\]")):
        slow_modes(j1, cutoff=bad)
    with pytest.raises(error, match=words.replace("(", r"\(").replace("]", r"\]")):
        kernel(j1, 10.0, z=[10.0], cutoff=bad)


def test_the_sixfold_model_has_no_weak_end_to_cut():
    with pytest.raises(ValueError, match="cutoff must be None for 6-fold"):
        slow_modes(fx.sixfold(2.0), cutoff=0.5)
    with pytest.raises(ValueError, match="cutoff must be None for 6-fold"):
        kernel(fx.sixfold(2.0), 10.0, z=[10.0], cutoff=0.5)


def test_slow_modes_keep_the_cutoff_and_check_the_strong_end_only(j1):
    xi = j1.star.xi
    S = slow_modes(j1, cutoff=xi**-16)
    assert S.cutoff == xi**-16
    assert S.windows[0][0] == -16
    assert "weak" not in S.window_ends and "both" not in S.window_ends
    assert "strong" in S.window_ends
    assert all(m.changes[0] == 0.0 and "weak" not in m.unconverged for m in S)
    assert slow_modes(j1).cutoff is None


def test_a_cutoff_below_the_converged_weak_end_gives_the_converged_modes(j1):
    """The 8-fold j = 1 modes converge in the window (m_lo = -24 at tol 1e-4 and deeper):
    a cutoff at or below the converged weak end changes them by no more than the policy's
    rtol = 1e-3 (absolute in c, relative in D)."""
    ref = slow_modes(j1)
    cut = slow_modes(j1, cutoff=j1.star.xi ** (ref.windows[0][0] - 6))
    assert ref.converged and cut.converged
    for a, b in zip(ref.top, cut.top, strict=True):
        assert abs(a.c - b.c) <= 1e-3
        assert abs(a.D - b.D) <= 1e-3 * abs(a.D)


def test_twelvefold_j1_modes_are_set_by_the_cutoff():
    """The 12-fold j = 1 modes do not converge as the weak end deepens (the central mode's
    D grows by about 0.55 per level at p = 10): with a cutoff they are a property of the
    model at that cutoff, converged at the strong end, and they differ between cutoffs."""
    fp = fx.anisotropic(3, 1, 10.0)
    xi = fp.star.xi
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # converged: no SlowModeWarning
        a = slow_modes(fp, cutoff=xi**-20)
        b = slow_modes(fp, cutoff=xi**-30)
    assert a.converged and b.converged
    D_a = max(m.D for m in a.top)
    D_b = max(m.D for m in b.top)
    assert D_b > D_a * 1.2


def test_kernel_with_the_cutoff_at_the_tol_window_is_the_default_kernel(j1):
    K0 = kernel(j1, 5.0, z=[5.0])
    lo = K0.settings.window[0]
    K = kernel(j1, 5.0, z=[5.0], cutoff=j1.star.xi**lo)
    assert K.settings.window == K0.settings.window
    assert K.settings.cutoff == j1.star.xi**lo and K0.settings.cutoff is None
    assert K.errors.window == 0.0 and K0.errors.window > 0.0
    assert K.errors.window_strong == K0.errors.window_strong
    np.testing.assert_array_equal(K.sigma_zz, K0.sigma_zz)
    assert K.settings.to_dict()["cutoff"] == K.settings.cutoff


def test_sweep_records_the_cutoff_and_keeps_old_stores(j1, tmp_path):
    spec = FamilySpec(8, j=1, p=10.0)
    plain, cut = SweepSettings(), SweepSettings(cutoff=2.0**-5)
    # Without a cutoff the case identity is what it was before the cutoff existed.
    assert case_path(Path("s"), "k", (spec, plain)).name == "k.e6d65dec7800962c.json"
    assert case_path(Path("s"), "k", (spec, plain)) != case_path(Path("s"), "k", (spec, cut))
    with ThreadPoolExecutor(1) as ex:
        ds = sweep(2, [1], 10.0, executor=ex, cutoff=2.0**-5, store=tmp_path)
        bad = sweep(2, [1], 10.0, executor=ex, cutoff=100.0)
    assert ds.attrs["cutoff"] == 2.0**-5
    assert int(ds.window_m_lo.values.ravel()[0]) == round(math.log(2.0**-5) / math.log(j1.star.xi))
    assert str(bad.status.values.ravel()[0]) == "error"
    assert "cutoff must lie in" in str(bad.reason.values.ravel()[0])
    ds.to_netcdf(tmp_path / "cut.nc")
    with pytest.raises(ValueError, match="cutoff must be > 0"):
        sweep(2, [1], 10.0, cutoff=0.0)
