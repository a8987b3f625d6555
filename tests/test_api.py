"""The public API: one tolerance, windows chosen for it, memory refused, results that describe
themselves and save."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import xarray as xr

import fixedpoints as fx
import response
import response.kernels.planning as planning
from response import KernelWarning, PerDepthGrid, SlowModeWarning, kernel, slow_modes


def test_windowed_is_the_constructor_window():
    for tol in (1e-4, 1e-6):
        wide = fx.anisotropic(2, 1, 10.0)  # constructor default tol = 1e-13
        np.testing.assert_array_equal(wide.windowed(tol).m, fx.anisotropic(2, 1, 10.0, tol=tol).m)
        np.testing.assert_array_equal(wide.windowed(tol).P, fx.anisotropic(2, 1, 10.0, tol=tol).P)
    assert fx.sixfold(2.0).windowed(1e-4) is not None


def test_kernel_rewindows_a_default_fixed_point_to_its_tol():
    fp = fx.anisotropic(2, 1, 10.0)  # 89 levels
    K = kernel(fp, 50.0, z=[10.0, 50.0], tol=1e-3)
    assert K.settings.window == tuple(int(m) for m in fp.windowed(1e-3).m[[0, -1]])
    assert isinstance(K.settings.grid, PerDepthGrid) and K.settings.grid.tol == 1e-3
    assert K.settings.rtol == 1e-3
    assert max(K.errors.k_tail, K.errors.periodic_images) < 1e-3


def test_a_given_window_shorter_than_tol_asks_for_warns():
    short = fx.anisotropic(2, 1, 10.0, tol=1e-4).with_window(-6, 2)
    with pytest.warns(KernelWarning, match="shorter than"):
        K = kernel(short, 10.0, z=[5.0, 10.0], window="given")
    assert K.settings.window == (-6, 2)
    with warnings.catch_warnings():
        warnings.simplefilter("error", KernelWarning)
        kernel(fx.anisotropic(2, 1, 10.0, tol=1e-4), 10.0, z=[5.0, 10.0], window="given")


@pytest.mark.parametrize(
    ("args", "kwargs", "name"),
    [
        ((fx.sixfold(2.0), 1e7), {}, "depths z"),  # 100 depths to 1e7 on one x grid
        ((fx.sixfold(2.0), 10.0), {"z": [1e-9, 5.0]}, "dx"),  # dx = z / 4 = 2.5e-10
    ],
)
def test_requests_beyond_memory_are_refused_before_allocation(args, kwargs, name, monkeypatch):
    # Both requests are also beyond the fixed size limits, which are checked first (the
    # same refusal on any machine); lifted here, the memory check must still refuse them.
    monkeypatch.setattr(planning, "MAX_X_POINTS", 2**62)
    monkeypatch.setattr(planning, "MAX_GRID_POINTS", 2**62)
    with pytest.raises(ValueError, match="GiB") as info:
        kernel(*args, **kwargs)
    assert name in str(info.value)


def test_needle_f0_is_the_level_0_needle():
    fp = fx.anisotropic(2, 1, 10.0, tol=1e-4)
    # The window check (tested elsewhere) would only repeat each solve on wider windows;
    # one depth is enough to compare the loads (at d = 40 it needs 31 wavenumbers; 59 for
    # the depths 10 and 20 of a 20-deep slab).
    kw = {"z": [40.0], "check_window": False}
    a = kernel(fp, 40.0, load="needle-f0", **kw)
    b = kernel(fp, 40.0, level=0, **kw)
    assert a.load.level == b.load.level == 0
    np.testing.assert_array_equal(a.sigma_zz, b.sigma_zz)
    default = kernel(fp, 40.0, **kw)
    stress = fp.f * fp.P.sum(axis=0)
    assert default.load.level == fp.m[np.argmax(stress)]


def test_kernel_to_xarray_round_trips_through_netcdf(tmp_path):
    K = kernel(fx.sixfold(2.0), 20.0, z=[5.0, 10.0, 20.0])
    ds = K.to_xarray()
    assert dict(ds.sizes) == {"z": 3, "x": K.x.size}
    np.testing.assert_array_equal(ds.sigma_zz.values, K.sigma_zz)
    np.testing.assert_array_equal(ds.x.values, K.x)
    assert ds.attrs["error_k_tail"] == K.errors.k_tail
    path = tmp_path / "kernel.nc"
    ds.to_netcdf(path)
    back = xr.load_dataset(path)
    for name in ("sigma_zz", "sigma_xz", "sigma_xx"):
        np.testing.assert_array_equal(back[name].values, getattr(K, name))
    assert back.attrs["transmitted"] == K.transmitted
    # Force balance on the saved grid: integral sigma_zz dx = 1 at every depth.
    dx = float(back.x[1] - back.x[0])
    np.testing.assert_allclose(back.sigma_zz.sum("x").values * dx, 1.0, rtol=1e-10)


def test_kernel_repr_is_short_and_says_what_it_is():
    K = kernel(fx.sixfold(2.0), 20.0, z=[5.0, 20.0])
    text = repr(K)
    assert text.startswith("<Kernel 6-fold a=2") and "transmitted 0.75" in text
    assert len(text) < 300


def test_slow_modes_choose_their_window_by_convergence():
    S = slow_modes(fx.anisotropic(2, 1, 10.0))  # built with 89 levels
    assert S.converged
    start = fx.anisotropic(2, 1, 10.0, tol=1e-4)
    assert S.windows[0] == (int(start.m[0]), int(start.m[-1]))
    # Compared with the window extended at both ends at once, which changes nothing: the weak
    # end by the default step, 11 levels (odd: it changes the parity of m_lo), the strong end
    # by a level.
    assert S.windows[1] == (int(start.m[0]) - 11, int(start.m[-1]) + 1)
    assert S.window_ends == ("reference", "both")


def test_slow_modes_warn_when_the_window_cap_stops_them():
    # Steps of two levels from the 1e-4 window m = -14..4 of the 12-fold j = 1 member, whose
    # D moves with the window (docs/numerics.rst): a 24-level cap stops the search unconverged.
    with pytest.warns(SlowModeWarning, match="max_levels"):
        S = slow_modes(fx.anisotropic(3, 1, 10.0), extend=2, max_levels=24)
    assert not S.converged


def test_public_names_are_importable_from_the_packages():
    for name in ("sixfold", "isotropic", "anisotropic", "transport", "FixedPoint", "Transport"):
        assert hasattr(fx, name), name
    for name in ("kernel", "slow_modes", "Kernel", "SlowModes", "UniformGrid", "PerDepthGrid"):
        assert hasattr(response, name), name


def test_result_reprs_are_short():
    fp = fx.anisotropic(2, 1, 10.0, tol=1e-4)
    T = fx.transport(fp)
    K = kernel(fx.sixfold(2.0), 20.0, z=[5.0, 20.0])
    S = slow_modes(fx.sixfold(2.0))
    objects = [fp, T, T.blocks[0], fx.neutral_manifold(fp), fx.contact_forces(fp), S, S[0], K]
    objects += [K.settings, K.errors, K.grids[0], K.load, K.spectrum]
    for obj in objects:
        text = repr(obj)
        assert text.startswith(f"{type(obj).__name__}(") or text.startswith("<Kernel"), text
        assert "\n" not in text and len(text) < 700, (type(obj).__name__, len(text))
