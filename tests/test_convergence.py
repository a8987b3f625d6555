"""The window-convergence check of a kernel (response.kernels.convergence.window_check)."""

from __future__ import annotations

import numpy as np
import pytest

import fixedpoints as fx
from response import kernel
from response.kernels.convergence import WindowCheck, window_check
from response.util.values import clean


@pytest.fixture(scope="module")
def eightfold_j1():
    fp = fx.anisotropic(2, 1, 10.0, tol=1e-2)
    return fp, kernel(fp, 8.0, z=np.array([2.0, 4.0, 8.0]), window="given")


def test_same_window_gives_no_error(eightfold_j1):
    fp, K = eightfold_j1
    check = window_check(K, fp)
    assert check.window_error < 1e-10 and check.transmitted_error < 1e-10
    assert check.extended_window == (int(fp.m[0]), int(fp.m[-1]))
    assert check.k_sample[0] == 0.0 and 1 < len(check.k_sample) <= 9
    assert "note" not in clean(check)


def test_extended_window_moves_little(eightfold_j1):
    fp, K = eightfold_j1
    ext = fp.with_window(int(fp.m[0]) - 2, int(fp.m[-1]))
    check = window_check(K, ext, n_sample=4)
    assert 0 < check.window_error < 0.1
    assert check.transmitted_extended == pytest.approx(K.transmitted, abs=0.05)


def test_single_level_needs_no_check():
    K = kernel(fx.sixfold(2.0), 8.0, z=np.array([4.0, 8.0]))
    check = window_check(K, None)
    assert check == WindowCheck(0.0, 0.0, note="6-fold: a single level, no truncation")
    assert list(clean(check)) == [
        "window_error",
        "transmitted_error",
        "extended_window",
        "k_sample",
        "note",
    ]
