"""The slow-mode analysis of a mirror-image sub-network reuses its partner's.

The 4N-fold parity sub-networks are mirror images, ``M_b = Pi conj(M_a) Pi^T``
(:class:`fixedpoints.linear.MirrorInfo`): :func:`fixedpoints.neutral.zero_modes`
takes the partner's rank decisions and :meth:`response.modes.branches.Branches.mirrored`
its conjugate branches. Checked here against deciding and tracking the mirror
sub-network on its own (the second route).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

import fixedpoints as fx
from fixedpoints.linear import transport
from fixedpoints.neutral import zero_modes
from response.modes.branches import choose_solver, track_branches

KS = np.geomspace(1e-2, 1e-6, 14)


@pytest.fixture(scope="module")
def j1() -> fx.FixedPoint:
    """The 8-fold ``j = 1`` member at ``p = 10`` (two parity sub-networks, mirror images),
    cut at ``m_lo = -30`` (the counts do not depend on the weak end, tests/test_neutral.py)."""
    return fx.anisotropic(2, 1, 10.0).with_window(-30, 4)


def test_zero_modes_of_the_mirror_image_are_its_partners(j1):
    T = transport(j1)
    assert T.mirror.source == (0, 0)  # sub-network 1 is the image of 0: the reuse is used
    reused, own = zero_modes(T), zero_modes(T, mirror=False)
    assert reused.kernel_dims == own.kernel_dims == ((3,), (3,))
    # Singular values of a permuted matrix: the same to rounding (measured 3.9e-16).
    np.testing.assert_allclose(reused.norms, own.norms, rtol=1e-13)
    assert reused.norms[0] == reused.norms[1]


def test_zero_modes_mirror_must_be_a_bool(j1):
    with pytest.raises(TypeError, match="mirror"):
        zero_modes(transport(j1), mirror=1)


def _tracked(T, b, alg):
    sub = T.subnetworks[b]
    w_A0 = np.linalg.eigvals(T.matrix(0.0)[np.ix_(sub, sub)])
    return track_branches(T, sub, KS, alg, choose_solver(T, sub, "auto"), w_A0)


@pytest.mark.parametrize(
    ("fp", "rtol"),
    [
        # Measured: 1.4e-8 at k = 1e-6, 1.8e-13 at k = 1e-2 (8-fold j = 1 on m = -30..4).
        (fx.anisotropic(2, 1, 10.0).with_window(-30, 4), 1e-7),
        # 16-fold j = 1 on m = -12..4: 4.0e-9 at k = 1e-6, 3.1e-13 at k = 1e-2.
        (fx.anisotropic(4, 1, 10.0).with_window(-12, 4), 2e-8),
    ],
    ids=["8-fold j=1", "16-fold j=1"],
)
def test_mirrored_branches_are_those_tracked_on_the_image(fp, rtol):
    """The conjugate branches of sub-network 0 are those tracked on sub-network 1.

    They agree to the rounding of the slow eigenvalues, which grows as ``k``
    falls (``|lambda| ~ k`` against an absolute error ``~ eps ||M||``): the
    bound is about 5 times the largest gap measured, at ``k_min``.
    """
    T = transport(fp)
    assert T.mirror.source == (0, 0)
    alg = zero_modes(T).kernel_dims[0][-1]
    mirrored = _tracked(T, 0, alg).mirrored(T.mirror.perm[1])
    own = _tracked(T, 1, alg)
    assert mirrored.solver == own.solver == "sparse"
    # The branches are the same set; their order follows each sub-network's own ladder.
    _, col = linear_sum_assignment(
        np.abs(mirrored.lam[:, :, None] - own.lam[:, None, :]).sum(axis=0)
    )
    gap = np.abs(mirrored.lam - own.lam[:, col]) / np.abs(own.lam[:, col])
    assert gap.max() <= rtol
    assert gap[0].max() <= 1e-11  # k = 1e-2: well resolved
    np.testing.assert_allclose(mirrored.fast_min, own.fast_min, rtol=1e-9)
    assert mirrored.n_fast_decaying == own.n_fast_decaying
    # Eigenvectors: conjugated and permuted, each an eigenvector of the image's M(k).
    w, V, slow = mirrored.decompositions[0]
    M = T.matrix(KS[0])[np.ix_(T.subnetworks[1], T.subnetworks[1])]
    res = np.linalg.norm(M @ V[:, slow] - V[:, slow] * w[slow], axis=0)
    assert res.max() <= 1e-9 * np.abs(M).sum(axis=0).max()
