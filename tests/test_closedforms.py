"""The 6-fold closed forms (docs/numerics.rst) and the report's benchmark entry."""

from __future__ import annotations

import math

import pytest

from response.modes.closedforms import sixfold_diffusion, sixfold_speed, sixfold_transmitted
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
