"""Closed-form fixed points: 6-fold line, 4N-fold families, normal form, issues, windows."""

import math

import numpy as np
import pytest
from scipy.optimize import root

import fixedpoints as fx
from fixedpoints.families import _density_issues
from fixedpoints.star import sixfold_star
from fixedpoints.window import MAX_LEVELS, STRONG_TOL

TINY = np.finfo(float).tiny
P_VALUES = (1.05, 2.0, 10.0, 1e3)


def _subnormal_count(x: np.ndarray) -> int:
    return int(np.count_nonzero((x != 0) & (np.abs(x) < TINY)))


def _members(N: int, s: int = 1):
    """Every member kind of the 4N-fold model: isotropic, each j as labelled, its
    antisymmetric partner (j < 2N) and a mix of the degenerate pair (``phase=``)."""
    for p in P_VALUES:
        yield fx.isotropic(N, p, s=s)
        for j in range(1, 4 * N):
            yield fx.anisotropic(N, j, p, s=s)
            if j < 2 * N:
                yield fx.anisotropic(N, j, p, False, s=s)
                yield fx.anisotropic(N, j, p, phase=0.4, s=s)


# --- 6-fold ---------------------------------------------------------------------------


def _sixfold_mirror_rhs(x: np.ndarray) -> np.ndarray:
    """F of the mirror-symmetric 6-fold state (P_down, P_h, P_up) on chains 1, 2, 3."""
    d, h, u = x
    return fx.rhs(sixfold_star(), np.array([[d], [h], [u], [u], [h], [d]]))[:3, 0]


def test_sixfold_mirror_symmetric_fixed_points_lie_on_the_line():
    # Solve F = 0 from many random positive starts. Every converged positive,
    # non-zero solution must have P_h = 1 and P_down * P_up = 1.
    rng = np.random.default_rng(0)
    found = []
    for start in np.exp(rng.uniform(np.log(0.05), np.log(20.0), size=(100, 3))):
        sol = root(_sixfold_mirror_rhs, start, method="hybr", options={"xtol": 1e-14})
        x = sol.x
        if not sol.success or np.max(np.abs(_sixfold_mirror_rhs(x))) > 1e-12:
            continue
        if np.all(x > 0) and np.max(x) > 1e-8:
            found.append(x)
    found = np.array(found)
    assert len(found) >= 30  # measured: 83 of 100 starts converge, 59 to positive points
    # Measured: max |P_h - 1| = 9e-16, max |P_down P_up - 1| = 1e-14.
    np.testing.assert_allclose(found[:, 1], 1.0, atol=1e-10)
    np.testing.assert_allclose(found[:, 0] * found[:, 2], 1.0, atol=1e-10)
    # The starts reach many points along the line, not one.
    assert np.ptp(np.log(found[:, 0])) > 2.0


@pytest.mark.parametrize("a", [0.3, 1.0, 2.0, 7.0])
def test_sixfold_symmetric_member_closed_form(a):
    fp = fx.sixfold(a)
    np.testing.assert_allclose(fp.P[:, 0], [a, 1, 1 / a, 1 / a, 1, a], rtol=1e-14)
    assert fp.residual() < 1e-15


@pytest.mark.parametrize("theta0", [0.1, 0.5, -1.2, math.pi / 3, 2.5])
@pytest.mark.parametrize("a", [0.5, 1.5, 4.0])
def test_sixfold_rotated_members_have_zero_residual(a, theta0):
    fp = fx.sixfold(a, theta0)
    # Measured: residual <= 1e-15.
    assert fp.residual() < 1e-14
    # A rotated member is not mirror symmetric (so the test is not the theta0 = 0 one).
    assert np.max(np.abs(fp.P[:, 0] - fp.P[::-1, 0])) > 1e-3


# Large angles: exact reduction below MAX_ANGLE = 1e6, refusal above. Measured before the
# reduction: residuals 7.6e-11, 9.4e-5, 0.12 and 0.37 at theta0 = 1e6, 1e12, 1e15, 1e300.
LARGE_ANGLES = [2 * math.pi + 0.3, -7.0, 1e3 + 0.25, -123456.7, 1e6]


