"""Tests of response.spectrum: slow modes, their kind, side, convergence and needle amplitudes.

Tolerances are set from measured errors (6-fold fits: |dc|, |dD|/D <= 2e-9;
8-fold j=1 fit vs perturbation theory: 3e-7; elliptic b: 2e-5), with a
margin of about 10-50.
"""

from __future__ import annotations

import numpy as np
import pytest

import fixedpoints as fx
from fixedpoints.linear import transport
from fixedpoints.neutral import neutral_manifold
from response.modes import (
    K_MAX,
    K_MIN,
    LADDER_GAP,
    ModeRecord,
    SlowModes,
    k_ladder,
    perturbative_modes,
    slow_modes,
    spectral_gap,
    spectral_gaps,
    spectrum,
)
from response.sweeps.records import MODE_FIELDS

SQRT3 = np.sqrt(3.0)


def d_sixfold(a: float) -> float:
    """``D(a) = 4 a^2 / (sqrt3 (a^4 - 1))`` (docs/numerics.rst, the 6-fold closed forms)."""
    return 4 * a**2 / (SQRT3 * (a**4 - 1))


@pytest.fixture(scope="module")
def j1() -> fx.FixedPoint:
    """The 8-fold j=1 member at p=10 on a short window (m_lo = -15)."""
    return fx.anisotropic(2, 1, 10, tol=1e-6).with_window(-15, 3)


@pytest.fixture(scope="module")
def j1_modes(j1) -> SlowModes:
    return slow_modes(j1, window="given", extend=5)


@pytest.mark.parametrize("a", [1.2, 1.5, 2.0, 3.0, 5.0])
def test_sixfold_hyperbolic_pair(a):
    S = slow_modes(fx.sixfold(a))
    assert len(S) == 2 and S.classification == "hyperbolic"
    assert np.allclose(S.directions, [-1 / SQRT3, 1 / SQRT3], rtol=0, atol=1e-7)
    for m in S:
        assert (m.side, m.kind) == ("top", "hyperbolic")
        assert abs(m.power - 2) < 0.01
        assert abs(abs(m.c) * SQRT3 - 1) < 1e-7
        assert abs(m.D / d_sixfold(a) - 1) < 1e-7
        assert np.isnan(m.b)
        assert m.converged and m.windows == ((0, 0),)


def test_sixfold_isotropic_is_elliptic():
    S = slow_modes(fx.sixfold(1.0))
    assert S.classification == "elliptic" and S.zero_modes == (4,)
    assert S.semisimple == (False,)  # all four reduced eigenvalues vanish: a Jordan block
    assert S.directions == ()
    assert sorted(m.side for m in S) == ["bottom", "bottom", "top", "top"]
    for m in S:
        assert m.kind == "elliptic" and abs(m.power - 1) < 0.01
        assert np.isnan(m.D) and np.isnan(m.D_pt)
        assert abs(m.b - (1 if m.side == "top" else -1)) < 2e-4
        assert abs(m.c) < 1e-4


@pytest.mark.parametrize("a", [0.5, 0.8])
def test_sixfold_below_one_is_bottom_controlled(a):
    S = slow_modes(fx.sixfold(a))
    assert S.classification == "bottom-controlled"
    assert S.directions == () and S.transmitted == 0
    for m in S:
        assert (m.side, m.kind) == ("bottom", "hyperbolic")
        assert abs(m.D / d_sixfold(a) - 1) < 1e-7 and m.D < 0


def test_spectrum_at_small_k():
    lam = spectrum(fx.sixfold(2.0), 0.01)
    D = d_sixfold(2.0)
    assert np.allclose(lam[:2].real, -D * 1e-4, rtol=1e-3)
    assert np.allclose(np.sort(lam[:2].imag), [-0.01 / SQRT3, 0.01 / SQRT3], rtol=1e-3)
    assert np.allclose(lam[2:].real, [1.2373, 3.2167], atol=1e-4)
    assert spectrum(fx.sixfold(2.0), [0.01, 0.02]).shape == (2, 4)


def test_perturbation_theory_matches_fit_sixfold():
    for m in slow_modes(fx.sixfold(2.0)):
        assert abs(m.c - m.c_pt) < 1e-8
        assert abs(m.D / m.D_pt - 1) < 1e-8
        assert abs(m.D_pt / d_sixfold(2.0) - 1) < 1e-12


