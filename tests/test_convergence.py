"""The window-convergence check of a kernel (response.kernels.convergence), at both ends."""

from __future__ import annotations

import numpy as np
import pytest

import fixedpoints as fx
from response import KernelWarning, kernel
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


def _true_error(K, deep) -> float:
    """``max |sigma_zz - sigma_zz_deep| / max |sigma_zz_deep|`` over the depths, on deep's x."""
    out = []
    for i in range(deep.z.size):
        ours = np.interp(deep.x, K.x, K.sigma_zz[i], period=K.period)
        out.append(np.abs(ours - deep.sigma_zz[i]).max() / np.abs(deep.sigma_zz[i]).max())
    return max(out)


def _deep(fp, K, depth, z):
    """``fp`` on ``K``'s window with 6 weak levels and one strong level more. Measured for the
    cases below: against 10 weak and 2 strong levels more, 6e-14 of the peak (p = 30, depth
    20); the kernel error falls like ``f_{m_lo}^2``, a factor 2 per weak level."""
    lo, hi = K.settings.window
    return kernel(fp.with_window(lo - 6, hi + 1), depth, z=z, window="given", check_window=False)


def test_kernel_errors_bound_the_truth_where_the_strong_end_matters():
    """8-fold ``j = 1``, ``p = 30``, depth 100: ``tol = 1e-4`` cuts the strong end at
    ``m_hi = 2``, which moves the kernel by 3.8e-4 of its peak (measured against the deep
    window); the strong-end check bounds it (measured 4.8e-4), and the default moves the end
    to ``m_hi = 3`` (true error measured 3.9e-8), so that
    ``true error <= max(tol, errors.largest())``."""
    fp, z = fx.anisotropic(2, 1, 30.0), [100.0]
    with pytest.warns(KernelWarning, match="adding 1 strong level moves"):
        cut = kernel(fp.windowed(1e-4), 100.0, z=z, window="given")
    K = kernel(fp, 100.0, z=z)
    deep = _deep(fp, K, 100.0, z)
    assert cut.settings.window == (-23, 2) and K.settings.window == (-23, 3)
    true_cut = _true_error(cut, deep)
    assert true_cut > 1e-4 and true_cut <= cut.errors.window_strong < 2 * true_cut
    assert cut.errors.largest() == cut.errors.window_strong
    assert _true_error(K, deep) <= max(1e-4, K.errors.largest())
    assert K.errors.window_strong < 1e-4 and K.errors.window < 1e-4


def test_kernel_errors_bound_the_truth_at_p100():
    """8-fold ``j = 1``, ``p = 100``, depth 50: the ``tol = 1e-4`` window ``-21..2`` holds at
    both ends (measured: weak 1.6e-7, strong 1.9e-7, true 2.6e-7); the bound holds with the
    grid's own estimates the largest (2.3e-5)."""
    fp, z = fx.anisotropic(2, 1, 100.0), [50.0]
    K = kernel(fp, 50.0, z=z)
    assert K.settings.window == (-21, 2)
    assert _true_error(K, _deep(fp, K, 50.0, z)) <= max(1e-4, K.errors.largest())