@pytest.mark.parametrize("theta0", LARGE_ANGLES)
def test_sixfold_large_angles_are_reduced_exactly(theta0):
    fp = fx.sixfold(2.0, theta0)
    assert -math.pi < fp.params["theta0"] <= math.pi
    assert fp.residual() < 1e-14  # rounding level, as for |theta0| < pi
    # the same member as at the angle reduced by hand (cos and sin reduce exactly)
    reduced = math.atan2(math.sin(theta0), math.cos(theta0))
    np.testing.assert_allclose(fp.P, fx.sixfold(2.0, reduced).P, rtol=1e-14)


@pytest.mark.parametrize("phase", LARGE_ANGLES)
def test_anisotropic_large_phases_are_reduced_exactly(phase):
    fp = fx.anisotropic(2, 1, 10.0, phase=phase)
    reduced = math.atan2(math.sin(phase), math.cos(phase))
    assert fp.admissible and fp.params["phase"] == pytest.approx(reduced, abs=1e-15)
    assert np.max(np.abs(fp.residual())) < 1e-12
    np.testing.assert_allclose(fp.P, fx.anisotropic(2, 1, 10.0, phase=reduced).P, rtol=1e-13)
    star = fx.fourfold_star(2)
    np.testing.assert_allclose(
        fx.eigenvector(star, 1, phase), fx.eigenvector(star, 1, reduced), atol=1e-15
    )


@pytest.mark.parametrize(
    "call",
    [
        lambda: fx.sixfold(2.0, theta0=1e300),
        lambda: fx.sixfold(2.0, theta0=1e12),
        lambda: fx.sixfold(2.0, theta0=-1e15),
        lambda: fx.sixfold(2.0, theta0=1.000001e6),
        lambda: fx.anisotropic(2, 1, 10.0, phase=1e300),
        lambda: fx.eigenvector(fx.fourfold_star(2), 1, -1e12),
    ],
)
def test_angles_too_large_to_resolve_are_refused(call):
    with pytest.raises(ValueError, match=r"(theta0|phase) must lie in \[-1e\+06, 1e\+06\]"):
        call()


# --- 4N-fold: residuals on the window ---------------------------------------------------


@pytest.mark.parametrize(("N", "s"), [(2, 1), (3, 1), (4, 1), (4, 2)])
def test_every_admissible_member_solves_F_on_its_window(N, s):
    residuals = [fp.residual() for fp in _members(N, s) if fp.admissible]
    # Admissible per p (isotropic + labelled j + partner and mix for j < 2N):
    # N=2: 1 + 4 + 2*2 = 9; N=3 and N=4 (s = 1, 2): 1 + 8 + 2*4 = 17.
    assert len(residuals) == {2: 9, 3: 17, 4: 17}[N] * len(P_VALUES)
    # Measured max residual: 2.5e-14 (N=2), 6.7e-14 (N=3), 1.5e-13 (N=4, j=7, p=1e3),
    # 3.1e-14 (N=4, s=2).
    assert max(residuals) < 1e-12


def test_isotropic_closed_form():
    fp = fx.isotropic(2, 10.0)
    np.testing.assert_allclose(fp.P, np.broadcast_to(10.0 ** -(2.0**fp.m), fp.P.shape), rtol=1e-14)
    assert fp.admissible and fp.family == "isotropic"


def test_symmetric_and_antisymmetric_shapes():
    N = 3
    mirror = fx.fourfold_star(N).mirror
    for j in (1, 2, 4, 5):
        sym = fx.anisotropic(N, j, 3.0)
        anti = fx.anisotropic(N, j, 3.0, False)
        # Measured: relative mirror asymmetry <= 2.2e-13 (where log P ~ -40).
        np.testing.assert_allclose(sym.P, sym.P[mirror], rtol=1e-12)
        # Antisymmetric: e_n -> -e_n under the mirror, so log P flips its x0 term.
        assert np.max(np.abs(anti.P - anti.P[mirror])) > 1e-3
        np.testing.assert_allclose(anti.params["phase"], math.pi / 2)
    # j > 2N are the paper's antisymmetric members: sqrt2 sin(j theta_n).
    e = fx.eigenvector(fx.fourfold_star(N), 4 * N - 1, 0.0)
    np.testing.assert_allclose(e, -e[mirror], atol=1e-15)


