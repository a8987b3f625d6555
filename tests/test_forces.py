"""Stress tensor, contact-force distribution, its tail exponent and the density peaks."""

import math

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

import fixedpoints as fx
from fixedpoints import contact_forces, peak_level, tail_exponent

TINY = np.finfo(float).tiny


def _beta(N: int) -> float:
    """``beta = log 2 / log xi`` with ``xi = 2 cos(pi / 2N)``."""
    return math.log(2.0) / math.log(2.0 * math.cos(math.pi / (2 * N)))


# --- Stress ------------------------------------------------------------------------------

STRESS_MEMBERS = [
    fx.sixfold(2.0),
    fx.sixfold(1.7, 0.4),
    fx.isotropic(2, 10.0),
    fx.anisotropic(2, 1, 10.0),
    fx.anisotropic(2, 7, 10.0),
    fx.anisotropic(3, 1, 2.0, phase=0.6),
    fx.anisotropic(4, 2, 1.05),
]


@pytest.mark.parametrize("fp", STRESS_MEMBERS, ids=lambda fp: fp.label)
def test_stress_equals_the_direct_sum(fp):
    sigma = np.zeros((2, 2))
    for n in range(fp.star.n_dirs):
        u = np.array([math.sin(fp.theta[n]), math.cos(fp.theta[n])])
        for k, m in enumerate(fp.m):
            sigma += fp.star.xi ** float(m) * fp.P[n, k] * np.outer(u, u)
    # Measured relative difference <= 8e-16 (the direct sum uses math.sin/cos,
    # so cos(90 deg) = 6e-17 instead of the star's exact zero).
    np.testing.assert_allclose(fp.stress().tensor, sigma, rtol=1e-13, atol=1e-13 * sigma.max())


SYMMETRIC_MEMBERS = [fx.sixfold(3.0), fx.isotropic(3, 2.0)] + [
    fp
    for fp in (fx.anisotropic(N, j, 10.0) for N in (2, 3, 4) for j in range(1, 2 * N))
    if fp.admissible
]


@pytest.mark.parametrize("fp", SYMMETRIC_MEMBERS, ids=lambda fp: fp.label)
def test_mirror_symmetric_members_carry_no_shear(fp):
    s = fp.stress()
    # Measured |xz| / zz <= 6.3e-15 (rounding of the mirror pairs' densities).
    assert abs(s.xz) <= 1e-13 * s.zz


def test_tilted_members_carry_shear():
    # Control for the test above: tilting the anisotropy gives sigma_xz != 0.
    for fp in (
        fx.anisotropic(2, 1, 10.0, phase=0.6),
        fx.anisotropic(3, 1, 2.0, phase=0.3),
        fx.sixfold(2.0, 0.5),
    ):
        s = fp.stress()
        assert abs(s.xz) > 1e-2 * s.zz
    # The antisymmetric partner of j = 1 (sqrt2 sin theta_n) is the same dipole
    # turned by 90 degrees: symmetric under z -> -z, so no shear, but xx > zz.
    for fp in (fx.anisotropic(2, 7, 10.0), fx.anisotropic(3, 1, 2.0, False)):
        s = fp.stress()
        assert abs(s.xz) <= 1e-13 * s.zz and s.xx > s.zz


@pytest.mark.parametrize("a", [0.4, 1.0, 2.0, 5.0])
def test_sixfold_stress_closed_form(a):
    s = fx.sixfold(a).stress()
    c2, s2 = math.cos(math.pi / 6) ** 2, math.sin(math.pi / 6) ** 2
    np.testing.assert_allclose(s.zz, 2 * c2 * (a + 1 / a), rtol=1e-14)
    np.testing.assert_allclose(s.xx, 2 * s2 * (a + 1 / a) + 2, rtol=1e-14)
    assert abs(s.xz) <= 1e-15 * s.zz  # measured 1e-16 (rounding of sin 330 deg)


# --- Contact-force distribution -------------------------------------------------------------


