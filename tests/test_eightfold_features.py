"""Features of the 8-fold kernels explained in docs/physics.rst, *What the 8-fold kernels show*.

Each test checks one claim of that section at a small size where the claim
survives; the values measured at the report's sizes are quoted there. The
tolerances come from the errors measured at these sizes (quoted next to each).
"""

from __future__ import annotations

import numpy as np
import pytest

import fixedpoints as fx
from fixedpoints.linear import transport
from response import solve_wavenumbers
from response.bvp.loads import make_load
from response.modes import K_VALID_RTOL, slow_modes, spectrum, validity_range

#: Sum of the speeds of the down-going (top) and up-going (bottom) slow modes of
#: one sub-network of the 8-fold j = 7 member at p = 10: 1.0969 + 1.1886.
J7_ROUND_TRIP = 1.0969 + 1.1886


def _second_moment(fp: fx.FixedPoint, depth: float, z: list[float]) -> np.ndarray:
    """``integral x^2 sigma_zz dx / integral sigma_zz dx`` at depths ``z``, from the curvature of
    ``sigma_hat_zz`` at ``k = 0`` (``sigma_hat(k) = M0 - k^2 M2 / 2 + O(k^4)``)."""
    T = transport(fp)
    load = make_load(T, "needle", w0=0.0)
    k = 0.01 / depth**1.5  # k^2 M2 ~ 1e-5: far below the k^4 term and far above rounding
    W = solve_wavenumbers(T, load, np.array([0.0, k]), np.asarray(z, float), depth, rtol=1e-8)
    s = W.sigma_zz.real
    return 2.0 * (1.0 - s[1] / s[0]) / k**2


@pytest.fixture(scope="module")
def iso() -> fx.FixedPoint:
    return fx.isotropic(2, 10.0, tol=1e-4)


def test_isotropic_halo_variance_grows_like_depth_cubed(iso):
    """The halo's variance is 0.24 d^3 at every depth: width ~ d^(3/2), not ~ d, and not ~ z.

    Measured M2 / d^3 (z = d/2): 0.2480 (d = 50), 0.2393 (200), 0.2370 (800); at z = 10
    it differs by 0.7 % (d = 50) and 0.4 % (d = 200). An elliptic slab with no length
    but d would give M2 ~ d^2, a ratio 16 between these depths, not 62.
    """
    m50 = _second_moment(iso, 50.0, [10.0, 25.0])
    m200 = _second_moment(iso, 200.0, [10.0, 100.0])
    assert np.all((0.23 < m50 / 50**3) & (m50 / 50**3 < 0.26))
    assert np.all((0.23 < m200 / 200**3) & (m200 / 200**3 < 0.25))
    assert 55.0 < m200[1] / m50[1] < 70.0  # d^3: 64 less the 1/d correction; d^2 would be 16
    assert abs(m50[0] / m50[1] - 1) < 0.015 and abs(m200[0] / m200[1] - 1) < 0.008


def _modal_parts(T, g: np.ndarray, k: float, depth: float, z: np.ndarray, n_slow: int):
    """``sigma_hat_zz(k, z)`` of the slab split into its slow top-controlled, slow
    bottom-controlled and fast (boundary-layer) eigenmodes, summed over sub-networks, by an
    eigen-decomposition of each sub-network's ``M(k)`` with decaying modes referred to
    ``z = 0`` and growing ones to ``z = depth`` (no exponential above one)."""
    M = T.matrix(k)
    weight = T.stress_weights[0][T.active]
    down = T.cos[T.active] > 0
    g_full = np.zeros(T.size)
    g_full[T.down] = g
    parts = np.zeros((3, z.size), dtype=complex)
    for sub in T.subnetworks:
        lam, V = np.linalg.eig(M[np.ix_(sub, sub)])
        grow = lam.real > 0
        at_top = np.exp(np.where(grow, -lam * depth, 0.0))
        at_bottom = np.exp(np.where(grow, 0.0, lam * depth))
        A = np.vstack([V[down[sub]] * at_top, V[~down[sub]] * at_bottom])
        rhs = np.concatenate([g_full[sub][down[sub]], np.zeros(np.sum(~down[sub]))])
        amp = np.linalg.solve(A, rhs.astype(complex)) * (weight[sub] @ V)
        ez = np.exp(np.where(grow, lam * (z[:, None] - depth), lam * z[:, None]))
        slow = np.zeros(lam.size, dtype=bool)
        slow[np.argsort(np.abs(lam))[:n_slow]] = True
        for i, mask in enumerate((slow & ~grow, slow & grow, ~slow)):
            parts[i] += (ez * amp)[:, mask].sum(axis=1)
    return parts


