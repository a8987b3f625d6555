"""Neutral directions at fixed points: dim ker J and the zero modes of A0 = M(0)."""

import math

import numpy as np
import pytest

import fixedpoints as fx
from fixedpoints.linear import transport

RTOLS = (1e-12, 1e-10, 1e-8)


def _weak_cut(fp: fx.FixedPoint, m_lo: int = -30) -> fx.FixedPoint:
    """The member on its own strong end but cut at ``m_lo`` at the weak end.

    The counts depend on the strong end (a dropped level holding densities
    ``P`` leaves near-null singular values of about ``P``) but not on the weak
    end: measured, the margins are the same for ``m_lo = -30`` and the full
    ``tol = 1e-13`` windows (``m_lo = -51 .. -90``), at a tenth of the cost.
    """
    return fp.with_window(m_lo, int(fp.m[-1]))


def _stable_counts(fp: fx.FixedPoint, *, sweep: bool = False) -> fx.NeutralManifold:
    """Counts at rtol = 1e-10, shown to be the same for every rtol in [1e-12, 1e-8].

    No singular value of any rank decision lies in that range (``margin``), so
    every decision, and hence every count, is the same across it; ``sweep``
    also recomputes at the ends of the range and compares.
    """
    nm = fx.neutral_manifold(fp, rtol=RTOLS[1])
    assert nm.margin[0] < RTOLS[0] and nm.margin[1] > RTOLS[-1]
    if sweep:
        for rtol in (RTOLS[0], RTOLS[-1]):
            other = fx.neutral_manifold(fp, rtol=rtol)
            assert (other.null_dim, other.zero_modes, other.kernel_dims) == (
                nm.null_dim,
                nm.zero_modes,
                nm.kernel_dims,
            )
            assert [b.kernel_dims for b in other.per_subnetwork] == [
                b.kernel_dims for b in nm.per_subnetwork
            ]
    return nm


@pytest.mark.parametrize("a", [1.5, 2.0, 3.0])
def test_sixfold_line_has_two_neutral_directions(a):
    nm = _stable_counts(fx.sixfold(a), sweep=True)
    assert nm.null_dim == 2 and nm.zero_modes == 2
    assert nm.kernel_dims == (2,) and nm.diagonalisable
    assert len(nm.per_subnetwork) == 1


def test_sixfold_isotropic_point_is_nilpotent():
    fp = fx.sixfold(1.0)
    nm = _stable_counts(fp, sweep=True)
    A0 = transport(fp).matrix(0.0)
    assert A0.shape == (4, 4)
    # All four reduced eigenvalues vanish: two Jordan blocks of size 2.
    assert nm.zero_modes == 4 and nm.kernel_dims == (2, 4)
    assert nm.null_dim == 2 and not nm.diagonalisable
    # Why eigenvalues are not counted: rounding moves them to about sqrt(eps).
    # Measured |eig| = 1.5e-8 and 4.9e-8, while ||A0^2|| = 2.4e-15.
    assert np.max(np.abs(np.linalg.eigvals(A0))) > 1e-10
    assert np.max(np.abs(A0 @ A0)) < 1e-13


# The slow-mode count for the response: (null_dim, zero_modes, per-sub-network kernel dims).
# Measured at rtol = 1e-10 on the full tol = 1e-13 windows and on the m_lo = -30 cuts alike;
# margins (largest zero, smallest non-zero relative singular value): iso 6e-16 / 4.3e-3,
# j=1 and j=5 4.4e-16 / 8.8e-4, j=3 and j=7 4.4e-16 / 4.3e-5, 12-fold j=1 4.4e-16 / 1.9e-6.
COUNTS = [
    (fx.isotropic(2, 10.0), 6, 8, [(3, 4), (3, 4)]),
    (fx.anisotropic(2, 1, 10.0), 6, 6, [(3,), (3,)]),
    (fx.anisotropic(2, 3, 10.0), 6, 6, [(3,), (3,)]),
    (fx.anisotropic(2, 5, 10.0), 6, 6, [(3,), (3,)]),
    (fx.anisotropic(2, 7, 10.0), 6, 6, [(3,), (3,)]),
    (fx.anisotropic(3, 1, 10.0), 6, 6, [(3,), (3,)]),
]


@pytest.mark.parametrize(
    ("fp", "null_dim", "zero_modes", "blocks"), COUNTS, ids=[c[0].label for c in COUNTS]
)
def test_fourfold_neutral_counts(fp, null_dim, zero_modes, blocks):
    nm = _stable_counts(_weak_cut(fp))
    assert (nm.null_dim, nm.zero_modes) == (null_dim, zero_modes)
    assert [b.kernel_dims for b in nm.per_subnetwork] == blocks
    # Totals are the sums over the two independent sub-networks, and
    # dim ker J = dim ker A0 (C is invertible on the 4N-fold stars).
    assert sum(b.null_dim for b in nm.per_subnetwork) == nm.null_dim == nm.ker_A0
    assert sum(b.zero_modes for b in nm.per_subnetwork) == nm.zero_modes
    # Force balance on each sub-network alone gives two left null vectors each.
    assert all(b.null_dim >= 2 for b in nm.per_subnetwork)


def test_eightfold_isotropic_point_has_a_jordan_block():
    nm = _stable_counts(_weak_cut(fx.isotropic(2, 10.0)), sweep=True)
    assert nm.zero_modes > nm.null_dim
    assert nm.kernel_dims == (6, 8) and not nm.diagonalisable


def test_eightfold_j1_is_diagonalisable_on_its_null_space():
    # p = 10, the tol = 1e-6 window (m = -37..3) with one more strong level.
    fp = fx.anisotropic(2, 1, 10.0, tol=1e-6)
    assert (fp.m[0], fp.m[-1]) == (-37, 3)
    nm = _stable_counts(fp.with_window(-37, 4), sweep=True)
    assert nm.diagonalisable and nm.zero_modes == nm.ker_A0 == 6


def test_truncated_strong_end_makes_the_rank_decision_delicate():
    # On the tol = 1e-6 window itself (m_hi = 3) the dropped level m = 4 holds
    # P ~ 1e-11; two singular values of J sit at 9.1e-12 * ||J||, inside
    # [1e-12, 1e-8]. The margin reports it, and the counts change across that range.
    fp = fx.anisotropic(2, 1, 10.0, tol=1e-6)
    nm = fx.neutral_manifold(fp)
    assert 1e-12 < nm.margin[0] < 1e-10
    assert nm.null_dim == 6
    assert fx.neutral_manifold(fp, rtol=1e-12).null_dim == 4


def test_bad_input_is_refused():
    fp = fx.sixfold(2.0)
    for rtol in (0.0, 1.0, -1e-3):
        with pytest.raises(ValueError, match=r"rtol must lie in \(0, 1\)"):
            fx.neutral_manifold(fp, rtol=rtol)
    with pytest.raises(ValueError, match="rtol must be finite"):
        fx.neutral_manifold(fp, rtol=math.nan)
    with pytest.raises(TypeError, match="rtol must be a real number"):
        fx.neutral_manifold(fp, rtol="1e-10")
    with pytest.raises(ValueError, match="not admissible"):
        fx.neutral_manifold(fx.anisotropic(2, 2, 10.0))
