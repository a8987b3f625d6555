"""The window-convergence check of a kernel (response.kernels.convergence), at both ends."""

from __future__ import annotations

import numpy as np
import pytest

import fixedpoints as fx
from response import KernelWarning, UniformGrid, kernel
from response.kernels.convergence import WindowChanges, window_changes

#: One fixed grid for the kernels compared below, so that every window solves the same k.
GRID = UniformGrid(period=32.0, dx=0.5, image_tol=1e-2)
Z = np.array([2.0, 4.0, 8.0])


def _kernel(fp, **kwargs):
    return kernel(fp, 8.0, z=Z, tol=1e-2, window="given", grid=GRID, **kwargs)


@pytest.fixture(scope="module")
def eightfold_j1():
    """The 8-fold ``j = 1`` member at ``p = 10`` on its ``tol = 1e-2`` window, unchecked."""
    fp = fx.anisotropic(2, 1, 10.0, tol=1e-2)
    return fp, _kernel(fp, check_window=False)


def _sampled(K, idx) -> np.ndarray:
    """``sigma_hat_zz`` of ``K`` at ``K.k[idx]``, divided by its ``k = 0`` mean over depth."""
    return K.spectrum.sigma_zz[idx] / K.spectrum.sigma_zz[0].real.mean()


def test_window_changes_are_those_of_the_whole_kernels(eightfold_j1):
    """The changes measured on the sample are what the whole kernels on the extended windows
    give (a second route: every wavenumber solved on each window): the weak end's largest
    relative change, the strong end's bound ``max_z (1/pi) int |s - s_ext| dk / max_x |sigma|``
    on the same sample, and ``|T_ext - T|`` at each end: the same solves, so the same numbers
    (measured: equal to the last bit)."""
    fp, K = eightfold_j1
    lo, hi = K.settings.window
    changes = window_changes(K, 1e-2, weak_levels=2, strong_levels=1, n_sample=4, rtol=1e-2)
    weak = _kernel(fp.with_window(lo - 2, hi), check_window=False)
    strong = _kernel(fp.with_window(lo, hi + 1), check_window=False)
    assert np.array_equal(weak.k, K.k) and np.array_equal(strong.k, K.k)
    idx = np.searchsorted(K.k, changes.k_sample)
    assert idx[0] == 0 and 1 < idx.size <= 5 and np.array_equal(K.k[idx], changes.k_sample)
    s, s_weak, s_strong = (_sampled(X, idx) for X in (K, weak, strong))
    peak = np.abs(K.sigma_zz).max(axis=1)
    bound = np.trapezoid(np.abs(s - s_strong), K.k[idx], axis=0) / np.pi / peak
    assert changes.weak == pytest.approx(np.abs(s - s_weak).max() / np.abs(s).max(), rel=1e-9)
    assert changes.strong == pytest.approx(bound.max(), rel=1e-9)
    assert changes.transmitted_weak == pytest.approx(
        abs(weak.transmitted - K.transmitted), rel=1e-9, abs=1e-15
    )
    assert changes.transmitted_strong == pytest.approx(
        abs(strong.transmitted - K.transmitted), rel=1e-9, abs=1e-15
    )
    # two weak levels move the quick window by little, as they move the transmitted fraction
    assert 0 < changes.weak < 0.1 and changes.transmitted_weak < 0.05


def test_kernel_errors_carry_both_ends_and_the_transmitted_change(eightfold_j1):
    """``kernel()``'s own check is :func:`window_changes` with ``WINDOW_EXTEND`` weak and
    ``WINDOW_STRONG`` strong levels: its ``errors`` are that call's changes, the transmitted
    fraction's the larger of its two ends."""
    fp, K = eightfold_j1
    checked = _kernel(fp)
    changes = window_changes(K, 1e-2, weak_levels=10, strong_levels=1, rtol=1e-2)
    assert checked.settings.window == K.settings.window  # window="given": measured, not moved
    assert checked.errors.window == pytest.approx(changes.weak, rel=1e-9)
    assert checked.errors.window_strong == pytest.approx(changes.strong, rel=1e-9)
    assert checked.errors.transmitted_window == pytest.approx(
        max(changes.transmitted_weak, changes.transmitted_strong), rel=1e-9, abs=1e-15
    )
    assert "transmitted_window" not in checked.errors.to_dict()  # T's error, not sigma_zz's
    assert K.errors.transmitted_window is None  # not checked


def test_single_level_needs_no_check():
    K = kernel(fx.sixfold(2.0), 8.0, z=np.array([4.0, 8.0]))
    assert window_changes(K, 1e-2, weak_levels=2) == WindowChanges((0, 0), 0.0, 0.0)
    assert (K.errors.window, K.errors.window_strong, K.errors.transmitted_window) == (0, 0, 0)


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