def test_isotropic_halo_is_made_by_the_slow_modes_of_both_plates(iso):
    """The halo (small k) is all slow modes: the boundary layers add below 1e-4 of
    sigma_hat(0) for k <= 1e-2, and top- and bottom-controlled pairs carry equal shares.

    Measured at d = 100 (z = 10, 50), relative to sigma_hat(0): the split reproduces
    solve_wavenumbers to 1.3e-11; the fast part is below 7e-9 up to k = 1e-2; the top and
    bottom shares (both sub-networks) are 0.4994 and 0.4994 at k = 1e-4, 0.446 at 1e-3.
    """
    T = transport(iso)
    load = make_load(T, "needle", w0=0.0)
    z = np.array([10.0, 50.0])
    ks = np.array([1e-4, 1e-3, 1e-2])
    W = solve_wavenumbers(T, load, np.concatenate([[0.0], ks]), z, 100.0, rtol=1e-8)
    s0 = W.sigma_zz[0].real
    n_slow = 4  # zero modes of M(0) per sub-network (neutral_manifold, Jordan block)
    for i, k in enumerate(ks):
        top, bottom, fast = _modal_parts(T, load.g, k, 100.0, z, n_slow) / s0
        assert np.allclose(top + bottom + fast, W.sigma_zz[i + 1] / s0, rtol=0, atol=1e-8)
        assert np.max(np.abs(fast)) < 1e-4
        if k < 2e-4:
            assert np.allclose(top.real, bottom.real, rtol=0, atol=2e-3)


def test_isotropic_halo_is_independent_of_p(iso):
    """M2 / d^3 is the same at p = 3 and p = 10 (measured 0.24224 and 0.24228 at d = 100)."""
    m3 = _second_moment(fx.isotropic(2, 3.0, tol=1e-4), 100.0, [50.0])
    m10 = _second_moment(iso, 100.0, [50.0])
    assert abs(m3[0] / m10[0] - 1) < 1e-3


def test_sixfold_elliptic_point_has_no_halo():
    """The 6-fold a = 1 point also has a Jordan block at k = 0 but its variance grows like d^2
    (measured M2 / d^2 at z = d/2: 0.9689 at d = 100, 0.9706 at d = 200)."""
    fp = fx.sixfold(1.0)
    m100 = _second_moment(fp, 100.0, [50.0])[0] / 100**2
    m200 = _second_moment(fp, 200.0, [100.0])[0] / 200**2
    assert abs(m200 / m100 - 1) < 0.01


def test_near_isotropic_members_cross_over_to_d_squared(iso):
    """Anisotropic j = 1 members near the isotropic point show the halo's d^3 law below a
    crossover depth and the hyperbolic d^2 law beyond it, so the halo is the limit, at the
    point where the families branch, of their own response.

    Measured M2 / d^3 at d = 25: 0.2387 (x0 = 0.03) against 0.2590 (isotropic); M2 / d^2 of
    x0 = 0.1 at z = d/2: 6.123 (d = 400), 6.216 (d = 1600), while the isotropic one grows 4x.
    """
    near = fx.anisotropic(2, 1, 10.0, x0=0.03, tol=1e-4)
    assert (
        abs(_second_moment(near, 25.0, [12.5])[0] / _second_moment(iso, 25.0, [12.5])[0] - 1) < 0.15
    )
    far = fx.anisotropic(2, 1, 10.0, x0=0.1, tol=1e-4)
    m400 = _second_moment(far, 400.0, [200.0])[0] / 400**2
    m1600 = _second_moment(far, 1600.0, [800.0])[0] / 1600**2
    assert abs(m1600 / m400 - 1) < 0.03


def test_validity_range_closed_form():
    """``lambda = -i c k - D k^2 - a k^4`` leaves its expansion at ``a k^2 = rtol (D + a k^2)``."""
    k = np.geomspace(1e-1, 1e-5, 200)
    c, D, a = 2.0, 3.0, 5e4
    lam = -1j * c * k - D * k**2 - a * k**4
    expected = np.sqrt(K_VALID_RTOL * D / (a * (1 - K_VALID_RTOL)))
    assert validity_range(k, lam, c, D, 2.0) == pytest.approx(expected, rel=1e-3)
    assert validity_range(k, -1j * c * k - D * k**2, c, D, 2.0) == k.max()
    assert validity_range(k, lam, c, 10 * D, 2.0) == 0.0
    assert np.isnan(validity_range(k, lam, c, np.nan, 2.0))
    with pytest.raises(ValueError, match="rtol"):
        validity_range(k, lam, c, D, 2.0, rtol=1.5)
    with pytest.raises(ValueError, match="floor"):
        validity_range(k, lam, c, D, 2.0, floor=-1.0)


