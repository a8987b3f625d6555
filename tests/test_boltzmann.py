"""The Boltzmann right-hand side F and its Jacobian: force balance, finite differences."""

import numpy as np
import pytest

from fixedpoints import jacobian, rhs
from fixedpoints.star import Star, fourfold_star, sixfold_star

STARS = [sixfold_star()] + [fourfold_star(N, s) for N in (2, 3, 4) for s in range(1, N)]
IDS = [f"{st.n_dirs}-fold s={st.s}" for st in STARS]


def _random_P(star: Star, rng: np.random.Generator, n_levels: int = 6) -> np.ndarray:
    n_levels = 1 if star.level_shift == 0 else n_levels
    return rng.uniform(0.05, 3.0, size=(star.n_dirs, n_levels))


def _force(star: Star, F: np.ndarray, m0: int = 0) -> tuple[np.ndarray, float]:
    """``sum_{n,m} f_m n_n F[n, m]`` and the scale ``sum f_m |F|`` it is compared to."""
    f = star.levels(np.arange(m0, m0 + F.shape[1]))
    total = np.array([star.sin @ F @ f, star.cos @ F @ f])
    return total, float(np.sum(np.abs(F) * f))


def _pad(P: np.ndarray) -> np.ndarray:
    """``P`` with one empty level on each side."""
    zero = np.zeros((P.shape[0], 1))
    return np.hstack([zero, P, zero])


@pytest.mark.parametrize("star", STARS, ids=IDS)
@pytest.mark.parametrize("seed", range(5))
def test_force_balance_on_unbounded_window(star, seed):
    # P vanishes outside a finite set of levels; F on a window one level wider
    # each side (zero background beyond) is then F of the unbounded ladder.
    rng = np.random.default_rng(seed)
    P = _random_P(star, rng)
    if star.level_shift:
        P = _pad(P)
    F = rhs(star, P)
    total, scale = _force(star, F, m0=-1 if star.level_shift else 0)
    # Measured: |sum f n F| / sum f |F| <= 1.8e-16 over these stars and seeds.
    assert np.all(np.abs(total) <= 1e-14 * scale)


@pytest.mark.parametrize("star", STARS[1:], ids=IDS[1:])
def test_force_leaks_without_the_padding_levels(star):
    # Control: the same sum over the unpadded window misses the products that
    # leave it, so the identity above is not automatic (measured >= 6e-3).
    P = _random_P(star, np.random.default_rng(0))
    total, scale = _force(star, rhs(star, P))
    assert np.max(np.abs(total)) > 1e-4 * scale


def _central_difference(fun, P: np.ndarray, h: float = 1e-3) -> np.ndarray:
    """Central differences of ``fun`` in every component of ``P`` (exact for a quadratic)."""
    n = P.size
    J = np.empty((n, n))
    for c in range(n):
        dP = np.zeros(n)
        dP[c] = h
        dP = dP.reshape(P.shape)
        J[:, c] = ((fun(P + dP) - fun(P - dP)) / (2 * h)).ravel()
    return J


def _closed_rhs(star: Star, P: np.ndarray) -> np.ndarray:
    """F with the conservative closure, built from ``rhs`` on a padded window.

    The padding rows hold what leaves the window: splitting products below
    ``m_lo`` and fusion products above ``m_hi``. They re-enter two levels
    inside with their force kept (weights ``xi^-2`` and ``xi^2``).
    """
    if not star.level_shift:
        return rhs(star, P)
    F = rhs(star, _pad(P))
    inner = F[:, 1:-1].copy()
    inner[:, 1] += F[:, 0] / star.xi**2
    inner[:, -2] += F[:, -1] * star.xi**2
    return inner


@pytest.mark.parametrize("star", STARS, ids=IDS)
def test_jacobian_truncate_matches_finite_differences(star):
    P = _random_P(star, np.random.default_rng(1), n_levels=4)
    below, above = np.full(star.n_dirs, 0.7), np.full(star.n_dirs, 0.2)
    J = jacobian(star, P, "truncate").toarray()
    J_fd = _central_difference(lambda Q: rhs(star, Q, below, above), P)
    # F is quadratic, so central differences are exact up to rounding:
    # measured max |J - J_fd| <= 2.3e-12 (entries of order 1).
    assert np.max(np.abs(J - J_fd)) < 1e-10


@pytest.mark.parametrize("star", STARS, ids=IDS)
def test_jacobian_conservative_matches_finite_differences(star):
    P = _random_P(star, np.random.default_rng(2), n_levels=4)
    J = jacobian(star, P, "conservative").toarray()
    J_fd = _central_difference(lambda Q: _closed_rhs(star, Q), P)
    # Measured max |J - J_fd| <= 2.1e-12.
    assert np.max(np.abs(J - J_fd)) < 1e-10


@pytest.mark.parametrize("star", STARS, ids=IDS)
def test_conservative_closure_has_exact_left_null_vectors(star):
    P = _random_P(star, np.random.default_rng(3), n_levels=7)
    f = star.levels(np.arange(P.shape[1]))
    vx = np.outer(star.sin, f).ravel()
    vz = np.outer(star.cos, f).ravel()
    J = jacobian(star, P, "conservative")
    scale = abs(J).sum(axis=0).A1 * np.max(f)
    # Measured: |v^T J| / (column sum of |J| times max f) <= 2.5e-16.
    assert np.all(np.abs(J.T @ vx) <= 1e-14 * scale)
    assert np.all(np.abs(J.T @ vz) <= 1e-14 * scale)
    if star.level_shift:
        # Control: the truncated Jacobian loses force at the window's edges.
        Jt = jacobian(star, P, "truncate")
        assert np.max(np.abs(Jt.T @ vz)) > 1e-2 * np.max(scale)


def test_rejects_bad_input():
    star = fourfold_star(2)
    with pytest.raises(ValueError, match="P must have shape"):
        rhs(star, np.ones((6, 3)))
    with pytest.raises(ValueError, match="single level"):
        rhs(sixfold_star(), np.ones((6, 2)))
    with pytest.raises(ValueError, match="below must have shape"):
        rhs(star, np.ones((8, 3)), below=np.ones(3))
    with pytest.raises(ValueError, match="closure must be"):
        jacobian(star, np.ones((8, 3)), "open")
    with pytest.raises(ValueError, match="at least 2 levels"):
        jacobian(star, np.ones((8, 1)), "conservative")