def test_phase_mixes_the_degenerate_pair():
    star = fx.fourfold_star(4)
    for j in (1, 2, 6):
        e = fx.eigenvector(star, j, 0.7)
        cos, sin = fx.eigenvector(star, j, 0.0), fx.eigenvector(star, j, math.pi / 2)
        np.testing.assert_allclose(e, math.cos(0.7) * cos + math.sin(0.7) * sin, atol=1e-14)
        # Every mix is an eigenvector: e_{n-1} + e_{n+1} = zeta_j e_n.
        np.testing.assert_allclose(np.roll(e, 1) + np.roll(e, -1), fx.zeta(4, j) * e, atol=1e-13)
        np.testing.assert_allclose(e @ e, 16.0, rtol=1e-14)


# --- Normal form ---------------------------------------------------------------------------

NORMAL_CASES = [
    dict(N=2, j=1, p=3.0, q0=1.7, x0=0.6),
    dict(N=2, j=7, p=1.5, q0=0.8, x0=1.3),
    dict(N=3, j=1, p=3.0, q0=0.5, x0=2.0),
    dict(N=3, j=1, p=2.0, q0=1.2, x0=0.9, phase=0.4),
    dict(N=4, j=2, p=5.0, q0=2.0, x0=3.0),
    dict(N=4, j=15, p=3.0, q0=1.3, x0=0.7),
    dict(N=4, j=1, p=3.0, q0=1.5, x0=1.2, s=2),
]
M_REAL = np.linspace(-12.0, 6.0, 73)  # real levels, off the integer lattice


def _log_P(case: dict, m: np.ndarray, **change) -> np.ndarray:
    kw = {**case, **change}
    N, j, p = kw.pop("N"), kw.pop("j"), kw.pop("p")
    return fx.anisotropic(N, j, p, **kw).log_density(m)


@pytest.mark.parametrize("case", NORMAL_CASES)
def test_force_scale_rescaling_is_a_shift_in_m(case):
    # (q0, x0) -> (2^nu q0, zeta^nu x0) gives P(m) -> P(m + nu).
    z = fx.zeta(case["N"], case["j"], case.get("s", 1))
    nu = 0.37
    shifted = _log_P(case, M_REAL, q0=2.0**nu * case["q0"], x0=z**nu * case["x0"])
    np.testing.assert_allclose(shifted, _log_P(case, M_REAL + nu), rtol=1e-13, atol=1e-13)


@pytest.mark.parametrize("case", NORMAL_CASES)
def test_power_rescaling_leaves_the_densities_unchanged(case):
    # (p, q0, x0) -> (p^q0, 1, x0/q0).
    new = _log_P(case, M_REAL, p=case["p"] ** case["q0"], q0=1.0, x0=case["x0"] / case["q0"])
    np.testing.assert_allclose(new, _log_P(case, M_REAL), rtol=1e-13, atol=1e-13)


@pytest.mark.parametrize("case", NORMAL_CASES)
def test_normal_form_describes_the_same_densities(case):
    kw = dict(case)
    fp = fx.anisotropic(kw.pop("N"), kw.pop("j"), kw.pop("p"), **kw)
    nf = fx.normal_form(fp)
    normal = nf.fixed_point
    assert normal.params["q0"] == 1.0 and normal.params["x0"] == 1.0
    assert normal.params["phase"] == fp.params["phase"]
    # Same densities up to the shift m -> m - nu, at real m. Measured relative
    # error <= 1.5e-12 (|log P| up to 256 on this grid).
    np.testing.assert_allclose(
        normal.density(M_REAL - nf.nu), fp.density(M_REAL), rtol=1e-11, atol=0
    )
    assert normal.admissible and normal.residual() < 1e-12