def test_eightfold_j1_counts_and_perturbation_theory(j1, j1_modes):
    S = j1_modes
    counts = neutral_manifold(j1).per_subnetwork
    assert len(S) == sum(b.zero_modes for b in counts) == 6
    for s, b in enumerate(counts):
        assert sum(m.subnetwork == s for m in S) == b.zero_modes
    # Independently: eigenvalues that shrink in proportion to k (factor 4 in k).
    T = transport(j1)
    small = [np.sort(np.abs(np.linalg.eigvals(T.matrix(k)))) for k in (2e-3, 5e-4)]
    assert np.sum(small[1] < 0.3 * small[0]) == len(S)
    assert S.semisimple == (True, True) and S.classification == "hyperbolic"
    for m in S:
        assert m.side == "top" and m.kind == "hyperbolic" and m.resolved
        assert abs(m.c - m.c_pt) < 1e-5
        assert abs(m.D / m.D_pt - 1) < 1e-5
    # The mirror n -> 4N+1-n swaps the sub-networks and c -> -c.
    c = {s: sorted(m.c for m in S if m.subnetwork == s) for s in (0, 1)}
    assert np.allclose(c[0], -np.array(c[1][::-1]), atol=1e-9)


def test_convergence_flag_is_honest(j1, j1_modes):
    # Measured: from m_lo = -15 to -20, D changes by ~5e-5 relative (conservative closure),
    # confirmed by perturbation theory on each window separately.
    S = j1_modes
    # The own window, its weak extension, and (since both ends are checked) its strong one.
    assert S.windows == ((-15, 3), (-20, 3), (-15, 4))
    assert S.window_ends == ("reference", "weak", "strong")
    longer = slow_modes(j1.with_window(-20, 3), window="given", extend=())
    for m in S:
        twin = min(longer, key=lambda x: abs(x.c - m.c))  # sub-network labels follow parity
        change = abs(twin.D_pt / m.D_pt - 1)
        assert 1e-6 < change < 1e-3
        assert m.converged == (abs(m.D_windows[1] / m.D_windows[0] - 1) <= 1e-3)
        assert abs(m.D_windows[1] / twin.D - 1) < 1e-5
    assert S.converged
    assert not any(m.converged for m in slow_modes(j1, window="given", extend=5, rtol=1e-6))


def test_too_short_window_is_not_converged(j1):
    # At m_lo = -10 one zero eigenvalue per sub-network is lifted to ~4e-6, so no
    # ladder point is asymptotic: the fits are flagged unresolved and unconverged.
    S = slow_modes(j1.with_window(-10, 3), window="given", extend=5)
    assert S.zero_modes == (2, 2)
    assert not S.converged
    for m in S:
        assert not m.resolved and not m.converged
        assert not np.isclose(m.c_windows[0], m.c_windows[1], rtol=0, atol=1e-3)


def test_twelvefold_j1_D_keeps_moving():
    fp = fx.anisotropic(3, 1, 10, tol=1e-6).with_window(-15, 4)
    S = slow_modes(fp, window="given", extend=5, n_k=10)
    assert len(S) == 6 and S.classification == "hyperbolic"
    assert not S.converged
    for m in S:
        assert m.D_windows[1] > 1.1 * m.D_windows[0] > 0  # D grows with the weak end
        assert abs(m.c_windows[1] - m.c_windows[0]) < 1e-3  # while c is converged


def test_needle_excites_the_symmetric_pair_equally():
    a = 2.0
    S = slow_modes(fx.sixfold(a))
    s = [m.sigma_zz for m in S]  # mirror images: k -> -k, so conjugates
    assert abs(s[0] - s[1].conjugate()) < 1e-12
    assert abs(s[0].imag) < 1e-5 * abs(s[0])
    # All of the transmitted vertical force is carried by the slow pair (docs/numerics.rst).
    assert abs(S.transmitted / ((1 - a**-2) * S.injected_force) - 1) < 1e-9


def test_needle_in_eightfold_j1_is_mirror_symmetric(j1_modes):
    by_c = {round(m.c, 6): m.sigma_zz for m in j1_modes}
    for c, s in by_c.items():
        assert abs(by_c[-c] - s.conjugate()) < 1e-6
    assert 0 < j1_modes.transmitted.real <= j1_modes.injected_force


def test_custom_load_is_linear():
    fp = fx.sixfold(3.0)
    T = transport(fp)
    g = np.arange(1.0, T.down.size + 1)
    s1 = np.array([m.sigma_zz for m in slow_modes(fp, load=g)])
    s2 = np.array([m.sigma_zz for m in slow_modes(fp, load=2 * g)])
    assert np.allclose(s2, 2 * s1, rtol=1e-12, atol=0)
    with pytest.raises(ValueError):
        slow_modes(fp, load=np.ones(T.down.size + 1))