@pytest.mark.parametrize(("N", "p"), [(2, 1.2), (2, 10.0), (3, 2.0), (4, 1e3)])
def test_isotropic_distribution_closed_form(N, p):
    fp = fx.isotropic(N, p)
    cf = contact_forces(fp)
    f = fp.star.xi ** cf.m.astype(float)
    spacing = f - fp.star.xi ** (cf.m - 1.0)
    # Pr(f_m) = sum_n P_m / (f_m - f_{m-1}) = 4N p^(-2^m) / (f_m - f_{m-1}).
    expected_log = math.log(4 * N) - 2.0**cf.m * math.log(p) - np.log(spacing)
    np.testing.assert_allclose(cf.f, f, rtol=1e-14)
    np.testing.assert_allclose(cf.spacing, spacing, rtol=1e-13)
    np.testing.assert_allclose(cf.log_probability, expected_log, rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(cf.probability, np.exp(expected_log), rtol=1e-12)


def test_anisotropic_distribution_sums_over_directions():
    fp = fx.anisotropic(3, 1, 2.0, phase=0.3)
    cf = contact_forces(fp)
    np.testing.assert_allclose(cf.level_density, fp.P.sum(axis=0), rtol=1e-13)
    np.testing.assert_allclose(
        cf.probability, fp.P.sum(axis=0) / (fp.f - fp.f / fp.star.xi), rtol=1e-13
    )


def test_log_probability_stays_exact_where_probability_underflows():
    fp = fx.anisotropic(2, 1, 10.0).with_window(-5, 40)
    cf = contact_forces(fp)
    assert np.all(cf.probability[cf.m >= 12] == 0.0)
    assert np.all(np.isfinite(cf.log_probability))
    # At large m, log Pr = log(2) + log p (-2^m + e_1 xi^m) - log spacing (e_1 = e_8 the maximum).
    e_max = fx.eigenvector(fp.star, 1, 0.0).max()
    m = 40.0
    expected = math.log(2.0) + math.log(10.0) * (-(2.0**m) + e_max * math.sqrt(2.0) ** m)
    expected -= math.log(cf.spacing[-1])
    np.testing.assert_allclose(cf.log_probability[-1], expected, rtol=1e-14)
    for x in (cf.probability, cf.level_density):
        assert not np.any((x != 0) & (np.abs(x) < TINY))


# --- Tail exponent ---------------------------------------------------------------------------


@pytest.mark.parametrize("p", [1.2, 2.0, 10.0])
@pytest.mark.parametrize(("N", "beta"), [(2, 2.0), (3, 1.2619)])
def test_isotropic_tail_exponent(N, beta, p):
    assert _beta(N) == pytest.approx(beta, abs=5e-5)
    fit = tail_exponent(contact_forces(fx.isotropic(N, p)))
    # The isotropic tail is an exact line: measured |beta - log2/log xi| <= 9e-16,
    # beta_err <= 8e-16, over 5 levels.
    assert fit.m.size >= 4
    assert abs(fit.beta - _beta(N)) < 1e-12
    assert fit.beta_err < 1e-12


@pytest.mark.parametrize(
    ("N", "m_min", "m_max", "tol"),
    [
        # Measured: 8-fold, m = 40..60: beta - 2 = 1.2e-7 (beta_err 2.3e-8).
        (2, 40, 60, 1e-6),
        # Measured: 12-fold, m = 100..140: beta - 1.26186 = 2.5e-8 (beta_err 2.7e-9).
        (3, 100, 140, 1e-7),
    ],
)
@pytest.mark.parametrize("p", [2.0, 10.0])
def test_j1_tail_exponent_far_out(N, m_min, m_max, tol, p):
    # The j = 1 member has a correction e_1 f^gamma (gamma = 1) in -log Pr, so the
    # fitted slope converges only like f^(gamma - beta) = (zeta_1/2)^m: fit far out,
    # on a window whose levels are kept exact in logarithms by the closed form.
    # (A window from tol = 1e-300 ends at m = 8..10, where the bias is 0.1-0.4.)
    fp = fx.anisotropic(N, 1, p).with_window(m_min - 2, m_max)
    fit = tail_exponent(contact_forces(fp), m_min=m_min)
    assert fit.m[0] == m_min and fit.m[-1] == m_max
    assert abs(fit.beta - _beta(N)) < tol
    # The bias is systematic: the curvature makes it about 5-11 times beta_err.
    assert fit.beta_err < abs(fit.beta - _beta(N))


@pytest.mark.parametrize("N", [2, 3])
def test_j1_tail_bias_decays_like_the_f_gamma_correction(N):
    # Moving the fit out by 20 levels divides the bias by (2/zeta_1)^20 = xi^(20 (beta - gamma))
    # (zeta_1 = xi, xi^beta = 2, gamma = 1).
    fp = fx.anisotropic(N, 1, 10.0).with_window(18, 60)
    cf = contact_forces(fp)
    near = tail_exponent(cf, m_min=20, m_max=40).beta - _beta(N)
    far = tail_exponent(cf, m_min=40, m_max=60).beta - _beta(N)
    xi = fp.star.xi
    # Measured ratios: 1025 (8-fold, predicted 1024) and 18.3 (12-fold, predicted 17.8).
    assert near / far == pytest.approx((2.0 / xi) ** 20, rel=0.05)


def test_tail_exponent_needs_three_levels():
    cf = contact_forces(fx.isotropic(2, 10.0))
    with pytest.raises(ValueError, match="at least 3 strong levels"):
        tail_exponent(cf, m_min=int(cf.m[-1]) - 1)


def test_contact_forces_refuses_sixfold_and_inadmissible_members():
    with pytest.raises(ValueError, match="4N-fold"):
        contact_forces(fx.sixfold(2.0))
    with pytest.raises(ValueError, match="not admissible"):
        contact_forces(fx.anisotropic(2, 2, 10.0))


# --- Peak level ---------------------------------------------------------------------------

PEAK_MEMBERS = [
    fx.anisotropic(2, 1, 10.0),
    fx.anisotropic(2, 7, 3.0),
    fx.anisotropic(3, 1, 10.0),
    fx.anisotropic(3, 11, 1.5),
    fx.anisotropic(4, 1, 2.0),
    fx.anisotropic(4, 2, 2.0),
    fx.anisotropic(4, 1, 2.0, phase=0.7, q0=1.3, x0=0.8),
    fx.anisotropic(4, 1, 3.0, s=2),
]


@pytest.mark.parametrize("fp", PEAK_MEMBERS, ids=lambda fp: fp.label)
def test_peak_level_matches_the_numerical_maximum(fp):
    m_star = peak_level(fp)
    peaked = np.flatnonzero(np.isfinite(m_star))
    assert peaked.size >= 2
    in_window = 0
    for n in peaked:
        res = minimize_scalar(
            lambda m, n=n: -fp.log_density(np.array([m]))[n, 0],
            bounds=(-100.0, 40.0),
            method="bounded",
            options={"xatol": 1e-10},
        )
        # Measured |m_numerical - m*| <= 1.2e-7 (optimizer tolerance on a flat top).
        assert res.x == pytest.approx(m_star[n], abs=1e-6)
        lo, hi = math.floor(m_star[n]), math.ceil(m_star[n])
        if lo >= fp.m[0] and hi <= fp.m[-1]:
            assert fp.m[np.argmax(fp.P[n])] in (lo, hi)
            in_window += 1
    assert in_window >= 2


def test_peak_level_is_independent_of_p():
    np.testing.assert_allclose(
        peak_level(fx.anisotropic(3, 1, 1.1)), peak_level(fx.anisotropic(3, 1, 1e3)), rtol=1e-14
    )


@pytest.mark.parametrize(
    "fp",
    [fx.isotropic(2, 10.0), fx.anisotropic(2, 1, 10.0), fx.anisotropic(3, 2, 10.0)],
    ids=lambda fp: fp.label,
)
def test_no_peak_means_monotone_decay(fp):
    # NaN where the density decreases monotonically with m: isotropic, y_n <= 0,
    # zeta = 1 (12-fold j = 2, all directions).
    m_star = peak_level(fp)
    flat = np.flatnonzero(np.isnan(m_star))
    assert flat.size > 0
    logP = fp.log_density(np.linspace(-60.0, 10.0, 701))[flat]
    assert np.all(np.diff(logP, axis=1) <= 1e-12)


def test_peak_level_nan_for_oscillating_members_and_refuses_sixfold():
    assert np.all(np.isnan(peak_level(fx.anisotropic(2, 3, 10.0))))  # zeta < 0
    with pytest.raises(ValueError, match="4N-fold"):
        peak_level(fx.sixfold(2.0))