def test_normal_form_refuses_what_it_cannot_rescale():
    with pytest.raises(ValueError, match="needs an anisotropic member"):
        fx.normal_form(fx.isotropic(2, 3.0))
    with pytest.raises(ValueError, match="0 < zeta < 2"):
        fx.normal_form(fx.anisotropic(2, 3, 3.0))  # zeta < 0
    with pytest.raises(ValueError, match="x0 > 0"):
        fx.normal_form(fx.anisotropic(2, 1, 3.0, x0=-1.0))
    with pytest.raises(ValueError, match="beyond the float range"):
        fx.normal_form(fx.anisotropic(3, 1, 3.0, q0=0.5, x0=5.0))


# --- What is wrong with a member -------------------------------------------------------------


def _has(messages: tuple[str, ...], text: str) -> bool:
    return any(text in msg for msg in messages)


def test_zeta_zero_is_undefined():
    fp = fx.anisotropic(2, 2, 10.0)  # zeta_2 = 2 cos(pi/2) = 0
    assert not fp.admissible and _has(fp.issues, "zeta_j = 0")
    assert fp.m[0] >= 0  # shown only where zeta^m is defined


def test_weak_zeta_diverges_at_the_weak_end():
    fp = fx.anisotropic(4, 3, 10.0)  # |zeta_3| = 0.765
    assert not fp.admissible
    assert _has(fp.issues, "< 1: weak-chain densities diverge")
    assert _has(fp.issues, "not finite")


def test_negative_zeta_oscillates_but_is_admissible():
    fp = fx.anisotropic(2, 3, 10.0)  # zeta_3 = -sqrt2
    assert fp.admissible and _has(fp.remarks, "oscillate")
    assert not _has(fx.anisotropic(2, 1, 10.0).remarks, "oscillate")


def test_non_finite_and_negative_densities_are_reported():
    # Closed forms P = p^(...) are never negative; the check itself is tested directly.
    assert _density_issues(np.array([[1.0, 0.5]])) == []
    assert _has(tuple(_density_issues(np.array([[1.0, -1e-3]]))), "negative")
    assert _has(tuple(_density_issues(np.array([[1.0, np.inf]]))), "not finite")
    assert _has(tuple(_density_issues(np.array([[np.nan, 1.0]]))), "not finite")


def test_j_2N_at_normal_form_does_not_decay():
    for N in (2, 3):
        fp = fx.anisotropic(N, 2 * N, 10.0)
        assert not fp.admissible and _has(fp.issues, "do not decay at large m")
    # With q0 > max(x0 e_n) = 1 the same family decays and is a fixed point.
    fp = fx.anisotropic(2, 4, 10.0, q0=2.0)
    assert fp.admissible and fp.residual() < 1e-12


def test_unrepresentable_densities_are_reported():
    # x0/q0 = 2.8 pushes the peak density to exp(3300) near m = 15.
    fp = fx.anisotropic(4, 1, 2.0, phase=0.7, x0=1.7, q0=0.6)
    assert not fp.admissible and _has(fp.issues, "too large to represent")


@pytest.mark.parametrize(
    ("call", "error", "match"),
    [
        (lambda: fx.isotropic(2, 1.0), ValueError, "p must be > 1"),
        (lambda: fx.anisotropic(2, 1, 0.5), ValueError, "p must be > 1"),
        (lambda: fx.isotropic(1, 2.0), ValueError, "N must be an integer >= 2"),
        (lambda: fx.anisotropic(1, 1, 2.0), ValueError, "N must be an integer >= 2"),
        (lambda: fx.isotropic(2.0, 2.0), TypeError, "N must be an integer"),
        (lambda: fx.anisotropic(2, 0, 2.0), ValueError, "j must satisfy 1 <= j <= 4N - 1"),
        (lambda: fx.anisotropic(2, 8, 2.0), ValueError, "j must satisfy 1 <= j <= 4N - 1"),
        (lambda: fx.anisotropic(2, 1.0, 2.0), TypeError, "j must be an integer"),
        (lambda: fx.anisotropic(2, 1, math.nan), ValueError, "p must be finite"),
        (lambda: fx.isotropic(2, math.inf), ValueError, "p must be finite"),
        (lambda: fx.anisotropic(2, 1, 2.0, q0=math.inf), ValueError, "q0 must be finite"),
        (lambda: fx.anisotropic(2, 1, 2.0, x0=math.nan), ValueError, "x0 must be finite"),
        (lambda: fx.anisotropic(2, 1, 2.0, phase=math.inf), ValueError, "phase must be finite"),
        (lambda: fx.anisotropic(2, 1, 2.0, q0=0.0), ValueError, "q0 must be > 0"),
        (lambda: fx.isotropic(2, 2.0, tol=math.nan), ValueError, "tol must be finite"),
        (lambda: fx.isotropic(2, 2.0, tol=1.0), ValueError, r"tol must lie in \(0, 1\)"),
        (lambda: fx.isotropic(2, 2.0, s=2), ValueError, "s must satisfy 1 <= s < N"),
        (lambda: fx.anisotropic(2, 5, 2.0, True), ValueError, "antisymmetric member"),
        (lambda: fx.anisotropic(2, 4, 2.0, phase=0.3), ValueError, "phase mixes a pair only"),
        (lambda: fx.sixfold(0.0), ValueError, "a must be > 0"),
        (lambda: fx.sixfold(math.nan), ValueError, "a must be finite"),
        (lambda: fx.sixfold(2.0, math.inf), ValueError, "theta0 must be finite"),
    ],
)
def test_bad_parameters_are_refused(call, error, match):
    with pytest.raises(error, match=match):
        call()