def test_bad_ladder_is_refused():
    with pytest.raises(ValueError):
        slow_modes(fx.sixfold(2.0), k_max=1e-6, k_min=1e-2)
    with pytest.raises(ValueError):
        slow_modes(fx.sixfold(2.0), n_k=2)


@pytest.mark.parametrize("a", [0.5, 1.5, 2.0, 5.0])
def test_perturbative_modes_are_the_sixfold_closed_forms(a):
    """Degenerate perturbation theory on ker M(0), against c = 1/sqrt3 and D(a) (measured
    |dc| <= 1.6e-15, |dD|/D <= 3.1e-15)."""
    T = transport(fx.sixfold(a))
    M0, M1, M2 = T.expansion()
    (sub,) = T.subnetworks
    ix = np.ix_(sub, sub)
    c, D = perturbative_modes(M0[ix], M1[ix], M2[ix], 2)
    np.testing.assert_allclose(np.sort(c), [-1 / SQRT3, 1 / SQRT3], rtol=0, atol=1e-13)
    np.testing.assert_allclose(D, [d_sixfold(a)] * 2, rtol=1e-12)


@pytest.mark.parametrize(
    "fp",
    [
        fx.sixfold(2.0),
        fx.anisotropic(2, 1, 10, tol=1e-6).with_window(-15, 3),
        fx.isotropic(2, 10.0, tol=1e-3),
        fx.anisotropic(3, 1, 10.0),
    ],
    ids=["6-fold", "8-fold j=1", "8-fold iso", "12-fold j=1"],
)
def test_spectral_gap_is_the_first_eigenvalue_beyond_the_zero_modes(fp):
    """Independent route: the eigenvalue moduli of the whole M(0) (spectrum at k = 0) past the
    zero modes that neutral_manifold counts from the ranks of J's blocks' A0 powers."""
    w = np.sort(np.abs(spectrum(fp, 0.0)))
    n0 = neutral_manifold(fp).zero_modes
    assert w[n0 - 1] < 1e-6 * w[n0]  # the zero modes are apart from the gap
    assert spectral_gap(fp) == pytest.approx(w[n0], rel=1e-12)
    gaps = spectral_gaps(fp)
    assert len(gaps) == len(transport(fp).subnetworks) and min(gaps) == spectral_gap(fp)


def test_k_ladder_scales_the_default_ladder_by_the_gap():
    S = slow_modes(fx.sixfold(2.0))
    assert (S.modes[0].k[0], S.modes[0].k[-1]) == (K_MAX, K_MIN)  # slow_modes' own default
    default = {"k_max": 1e-2, "k_min": 1e-6}
    assert k_ladder(1.0) == k_ladder(LADDER_GAP) == k_ladder(np.inf) == default
    small = k_ladder(0.005)  # a tenth of LADDER_GAP: both ends a tenth
    assert small["k_max"] == pytest.approx(1e-3, rel=1e-15)
    assert small["k_min"] == pytest.approx(1e-7, rel=1e-15)
    # The 12-fold j = 1 member at p = 10 has a gap of 6.2e-3 on its default window.
    gap = spectral_gap(fx.anisotropic(3, 1, 10.0))
    assert gap == pytest.approx(6.1638e-3, rel=1e-4)
    assert k_ladder(gap)["k_max"] == pytest.approx(1e-2 * gap / 0.05, rel=1e-15)
    for bad, exc in ((0.0, ValueError), (-1.0, ValueError), (np.nan, ValueError), ("1", TypeError)):
        with pytest.raises(exc, match="gap"):
            k_ladder(bad)


def test_mode_record_round_trip(j1_modes):
    """One record for summary.json (every field) and for a sweep (MODE_FIELDS only)."""
    for m in j1_modes.modes:
        full = ModeRecord.of(m)
        np.testing.assert_equal(full.to_dict(), {f: getattr(m, f) for f in full.to_dict()})
        np.testing.assert_equal(ModeRecord.from_dict(full.to_dict()).to_dict(), full.to_dict())
        kept = ModeRecord.of(m, MODE_FIELDS)
        assert list(kept.to_dict(MODE_FIELDS)) == list(MODE_FIELDS)
        np.testing.assert_equal(kept.to_dict(MODE_FIELDS), full.to_dict(MODE_FIELDS))
        np.testing.assert_equal(
            ModeRecord.from_dict(kept.to_dict(MODE_FIELDS)).to_dict(), kept.to_dict()
        )
        assert np.isnan(kept.c_pt) and kept.resolved is None and kept.c_windows == ()
