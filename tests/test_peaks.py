"""Tests of response.peaks on synthetic profiles with known answers."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq, minimize_scalar

from response.modes.closedforms import sixfold_speed
from response.peaks import (
    Peak,
    analyse_peaks,
    find_peaks_at_depth,
    fit_linear,
    fit_power_law,
    track_peaks,
)
from response.peaks.fits import POWER_LAW_SPREAD, exponent_spread

C, D, W0 = sixfold_speed(), 1.0, 0.5


def gauss(x, a, m, s):
    return a * np.exp(-0.5 * ((x - m) / s) ** 2)


def pair(x, z, w0=W0):
    """Two unit-mass Gaussians at ``+-C z``, std ``sqrt(2 D z + w0^2)``; shape (nz, nx)."""
    s = np.sqrt(2 * D * z + w0**2)[:, None]
    a = 0.5 / (np.sqrt(2 * np.pi) * s)
    return gauss(x[None], a, C * z[:, None], s) + gauss(x[None], a, -C * z[:, None], s)


@pytest.fixture(scope="module")
def pair_tracks():
    x = 0.05 * (np.arange(6400) - 3200)
    z = np.geomspace(0.5, 100.0, 60)
    return x, z, track_peaks(x, z, pair(x, z), symmetric=True)


def z_threshold(ratio, w0=W0):
    """Depth where ``C z = ratio * sqrt(2 D z + w0^2)``."""
    return brentq(lambda z: C * z - ratio * np.sqrt(2 * D * z + w0**2), 1e-6, 1e3)


def dip_ratio(r):
    """Relative prominence ``1 - F(0) / max F`` of ``F(u) = g(u - r) + g(u + r)``."""
    F = lambda u: np.exp(-0.5 * (u - r) ** 2) + np.exp(-0.5 * (u + r) ** 2)  # noqa: E731
    top = -minimize_scalar(lambda u: -F(u), bounds=(0, r), method="bounded").fun
    return 1 - F(0.0) / top


# ---------------------------------------------------------------- one profile


@pytest.mark.parametrize("seed", range(5))
def test_single_gaussian_exact(seed):
    rng = np.random.default_rng(seed)
    a, m, s = rng.uniform(0.5, 2), rng.uniform(-1, 1), rng.uniform(0.3, 3)
    x = np.arange(-20, 20, 0.1)
    f = gauss(x, a, m, s)
    (g,) = find_peaks_at_depth(x, f)
    assert g.method == "gaussian" and g.kind == "maximum"
    # measured: ~1e-16 for all three
    assert abs(g.position - m) < 1e-9 * s
    assert abs(g.width / s - 1) < 1e-9
    assert abs(g.height / a - 1) < 1e-9
    assert g.width_error < 1e-12 * s
    assert abs(g.width_moment / s - 1) < 1e-9  # moment cross-check, measured 4e-12
    (mo,) = find_peaks_at_depth(x, f, width_method="moment")
    assert abs(mo.width / s - 1) < 1e-9 and abs(mo.position - m) < 1e-12 * s
    (hw,) = find_peaks_at_depth(x, f, width_method="hwhm")
    hwhm = s * np.sqrt(2 * np.log(2))
    assert abs(hw.position - m) < 1e-12 * s  # log-parabola: exact for a Gaussian
    assert abs(hw.height / a - 1) < 1e-12
    # interpolation error, measured <= 2e-5 at h/s <= 0.33; the estimate is an upper bound
    assert abs(hw.width - hwhm) < 5e-5 * hwhm
    assert abs(hw.width - hwhm) <= hw.width_error


def test_vertex_position_error_shrinks_with_grid_spacing():
    # Lorentzian: the log-parabola is not exact; worst case over sub-grid offsets.
    worst = {}
    for h in (0.1, 0.05):
        errs = []
        for off in np.linspace(0, 1, 11)[:-1]:
            x = np.arange(-60, 60, h)
            x0 = off * h
            (p,) = find_peaks_at_depth(x, 1 / (np.pi * ((x - x0) ** 2 + 1)), width_method="hwhm")
            errs.append(abs(p.position - x0))
            assert abs(p.width - 1) <= p.width_error
        worst[h] = max(errs)
    # measured 9.5e-5 and 1.2e-5 (~0.1 h^3)
    assert worst[0.1] < 2e-4 and worst[0.05] < 2.5e-5
    assert worst[0.05] < worst[0.1] / 6


def test_prominence_threshold_ignores_ripples():
    x = np.arange(-30, 30, 0.05)
    f = gauss(x, 1, 0, 2) - 2e-4 * np.cos(3 * x) * np.exp(-(((np.abs(x) - 12) / 3) ** 2))
    bump = gauss(x, 2e-4, 8, 0.3)
    assert len(find_peaks_at_depth(x, f + bump)) == 1
    peaks = find_peaks_at_depth(x, f + bump, rel_prominence=1e-5)
    assert len(peaks) > 2  # ripples and bump now count
    big = find_peaks_at_depth(x, f + gauss(x, 0.05, 8, 0.3))
    assert len(big) == 2 and abs(big[1].position - 8) < 1e-3
    assert find_peaks_at_depth(x, -gauss(x, 1, 0, 2)) == ()


def test_periodic_wraps_peak_across_the_boundary():
    h, n = 0.05, 800
    x = h * (np.arange(n) - n // 2)
    L = n * h
    m = 19.8
    f = sum(gauss(x, 1.0, m + k * L, 1.0) for k in (-1, 0, 1))
    (p,) = find_peaks_at_depth(x, f, periodic=True)
    assert abs(p.position - m) < 1e-9 and abs(p.width - 1) < 1e-9
    assert p.bounds[0] < p.position < p.bounds[1]
    assert abs(p.width_moment - 1) < 1e-9
    (q,) = find_peaks_at_depth(x, f)
    assert abs(q.width_moment - 1) > 0.1  # without wrapping the peak is cut at the edge


def test_overlapping_pair_fitted_jointly():
    x = np.arange(-20, 20, 0.05)
    f = gauss(x, 1.0, -1.5, 1.0) + gauss(x, 0.7, 1.6, 1.2)
    left, right = find_peaks_at_depth(x, f)
    assert left.method == right.method == "gaussian-sum"
    for p, (a, m, s) in ((left, (1.0, -1.5, 1.0)), (right, (0.7, 1.6, 1.2))):
        assert abs(p.position - m) < 1e-9 and abs(p.width - s) < 1e-9 and abs(p.height - a) < 1e-9
        assert abs(p.width_moment - s) > 1e-2  # the moment cross-check is biased here


def test_shoulder_components():
    x = np.arange(-15, 15, 0.05)
    f = gauss(x, 1.0, 0.0, 1.0) + gauss(x, 0.3, 1.8, 0.6)
    assert len(find_peaks_at_depth(x, f)) == 1  # one maximum only
    main, sh = find_peaks_at_depth(x, f, shoulders=True)
    assert (main.kind, sh.kind) == ("maximum", "shoulder")
    for p, (a, m, s) in ((main, (1.0, 0.0, 1.0)), (sh, (0.3, 1.8, 0.6))):
        assert abs(p.position - m) < 1e-9 and abs(p.width - s) < 1e-9 and abs(p.height - a) < 1e-9
    # equal pair: flat top (two components) for 0.742 < a/s < 1, one component below
    assert (
        len(find_peaks_at_depth(x, gauss(x, 1, -0.9, 1) + gauss(x, 1, 0.9, 1), shoulders=True)) == 2
    )
    assert (
        len(find_peaks_at_depth(x, gauss(x, 1, -0.6, 1) + gauss(x, 1, 0.6, 1), shoulders=True)) == 1
    )
    with pytest.raises(ValueError, match="shoulders"):
        find_peaks_at_depth(x, f, shoulders=True, width_method="hwhm")


def test_peak_is_frozen():
    x = np.arange(-5, 5, 0.1)
    (p,) = find_peaks_at_depth(x, gauss(x, 1, 0, 1))
    assert isinstance(p, Peak)
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.width = 2.0


# --------------------------------------------------------------------- tracks


def test_pair_one_peak_shallow_two_deep(pair_tracks):
    x, z, tr = pair_tracks
    z_c = z_threshold(1.0)  # bimodal iff C z > s(z); 6.1225
    assert np.all(tr.n_peaks[z < z_c] == 1)
    assert np.all(tr.n_peaks[z > z_c] == 2)
    lo, hi = tr.crossover_bracket
    assert lo < z_c < hi
    # curvature interpolation inside the bracket: measured error 0.0045 for a 0.53 bracket
    assert abs(tr.crossover_depth - z_c) < 0.02


def test_pair_crossover_with_rounding_asymmetry():
    # Unequal by 1e-12: the lower maximum counts once the dip exceeds rel_prominence.
    x = 0.05 * (np.arange(6400) - 3200)
    z = np.geomspace(0.5, 100.0, 60)
    sigma = pair(x, z) * (1 + 1e-12 * np.random.default_rng(1).standard_normal(x.size))
    tr = track_peaks(x, z, sigma, symmetric=True)
    z_c = z_threshold(1.0)
    z_p = z_threshold(brentq(lambda r: dip_ratio(r) - 1e-3, 1.0001, 3.0))  # dip = 1e-3
    assert z_c < z_p
    lo, hi = tr.crossover_bracket
    assert hi > z_c and lo < z_p
    assert lo <= tr.crossover_depth <= hi
    assert np.all(tr.n_peaks[z < z_c] == 1) and np.all(tr.n_peaks[z > z_p] == 2)


def test_pair_tracks_labels_and_mirror(pair_tracks):
    x, z, tr = pair_tracks
    assert sorted(tr.labels) == ["central", "left", "right"]
    right, left = tr.positions("right"), tr.positions("left")
    deep = z >= tr.crossover_bracket[1]
    np.testing.assert_array_equal(np.isfinite(right), deep)
    np.testing.assert_allclose(left[deep], -right[deep], rtol=1e-12)
    assert np.all(np.isfinite(tr.positions("central")) == ~deep)
    assert tr.tracks.shape == (3, z.size)


def test_drift_and_diffusion_recovered(pair_tracks):
    x, z, tr = pair_tracks
    z0 = tr.crossover_bracket[1]
    drift = tr.fit_drift("right", z_min=z0)
    var = tr.fit_variance("right", z_min=z0)
    # measured: c, D exact to ~1e-16, w0^2 to 4e-14
    assert abs(drift.slope - C) < 1e-6 and abs(drift.intercept) < 1e-6
    assert abs(var.slope / 2 - D) < 1e-4 and abs(var.intercept - W0**2) < 1e-6
    assert abs(tr.fit_drift("left", z_min=z0).slope + C) < 1e-6
    pos = tr.fit_positions("right", z_min=z0)
    assert abs(pos.exponent - 1) < 1e-9 and abs(pos.prefactor - C) < 1e-9


def test_width_exponent_half_for_pure_diffusion():
    x = 0.1 * (np.arange(4000) - 2000)
    z = np.geomspace(10.0, 100.0, 12)
    tr = track_peaks(x, z, pair(x, z, w0=0.0), symmetric=True)
    fit = tr.fit_widths("right")
    assert abs(fit.exponent - 0.5) < 1e-9 and abs(fit.prefactor - np.sqrt(2 * D)) < 1e-9
    assert fit.exponent_error < 1e-9
    assert tr.fit_widths("right", z_min=50.0).n_points == int(np.sum(z >= 50.0))


def test_linking_without_symmetry_and_max_jump():
    x = np.arange(-30, 30, 0.05)
    z = np.arange(1.0, 11.0)
    centre = np.where(z < 6, 0.1 * z, 15.0)  # the peak jumps at z = 6
    sigma = gauss(x[None], 1.0, centre[:, None], 1.0)
    assert track_peaks(x, z, sigma).tracks.shape[0] == 1
    tr = track_peaks(x, z, sigma, max_jump=5.0)
    assert tr.tracks.shape[0] == 2 and tr.labels == ("right", "right")
    np.testing.assert_allclose(tr.positions(0)[:5], 0.1 * z[:5], atol=1e-9)
    assert np.isnan(tr.crossover_depth)


def test_cauchy_single_peak_width_exponent_one():
    x = 0.05 * (np.arange(8000) - 4000)
    z = np.geomspace(1.0, 50.0, 30)
    sigma = z[:, None] / (np.pi * (x[None] ** 2 + z[:, None] ** 2))
    tr = track_peaks(x, z, sigma, width_method="hwhm")
    assert np.all(tr.n_peaks == 1) and tr.labels == ("central",)
    np.testing.assert_allclose(tr.widths("central"), z, rtol=1e-6)  # HWHM = z; measured 2e-7
    fit = tr.fit_widths("central")
    assert abs(fit.exponent - 1) < 1e-3  # measured 2e-8
    assert np.isnan(tr.crossover_depth) and np.isnan(tr.crossover_bracket[0])


# ----------------------------------------------------------------------- fits


@pytest.mark.parametrize("b", [0.5, 1.0])
def test_power_law_exact(b):
    z = np.geomspace(1, 100, 20)
    fit = fit_power_law(z, 3.0 * z**b)
    assert abs(fit.exponent - b) < 1e-12 and abs(fit.prefactor - 3) < 1e-12
    assert fit.exponent_error < 1e-12 and fit.prefactor_error < 1e-12 and fit.residual < 1e-12
    wfit = fit_power_law(z, 3.0 * z**b, sigma_y=0.01 * z**b)
    assert abs(wfit.exponent - b) < 1e-12 and wfit.exponent_error < 1e-12


def test_power_law_errors_calibrated_under_noise():
    z = np.geomspace(1, 100, 25)
    rng = np.random.default_rng(42)
    dev, err = [], []
    for _ in range(400):
        y = 2.0 * np.sqrt(z) * (1 + 0.01 * rng.standard_normal(z.size))
        fit = fit_power_law(z, y, sigma_y=0.01 * 2.0 * np.sqrt(z))
        dev.append(fit.exponent - 0.5)
        err.append(fit.exponent_error)
    dev, err = np.abs(dev), np.array(err)
    assert np.mean(dev < 3 * err) > 0.98  # 99.7 % for a normal; t with 23 dof: 99.4 %
    assert 0.60 < np.mean(dev < err) < 0.76  # 68 % within one sigma
    absolute = fit_power_law(z, y, sigma_y=0.01 * 2.0 * np.sqrt(z), absolute_sigma=True)
    assert absolute.exponent_error == pytest.approx(np.median(err), rel=0.3)
    quieter = fit_power_law(z, 2.0 * np.sqrt(z) * (1 + 0.001 * rng.standard_normal(z.size)))
    assert quieter.exponent_error < np.median(err) / 3


def s_shaped(z, height=2.0, steepness=0.2):
    """Logistic in ``ln z``: ``ln y = height / (1 + exp(-(u - mean u) / steepness))``."""
    u = np.log(z)
    return np.exp(height / (1 + np.exp(-(u - u.mean()) / steepness)))


def test_power_law_verdict_exact_and_s_shaped():
    z = np.geomspace(10, 100, 30)
    exact = fit_power_law(z, 2.0 * z**0.5)
    assert exact.power_law and exact.exponent_spread < 1e-12  # measured 3e-15
    assert exact.z_range == (10.0, 100.0)
    # The local exponent of the S rises from ~0 to height / (4 steepness) = 2.5 and back.
    s = fit_power_law(z, s_shaped(z))
    assert not s.power_law and s.exponent_spread > 2.5  # measured 3.15 (the cubic overshoots)
    assert s.residual > 0.1  # the line through it misses by 21 % rms (measured)
    gentle = fit_power_law(z, s_shaped(z, height=0.3, steepness=0.3))  # max exponent 0.25
    assert not gentle.power_law and gentle.exponent_spread > POWER_LAW_SPREAD  # measured 0.297


def test_exponent_spread_of_a_cubic_and_of_the_sixfold_widths():
    z = np.geomspace(10, 100, 30)
    u = np.log(z)
    c = (0.3, 0.5, -0.2, 0.05)  # ln y a cubic in ln z: its slope is found exactly
    uu = np.linspace(u[0], u[-1], 100001)
    slope = c[1] + 2 * c[2] * uu + 3 * c[3] * uu**2
    v = c[0] + c[1] * u + c[2] * u**2 + c[3] * u**3
    assert exponent_spread(z, np.exp(v)) == pytest.approx(np.ptp(slope), rel=1e-9)
    # width = sqrt(2 D z + w0^2) (6-fold, footprint w0 = 1): d ln w / d ln z = D z / (2 D z + 1)
    # rises towards 1/2; the cubic sees 90-93 % of the rise (measured for D = 0.26, 0.62, 1.28).
    for D in (0.26, 0.6158, 1.28):
        b = D * z / (2 * D * z + 1)
        fit = fit_power_law(z, np.sqrt(2 * D * z + 1))
        assert fit.exponent_spread == pytest.approx(b[-1] - b[0], rel=0.12) and fit.power_law


def test_power_law_verdict_under_noise():
    """1 % noise on 25 depths over two decades: the spread stays well below the threshold
    (measured: median 0.017, largest of 100 draws 0.043)."""
    z = np.geomspace(1, 100, 25)
    rng = np.random.default_rng(7)
    spreads = [
        fit_power_law(z, z**0.5 * (1 + 0.01 * rng.standard_normal(z.size))).exponent_spread
        for _ in range(100)
    ]
    assert max(spreads) < POWER_LAW_SPREAD / 2
    assert 0.005 < np.median(spreads) < 0.05  # the noise shows in the spread


RECORD = Path(__file__).resolve().parents[1] / "docs" / "peaks" / "power_law_fits.jsonl"


def test_threshold_separates_the_reports_clean_power_laws_from_its_s_shaped_width():
    """The fits of the default report (benchmarks/power_law_fits.py wrote the record): the
    spreads are recomputed from the stored depths and values, and the numbers that
    POWER_LAW_SPREAD and docs/numerics.rst quote are checked."""
    fits = {}
    for line in RECORD.read_text().splitlines():
        r = json.loads(line)
        z, y = np.array(r["z"]), np.array(r["y"])
        fit = fit_power_law(z, y)
        assert fit.exponent_spread == pytest.approx(r["exponent_spread"], rel=1e-9, abs=1e-12)
        assert fit.exponent == pytest.approx(r["exponent"], rel=1e-9)
        assert fit.z_range == pytest.approx(r["z_range"])
        if r["main"]:
            fits[r["family"], r["quantity"]] = fit
    widths = {a: fits[f"6f-a{a}", "width"].exponent_spread for a in ("3", "2", "1.5")}
    assert [round(widths[a], 3) for a in ("3", "2")] == [0.023, 0.057]
    assert round(widths["1.5"], 2) == 0.20 and max(widths.values()) < POWER_LAW_SPREAD
    iso = fits["8f-iso", "width"]
    assert round(iso.exponent_spread, 1) == 3.9 and not iso.power_law
    drift = fits["8f-j1", "width"]
    assert round(drift.exponent_spread, 2) == 0.41 and not drift.power_law
    assert round(fits["6f-a1", "width"].exponent_spread, 2) == 0.78
    positions = [fits[f"6f-a{a}", "position"].exponent_spread for a in ("3", "2", "1.5")]
    assert [round(v, 2) for v in positions] == [0.08, 0.22, 0.34]


def test_linear_fit_exact_and_noisy():
    z = np.linspace(1, 50, 30)
    fit = fit_linear(z, C * z - 0.7)
    assert abs(fit.slope - C) < 1e-12 and abs(fit.intercept + 0.7) < 1e-12
    assert fit.slope_error < 1e-12 and fit.intercept_error < 1e-12
    y = 2 * D * z + W0**2 + 0.05 * np.random.default_rng(3).standard_normal(z.size)
    noisy = fit_linear(z, y)
    assert abs(noisy.slope - 2 * D) < 3 * noisy.slope_error
    assert abs(noisy.intercept - W0**2) < 3 * noisy.intercept_error
    assert 0.02 < noisy.residual < 0.08


# ------------------------------------------------------------------ bad input


def test_bad_input():
    x = np.arange(-5, 5, 0.1)
    f = gauss(x, 1, 0, 1)
    with pytest.raises(ValueError, match="profile"):
        find_peaks_at_depth(x, f[:-1])
    with pytest.raises(ValueError, match="uniform"):
        find_peaks_at_depth(x**3, f)
    with pytest.raises(ValueError, match="uniform"):
        find_peaks_at_depth(x[::-1], f)
    bad = f.copy()
    bad[3] = np.nan
    with pytest.raises(ValueError, match="profile"):
        find_peaks_at_depth(x, bad)
    xn = x.copy()
    xn[0] = np.nan
    with pytest.raises(ValueError, match="x"):
        find_peaks_at_depth(xn, f)
    with pytest.raises(ValueError, match="width_method"):
        find_peaks_at_depth(x, f, width_method="fwhm")
    with pytest.raises(ValueError, match="rel_prominence"):
        find_peaks_at_depth(x, f, rel_prominence=-1)
    z = np.array([1.0, 2.0, 3.0])
    sigma = np.tile(f, (3, 1))
    with pytest.raises(ValueError, match="sigma"):
        track_peaks(x, z, sigma[:, :-1])
    with pytest.raises(ValueError, match="sigma"):
        track_peaks(x, z[:2], sigma)
    with pytest.raises(ValueError, match="z"):
        track_peaks(x, z[::-1], sigma)
    sigma[1, 4] = np.nan
    with pytest.raises(ValueError, match="sigma"):
        track_peaks(x, z, sigma)
    with pytest.raises(ValueError, match="y"):
        fit_power_law(z, np.array([1.0, np.nan, 2.0]))
    with pytest.raises(ValueError, match="y"):
        fit_power_law(z, np.array([1.0, -1.0, 2.0]))
    with pytest.raises(ValueError, match="z"):
        fit_power_law(np.array([0.0, 1.0, 2.0]), z)
    with pytest.raises(ValueError, match="y must be positive"):
        exponent_spread(z, np.array([1.0, -1.0, 2.0]))
    with pytest.raises(ValueError, match="at least 3"):
        exponent_spread(z[:2], z[:2])
    with pytest.raises(ValueError, match="sigma_y"):
        fit_linear(z, z, sigma_y=np.zeros(3))
    with pytest.raises(ValueError, match="equal length"):
        fit_linear(z, z[:2])
    tr = track_peaks(x, z, np.tile(f, (3, 1)))
    with pytest.raises(ValueError, match="track"):
        tr.positions("right")


def test_analyse_peaks_headline_from_the_right_track():
    x = 0.05 * (np.arange(6400) - 3200)
    z = np.geomspace(0.5, 100.0, 40)
    res = analyse_peaks(x, z, pair(x, z), symmetric=True, fit_from_depth=10.0)
    ex = res.exponents
    assert res.x_extent <= x.max() and res.tracks.labels.count("right") == 1
    assert ex.tracks[ex.main_track].label == "right" and ex.width_method == "gaussian"
    assert ex.position_exponent == pytest.approx(1.0, abs=1e-6)
    assert ex.width_exponent == pytest.approx(0.5, abs=0.01) and ex.converged
    assert ex.drift_c == pytest.approx(C, rel=1e-6)
    assert ex.D_from_variance == pytest.approx(D, rel=1e-6)
    assert set(res.fits[ex.main_track]) == {"z_min", "position", "width"}
    # sqrt(2 D z + w0^2) and C z - 0 over 10 <= z <= 100: power laws, and said so
    main = ex.tracks[ex.main_track]
    assert ex.width_power_law and ex.position_power_law
    assert main.width.power_law and main.width.z_range[0] >= 10.0
    assert main.width.z_range[1] == pytest.approx(100.0)
    b = D * z / (2 * D * z + W0**2)  # the local width exponent
    spread = b[-1] - b[np.searchsorted(z, main.width.z_range[0])]
    assert main.width.exponent_spread == pytest.approx(spread, rel=0.15)
    assert main.position.exponent_spread < 1e-6 and main.position.residual < 1e-6


def test_analyse_peaks_flags_an_s_shaped_width():
    """A single peak whose width is S-shaped in log-log: its exponent is no power law."""
    x = 0.1 * (np.arange(8000) - 4000)
    z = np.geomspace(1.0, 100.0, 30)
    w = s_shaped(z, height=3.0, steepness=0.3)  # 1 .. 20: as the 8-fold isotropic halo's rise
    res = analyse_peaks(x, z, gauss(x[None], 1.0, 0.0, w[:, None]), symmetric=True)
    ex = res.exponents
    assert ex.tracks[ex.main_track].label == "central" and ex.position_power_law is None
    assert ex.width_power_law is False and not res.fits[ex.main_track]["width"].power_law
    assert ex.tracks[ex.main_track].width.exponent_spread > 2.0
