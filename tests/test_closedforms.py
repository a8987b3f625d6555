"""The 6-fold closed forms (docs/numerics.rst) and the report's benchmark entry."""

from __future__ import annotations

import math

import pytest

import fixedpoints as fx
from response import kernel
from response.modes.closedforms import sixfold_diffusion, sixfold_speed, sixfold_transmitted
from response.modes.ladder import spectral_gap
from response.report.summary import Benchmark
from response.util.values import clean


def test_values_at_a_2():
    assert sixfold_speed() == pytest.approx(0.5773502691896258, rel=1e-15)
    assert sixfold_diffusion(2.0) == pytest.approx(16 / (15 * math.sqrt(3.0)), rel=1e-15)
    assert sixfold_transmitted(2.0) == 0.75


def test_below_one_and_at_one():
    assert sixfold_diffusion(0.5) < 0  # bottom-controlled
    assert sixfold_transmitted(0.5) == 0.0
    with pytest.raises(ValueError, match="diverges"):
        sixfold_diffusion(1.0)


def test_benchmark_entry_keys():
    entry = Benchmark.sixfold(2.0)
    assert entry.c == sixfold_speed() and entry.D == sixfold_diffusion(2.0)
    # deviations are listed only once measured
    assert list(clean(entry)) == ["c", "D", "transmitted", "note"]
    entry.transmitted_error = 1e-3
    assert list(clean(entry))[-1] == "transmitted_error"
    assert clean(Benchmark.sixfold(1.0))["D"] is None


def test_transmitted_fraction_is_the_thick_slab_limit():
    """1 - a^-2 is approached as the slab thickens: the excess of a slab of depth d decays as
    exp(-g d), g the spectral gap of M(0) (docs/numerics.rst; measured rate between d = 4 and
    8: 1.2377 against g = 1.2372). a = 2, d = 2 transmits 0.766 (0.76613)."""
    fp = fx.sixfold(2.0)
    t = {d: kernel(fp, d, z=[d]).transmitted for d in (2.0, 4.0, 8.0)}
    assert round(t[2.0], 3) == 0.766 and round(t[4.0], 4) == 0.7513
    excess = {d: v - sixfold_transmitted(2.0) for d, v in t.items()}
    assert all(e > 0 for e in excess.values())
    rate = math.log(excess[4.0] / excess[8.0]) / 4.0
    assert rate == pytest.approx(spectral_gap(fp), rel=2e-3)
    assert excess[8.0] == pytest.approx(9.4e-6, rel=0.01)
