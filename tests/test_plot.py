"""The figures: the scaled collapse overlays the isotropic elastic response; the figures show
what is not converged (slow-mode directions, the kernel's error) and draw no power law through
data that are not one."""

from __future__ import annotations

import numpy as np
import pytest

import fixedpoints as fx
from response import kernel
from response.kernels import plot
from response.kernels.grids import UniformGrid
from response.kernels.plot import DIRECTION_STYLES, collapse, peaks_vs_depth
from response.peaks import analyse_peaks
from response.report import figures

C = 3**-0.5


@pytest.fixture(scope="module")
def K():
    return kernel(fx.sixfold(2.0), 20.0, z=[5.0, 20.0], grid=UniformGrid(period=200.0, dx=0.5))


def test_collapse_overlays_flamant_and_labels_axes(K) -> None:
    ax = collapse(K, depths=[5.0, 20.0], directions=[-C, C])
    lines = {line.get_label(): line for line in ax.lines}
    assert {"z = 5", "z = 20", "isotropic elasticity (Flamant)"} <= set(lines)
    u, y = lines["isotropic elasticity (Flamant)"].get_data()
    np.testing.assert_allclose(y, 2 / (np.pi * (1 + u**2) ** 2), rtol=1e-14)
    # The force-chain curves are the kernel itself, scaled.
    u5, y5 = lines["z = 5"].get_data()
    np.testing.assert_allclose(u5, K.x / 5.0)
    np.testing.assert_allclose(y5, 5.0 * K.sigma_zz[0])
    assert "x / z" in ax.get_xlabel() and "sigma_{zz}" in ax.get_ylabel()
    assert len(collapse(K, depths=[5.0], elastic=False).lines) == 1


def _direction_lines(ax):
    """The vertical lines of the collapse, by their x."""
    out = {}
    for line in ax.lines:
        xs = np.asarray(line.get_xdata(), float)
        if xs.size == 2 and xs[0] == xs[1]:
            out[float(xs[0])] = line
    return out


def test_collapse_marks_unconverged_directions(K) -> None:
    ax = collapse(K, depths=[5.0, 20.0], directions=[-C, C], converged=[True, False])
    lines = _direction_lines(ax)
    assert set(lines) == {-C, C}
    good, bad = lines[-C], lines[C]
    assert good.get_linestyle() == "--" and good.get_label() == "slow-mode c"
    assert bad.get_linestyle() == ":" and "?" in bad.get_label()
    assert bad.get_color() == DIRECTION_STYLES[False]["color"] != good.get_color()
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert legend.count("slow-mode c") == 1 and legend.count(bad.get_label()) == 1
    # by default every direction is converged: the old dashed lines, one legend entry
    ax = collapse(K, depths=[5.0], directions=[-C, C, 0.1])
    assert {line.get_linestyle() for line in _direction_lines(ax).values()} == {"--"}
    assert [t.get_text() for t in ax.get_legend().get_texts()].count("slow-mode c") == 1
    with pytest.raises(ValueError, match="converged must have one flag per direction"):
        collapse(K, directions=[-C, C], converged=[True])
    with pytest.raises(TypeError, match="converged"):
        collapse(K, directions=[C], converged=["no"])


@pytest.mark.parametrize("shape", ["sqrt", "S"])
def test_peaks_figure_draws_no_line_through_what_is_no_power_law(shape) -> None:
    """A central Gaussian peak whose width is sqrt(2 z + 1/4) (a power law over 10..100), or
    S-shaped in log-log (no power law: no line, a marked legend entry)."""
    x = 0.1 * (np.arange(3000) - 1500)
    z = np.geomspace(1.0, 100.0, 30)
    u = np.log(z)
    w = np.sqrt(2 * z + 0.25) if shape == "sqrt" else np.exp(2.5 / (1 + np.exp((3.45 - u) / 0.3)))
    sigma = np.exp(-0.5 * (x[None] / w[:, None]) ** 2) / w[:, None]
    res = analyse_peaks(x, z, sigma, symmetric=True, fit_from_depth=10.0)
    assert res.tracks.labels == ("central",)
    fit = res.fits[0]["width"]
    assert fit.power_law == (shape == "sqrt")
    ax = peaks_vs_depth(res.tracks, res.fits)
    lines = {line.get_label(): line for line in ax.lines}
    (entry,) = [k for k in lines if f"z^{fit.exponent:.3f}" in k]
    lo, hi = fit.z_range
    assert lo >= 10.0 and hi == pytest.approx(100.0)
    assert f"over z = {lo:.3g}..{hi:.3g}" in entry and f"rms {fit.residual:.1g}" in entry
    zs, ys = lines[entry].get_data()
    if fit.power_law:
        assert entry.startswith("  fit ") and lines[entry].get_linestyle() == "--"
        assert zs[0] == pytest.approx(lo) and zs[-1] == pytest.approx(hi)
        np.testing.assert_allclose(ys, fit.prefactor * np.asarray(zs) ** fit.exponent)
    else:
        assert entry.startswith("  no power law") and len(zs) == 0  # no line drawn
        assert f"varies by {fit.exponent_spread:.2g}" in entry


def test_report_figures_mark_the_kernel_error_and_unconverged_directions(
    K, tmp_path, monkeypatch
) -> None:
    drawn = {}

    def spy(name):
        real = getattr(plot, name)

        def draw(*args, **kwargs):
            drawn[name] = ax = real(*args, **kwargs)
            return ax

        return draw

    for name in ("heatmap", "profiles", "collapse", "peaks_vs_depth"):
        monkeypatch.setattr(plot, name, spy(name))
    peaks = analyse_peaks(K.x, K.z, K.sigma_zz, symmetric=True)
    files = figures.write_figures(
        tmp_path,
        "6f-a2",
        K,
        peaks,
        directions=[-C, C],
        converged=[False, True],
        kernel_error=0.16,
        tol=1e-4,
        depths=[5.0, 20.0],
        dpi=30,
    )
    assert all((tmp_path / f).is_file() for f in files.values())
    mark = "? kernel error 1.6e-01 > tol 0.0001"
    assert all(ax.get_title() == f"{K.fixed_point.label}  {mark}" for ax in drawn.values())
    lines = _direction_lines(drawn["collapse"])
    assert lines[-C].get_linestyle() == ":" and "?" in lines[-C].get_label()
    assert lines[C].get_linestyle() == "--"
    # within tol (or not known) the title is the label alone
    assert figures.kernel_title("x", 1e-5, 1e-4) == "x" == figures.kernel_title("x", None, 1e-4)
    assert figures.kernel_title("x", 2e-4, 1e-4) == "x  ? kernel error 2.0e-04 > tol 0.0001"