# --- Windows and underflow -------------------------------------------------------------------


@pytest.mark.parametrize(
    "make",
    [
        lambda tol: fx.isotropic(2, 10.0, tol=tol),
        lambda tol: fx.anisotropic(2, 1, 10.0, tol=tol),
        lambda tol: fx.anisotropic(3, 1, 1.05, tol=tol),
        lambda tol: fx.anisotropic(4, 7, 1e3, tol=tol),
    ],
)
def test_window_follows_the_tolerance(make):
    previous = None
    for tol in (1e-4, 1e-8, 1e-13):
        fp = make(tol)
        ms = np.arange(-MAX_LEVELS, MAX_LEVELS + 1)
        logP = np.max(fp.log_density(ms), axis=0)
        logS = logP + ms * math.log(fp.star.xi)  # log of f_m max_n P[n, m]
        P_max, S_max = np.max(logP), np.max(logS)

        def level(m, logP=logP, logS=logS):
            return logP[m + MAX_LEVELS], logS[m + MAX_LEVELS]

        lo, hi = fp.m[0], fp.m[-1]
        log_tol, log_strong = math.log(tol), math.log(min(tol, STRONG_TOL))
        # Weak end: the last level whose stress is still >= tol of the maximum.
        assert level(lo)[1] >= S_max + log_tol > level(lo - 1)[1]
        # Strong end: beyond it both the density and the stress are negligible
        # (relative to min(tol, STRONG_TOL)).
        assert level(hi)[0] >= P_max + log_strong or level(hi)[1] >= S_max + log_strong
        assert level(hi + 1)[0] < P_max + log_strong and level(hi + 1)[1] < S_max + log_strong
        if previous is not None:
            assert lo <= previous[0] and hi >= previous[1]
        previous = (lo, hi)


@pytest.mark.parametrize("N", [2, 3, 4])
def test_no_subnormal_numbers_in_densities_or_jacobians(N):
    checked = 0
    for fp in _members(N):
        if not fp.admissible:
            continue
        wide = fp.with_window(fp.m[0] - 3, fp.m[-1] + 6)
        for g in (fp, wide):
            assert _subnormal_count(g.P) == 0
            for closure in ("conservative", "truncate"):
                assert _subnormal_count(g.jacobian(closure).data) == 0
            checked += 1
    assert checked > 50


def test_subnormal_densities_are_flushed_to_zero():
    # p = 10^(310/64): the closed form gives P = 1e-310 (subnormal) at m = 6.
    fp = fx.isotropic(2, 10.0 ** (310 / 64)).with_window(0, 8)
    assert fp.log_density(np.array([6]))[0, 0] == pytest.approx(-310 * math.log(10.0))
    assert np.all(fp.P[:, 6:] == 0.0) and np.all(fp.P[:, 5] > TINY)
    for closure in ("conservative", "truncate"):
        assert _subnormal_count(fp.jacobian(closure).data) == 0