def test_j7_fast_mode_holds_only_below_1e_4():
    """The c = 32.8 mode of 8-fold j = 7 obeys -i c k - D k^2 only for k < 1.1e-4; the c = 1.1
    modes on the whole ladder. Checked on eigenvalues computed directly (``spectrum``): just
    below ``k_valid`` one eigenvalue is within 10 % of the expansion, at 2 k_valid none is."""
    fp = fx.anisotropic(2, 7, 10.0, tol=1e-4)
    S = slow_modes(fp, window="given", extend=(2,))
    fast = [m for m in S.modes if abs(m.c) > 10]
    assert len(fast) == 2 and all(abs(abs(m.c) - 32.818) < 1e-2 for m in fast)
    assert all(m.k_valid == max(m.k) for m in S.modes if abs(m.c) < 10)
    m = next(m for m in fast if m.side == "top")
    assert 0.8e-4 < m.k_valid < 1.5e-4  # measured 1.111e-4
    for k, inside in ((0.9 * m.k_valid, True), (2.0 * m.k_valid, False)):
        q = -1j * m.c * k - m.D * k**2
        lam = spectrum(fp, k)
        best = lam[np.argmin(np.abs(lam - q))]
        ok_re = abs(best.real - q.real) <= K_VALID_RTOL * abs(best.real)
        ok_im = abs(best.imag - q.imag) <= K_VALID_RTOL * abs(best)
        assert (ok_re and ok_im) == inside


def _profile(fp, depth, z, x, *, period, w0, k_max):
    """``sigma_zz(x, z)`` per unit transmitted force by the direct Fourier sum over
    ``k = 2 pi j / period <= k_max`` (a broad footprint ``w0`` makes the cut harmless).

    A half-plane (``depth = inf``) has neutral modes at ``k = 0`` that no bounded solution
    can sort, so its ``k = 0`` term is taken from the slab of depth ``period / 8``: it only
    shifts the profile by a constant of the order of the difference of the two forces.
    """
    T = transport(fp)
    load = make_load(T, "needle", w0=w0)
    k = np.arange(0.0, k_max, 2 * np.pi / period)
    z = np.atleast_1d(z)
    if np.isinf(depth):
        s0 = solve_wavenumbers(T, load, k[:1], z, period / 8, rtol=1e-8).sigma_zz
        s = np.concatenate([s0, solve_wavenumbers(T, load, k[1:], z, depth, rtol=1e-8).sigma_zz])
    else:
        s = solve_wavenumbers(T, load, k, z, depth, rtol=1e-8).sigma_zz
    s = s * load.footprint(k)[:, None]
    weights = np.where(k == 0, 1.0, 2.0)
    prof = (weights[:, None, None] * s[:, :, None] * np.exp(1j * np.outer(k, x))[:, None, :]).real
    return prof.sum(axis=0) / period / s[0].real[:, None]


def _stripe(x, prof, x_min):
    """Position of the largest local maximum of ``prof`` beyond ``x_min``."""
    inner = (prof[1:-1] > prof[:-2]) & (prof[1:-1] > prof[2:]) & (x[1:-1] > x_min)
    i = np.flatnonzero(inner)
    return x[1:-1][i[np.argmax(prof[1:-1][i])]] if i.size else np.nan


@pytest.fixture(scope="module")
def j7() -> fx.FixedPoint:
    return fx.anisotropic(2, 7, 10.0, tol=1e-4)


def test_j7_second_stripe_is_a_bottom_reflection(j7):
    """The second stripe meets the surface at (c_top + |c_bottom|) d + Delta, and a half-plane
    has nothing there.

    Measured surface intercepts (z = 1, footprint 4, period 8 d): 70.4 (d = 25) and 130.2
    (d = 50), a slope of 2.39 against 1.0969 + 1.1886 = 2.2855 (report kernels, footprint 1:
    2.36 from d = 50 to 100, 2.34 from 100 to 200). The half-plane has no stripe there, only a
    smooth background (0.17 of the stripe's height, varying by 0.07 of it over x = 50..90).
    """
    x = np.arange(0.0, 200.0, 0.25)
    opts = dict(w0=4.0, k_max=0.6)
    s25 = _profile(j7, 25.0, 1.0, x, period=200.0, **opts)[0]
    s50 = _profile(j7, 50.0, 1.0, x, period=400.0, **opts)[0]
    half = _profile(j7, np.inf, 1.0, x, period=200.0, **opts)[0]
    x25, x50 = _stripe(x, s25, 30.0), _stripe(x, s50, 60.0)
    slope = (x50 - x25) / 25.0
    assert J7_ROUND_TRIP - 0.05 < slope < J7_ROUND_TRIP + 0.2
    assert 5.0 < x25 - J7_ROUND_TRIP * 25 < 20.0  # the offset Delta (docs)
    i = np.argmin(np.abs(x - x25))
    assert half[i] < 0.25 * s25[i]  # measured 0.17: a smooth background, no stripe
    inside = (x > 50.0) & (x < 90.0)
    assert np.ptp(half[inside]) < 0.15 * s25[i]  # measured 0.07: flat where the slab peaks


