"""Loads (needle, tilted, proportional, custom), the FFT back-ends and the kernel plot."""

from __future__ import annotations

import subprocess
import sys

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest

import fixedpoints as fx
import response.kernels.fft as rfft
from fixedpoints.linear import transport
from response import kernel, make_load
from response.kernels.grids import UniformGrid


@pytest.fixture(scope="module")
def T8():
    return transport(fx.anisotropic(2, 1, 10.0, tol=1e-4).with_window(-6, 2))


def test_needle_is_vertical_and_on_the_stress_carrying_level(T8) -> None:
    ld = make_load(T8, "needle")
    fp = T8.fixed_point
    assert ld.level == fp.m[np.argmax(fp.f * fp.P.sum(axis=0))]
    assert np.count_nonzero(ld.g) == 2
    t_x, t_z = ld.injected_force
    assert abs(t_x) < 1e-15 * t_z
    # t_z = sum f cos^2 g over the two chains at theta = +-22.5 deg, weights 1/2.
    assert t_z == pytest.approx(fp.star.levels(ld.level) * np.cos(np.pi / 8) ** 2)
    assert make_load(T8, "needle", level=-3).level == -3


def test_tilted_load_points_at_the_requested_angle(T8) -> None:
    for angle in (-0.3, 0.1, np.pi / 8):
        ld = make_load(T8, "tilted", angle=angle)
        t_x, t_z = ld.injected_force
        assert np.arctan2(t_x, t_z) == pytest.approx(angle, abs=1e-14)
        assert np.all(ld.g >= -1e-15)


def test_proportional_and_custom_loads(T8) -> None:
    fp = T8.fixed_point
    ld = make_load(T8, "proportional")
    np.testing.assert_array_equal(ld.g, fp.P.ravel()[T8.active[T8.down]])
    vec = np.linspace(1.0, 2.0, T8.down.size)
    assert np.array_equal(make_load(T8, vec).g, vec)
    full = np.zeros_like(fp.P)
    full[0, 3] = 1.0  # theta_1 = 22.5 deg points down
    custom = make_load(T8, full)
    assert custom.kind == "custom" and custom.g.sum() == 1.0
    with pytest.raises(ValueError, match="one entry per downward"):
        make_load(T8, vec[:-1])
    with pytest.raises(ValueError, match="identically zero"):
        make_load(T8, np.zeros_like(vec))


def test_footprint_is_a_unit_area_gaussian() -> None:
    T = transport(fx.sixfold(2.0))
    ld = make_load(T, "needle", w0=1.5)
    k = np.linspace(0, 3, 7)
    np.testing.assert_allclose(ld.footprint(k), np.exp(-0.5 * (1.5 * k) ** 2))
    # The response to a footprint is the point response times phi_hat(k).
    kw = {"z": [0.0, 5.0], "grid": UniformGrid(period=200.0, dx=0.25)}
    wide = kernel(fx.sixfold(2.0), 20.0, w0=1.5, **kw).spectrum
    point = kernel(fx.sixfold(2.0), 20.0, w0=0.0, **kw).spectrum
    solved = wide.methods != "skipped"
    expected = point.sigma_zz[solved] * ld.footprint(wide.k[solved])[:, None]
    # Measured: 2e-16 of the largest amplitude.
    assert np.abs(wide.sigma_zz[solved] - expected).max() < 1e-12 * np.abs(expected).max()


@pytest.mark.parametrize("n", [64, 65])
def test_irfft_backends_agree_with_numpy(n: int, monkeypatch) -> None:
    rng = np.random.default_rng(3)
    spec = rng.normal(size=(n // 2 + 1, 3)) + 1j * rng.normal(size=(n // 2 + 1, 3))
    spec[0].imag = 0.0
    ref = np.fft.irfft(spec, n=n, axis=0)
    np.testing.assert_allclose(rfft.irfft(spec, n), ref, atol=1e-14)
    np.testing.assert_allclose(rfft.irfft(spec, n), ref, atol=1e-14)  # cached plan
    monkeypatch.setitem(sys.modules, "pyfftw", None)  # a cached plan needs no pyfftw import
    np.testing.assert_allclose(rfft.irfft(spec, n), ref, atol=1e-14)


@pytest.mark.parametrize("threads", [1, 2])
def test_irfft_along_the_last_axis_with_threads(threads: int) -> None:
    rng = np.random.default_rng(4)
    spec = rng.normal(size=(3, 5, 33)) + 1j * rng.normal(size=(3, 5, 33))
    ref = np.fft.irfft(spec, n=64, axis=-1)
    np.testing.assert_allclose(rfft.irfft(spec, 64, axis=-1, threads=threads), ref, atol=1e-14)
    np.testing.assert_allclose(rfft.irfft(spec, 64, axis=2, threads=threads), ref, atol=1e-14)


def test_kernel_profiles_are_the_centred_inverse_transform() -> None:
    # Kernel fields against numpy's irfft + fftshift of the same spectrum.
    K = kernel(fx.sixfold(2.0), 20.0, z=[2.0, 10.0, 20.0], grid=UniformGrid(period=200.0, dx=0.5))
    scale = K.spectrum.sigma_zz[0].real.mean()
    n_x = K.x.size
    for name in ("sigma_zz", "sigma_xz", "sigma_xx"):
        s = getattr(K.spectrum, name)
        ref = np.fft.fftshift(np.fft.irfft(s, n_x, axis=0), axes=0).T * (n_x / K.period) / scale
        np.testing.assert_allclose(getattr(K, name), ref, rtol=0, atol=1e-15 * np.abs(ref).max())


def test_kernel_plot_returns_labelled_axes() -> None:
    import matplotlib.pyplot as plt

    K = kernel(fx.sixfold(2.0), 20.0, z=[2.0, 10.0, 20.0], grid=UniformGrid(period=200.0, dx=0.5))
    fig, ax = plt.subplots()
    assert K.plot(ax=ax) is ax
    assert ax.get_xlabel() and ax.get_ylabel()
    assert [line.get_label() for line in ax.lines if line.get_label().startswith("z =")] == [
        "z = 2",
        "z = 10",
        "z = 20",
    ]
    ax2 = K.plot(depths=[10.0], scaled=True)
    assert "x / z" in ax2.get_xlabel()
    assert [line.get_label() for line in ax2.lines if line.get_label().startswith("z =")] == [
        "z = 10"
    ]
    plt.close("all")


def test_importing_the_kernel_stage_loads_no_plotting_and_no_fft_library() -> None:
    """matplotlib and pyFFTW (half a second each) are imported when a figure is drawn or a
    first FFT plan made, not by ``import response`` or ``from response.kernels import plot``."""
    code = (
        "import sys; import response; from response.kernels import plot; "
        "print(sorted(m for m in ('matplotlib', 'pyfftw') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