@pytest.mark.parametrize("j", [5, 7])
def test_antisymmetric_force_balance_at_every_depth(j):
    """The transmitted force is the same at every depth, and the first moment
    ``integral x sigma_zz dx`` grows in z at the rate ``integral sigma_xz dx`` (force balance
    d_z sigma_zz + d_x sigma_xz = 0 in x-moments).

    Measured at d = 25: force spread 2.6e-14 (j = 5) and 1.7e-14 (j = 7); first-moment rate
    against sigma_xz 2.1e-8 (j = 5) and 1.5e-7 (j = 7), relative (the k = 1e-5 difference).
    """
    fp = fx.anisotropic(2, j, 10.0, tol=1e-4)
    T = transport(fp)
    load = make_load(T, "needle", w0=0.0)
    z = np.array([0.0, 2.0, 5.0, 12.5, 20.0, 25.0])
    k = 1e-5
    W = solve_wavenumbers(T, load, np.array([0.0, k]), z, 25.0, rtol=1e-8)
    force = W.sigma_zz[0].real
    assert np.ptp(force) <= 1e-12 * abs(force[0])
    first = -W.sigma_zz[1].imag / k  # sigma_hat(k) = M0 - i k M1 + ...
    shear = W.sigma_xz[0].real
    assert np.ptp(shear) <= 1e-12 * abs(force[0])
    rate = np.diff(first) / np.diff(z)
    assert np.max(np.abs(rate - shear[0])) <= 1e-6 * abs(shear[0])
    assert abs(shear[0]) > 0.1 * abs(force[0])  # antisymmetric: a real sideways force


def test_j5_negative_lobe_is_a_slow_mode_of_negative_force():
    """The j = 5 lobe is the top-controlled slow mode c = 0.912, whose needle amplitude is
    negative; with the main mode (c = 0.030) it predicts the lobe's depth relative to the peak
    at every depth, (sigma_3 / sqrt(D_3)) / (sigma_2 / sqrt(D_2)) = -0.157 (two Gaussians of
    variance 2 D z). Measured: -0.159 at z = d = 25 (footprint 1.5; -0.138 at z = 12.5, where
    the peaks still overlap); -0.158 to -0.162 for z >= 16 at d = 100 (report settings)."""
    fp = fx.anisotropic(2, 5, 10.0, tol=1e-4)
    S = slow_modes(fp, window="given", extend=(2,))
    lobe, main, side = sorted(S.top, key=lambda m: -m.c)
    assert lobe.c == pytest.approx(0.9117, abs=1e-3) and lobe.sigma_zz.real < 0
    # The three top modes carry the transmitted force: their amplitudes (half-space, k -> 0)
    # against the slab's k = 0 solve at d = 25 (measured 0.46190 and 0.46193).
    T = transport(fp)
    load = make_load(T, "needle", w0=0.0)
    slab = solve_wavenumbers(T, load, np.array([0.0]), np.array([0.0]), 25.0).sigma_zz[0, 0]
    fraction = slab.real / load.injected_force[1]
    assert S.transmitted.real / S.injected_force == pytest.approx(fraction, rel=1e-3)
    predicted = (lobe.sigma_zz.real / np.sqrt(lobe.D)) / (main.sigma_zz.real / np.sqrt(main.D))
    assert predicted == pytest.approx(-0.157, abs=2e-3)
    x = np.arange(-50.0, 50.0, 0.5)
    prof = _profile(fp, 25.0, 25.0, x, period=100.0, w0=1.5, k_max=2.5)[0]
    assert prof.min() / prof.max() == pytest.approx(predicted, rel=0.05)
    assert x[np.argmin(prof)] > 0 > side.c  # the lobe is on the side opposite the side peak
