"""The far field of the slow modes alone (response.kernels.farfield)."""

from __future__ import annotations

import dataclasses
import json
import math
import warnings
from pathlib import Path

import numpy as np
import pytest

import fixedpoints as fx
from response import Kernel, KernelWarning, NoTransmissionError, far_field, slow_modes
from response.kernels.farfield import BLOCK_POINTS
from response.kernels.farshare import slow_share
from response.report.catalogue import FamilySpec

REFERENCE = Path(__file__).parent / "data" / "farfield_reference.json"


@pytest.fixture(scope="module")
def sixfold():
    fp = fx.sixfold(2.0)
    return fp, slow_modes(fp)


@pytest.fixture(scope="module")
def j1():
    fp = fx.anisotropic(2, 1, 10.0)
    return fp, slow_modes(fp)


def test_sixfold_far_field_is_the_closed_form(sixfold):
    """6-fold a = 2: two Gaussians drifting along x = +-z / sqrt(3), transmitting
    1 - a^-2 = 3/4 of the injected force (the closed form, docs/physics.rst)."""
    fp, S = sixfold
    F = far_field(fp, [50.0, 200.0], modes=S)
    assert isinstance(F, Kernel) and F.settings.far_field and F.spectrum is None
    assert F.sigma_zz.shape == (2, F.x.size) and F.k.size == 0
    assert F.transmitted == pytest.approx(0.75, abs=1e-9)
    for row, z in zip(F.sigma_zz, F.z, strict=True):
        right = F.x > 0
        peak = F.x[right][np.argmax(row[right])]
        assert abs(peak / z - 1 / math.sqrt(3)) <= 2 * F.settings.dx / z
    # force conservation on the grid: 8 widths either side leave < 1e-12 of the force out
    assert F.errors.force_balance < 1e-9
    np.testing.assert_allclose(np.trapezoid(F.sigma_zz, F.x, axis=1), 1.0, atol=1e-9)
    assert math.isnan(F.errors.residual_bc) and F.errors.window is None
    assert F.errors.largest() == F.errors.force_balance
    assert "far field of the slow modes" in repr(F) and "largest error" not in repr(F)
    with pytest.raises(ValueError, match="no spectrum"):
        F.depth_spectrum(0)


def test_far_field_stresses_balance_forces(j1):
    """d_z sigma_zz + d_x sigma_xz = 0 and d_z sigma_xz + d_x sigma_xx = 0, by centred
    differences in z: the residual is the differences' own error, falling as h^2
    (measured at z = 200: 4.3e-4 and 5.0e-4 of the gradient at h = 1, 1.06e-4 and
    1.24e-4 at h = 0.5, ratios 4.04), where a wrong sigma_xz or sigma_xx would leave
    a residual of the size of the gradient."""
    fp, S = j1
    z = 200.0
    x = np.linspace(-400, 400, 16001)
    residuals = []
    for h in (1.0, 0.5):
        F = far_field(fp, [z - h, z, z + h], x=x, modes=S)
        for a, b in ((F.sigma_zz, F.sigma_xz), (F.sigma_xz, F.sigma_xx)):
            dz = (a[2] - a[0]) / (2 * h)
            dx = np.gradient(b[1], x)
            residuals.append(np.max(np.abs(dz + dx)) / np.max(np.abs(dz)))
    assert max(residuals) < 1e-3
    for coarse, fine in zip(residuals[:2], residuals[2:], strict=True):
        assert 3.6 < coarse / fine < 4.4


#: The members of tests/data/farfield_reference.json (examples/farfield_reference.py).
REFERENCE_MEMBERS = {
    "8-fold j=1": lambda: fx.anisotropic(2, 1, 10.0),
    "12-fold j=1 cutoff xi^-20": lambda: fx.anisotropic(3, 1, 10.0),
}

#: (transmitted: largest relative difference far field / slab at each depth,
#:  error at z = 100, error at z = 500) as measured, max |far - kernel| / peak.
#: 8-fold j = 1: every slow mode top-controlled, the slab transmits what the half space
#: does (1.5e-11). 12-fold j = 1 at the cutoff xi^-20: the slab's excess over the half
#: space decays with depth (2.9e-3 at d = 100, 8.9e-6 at 500).
MEASURED = {
    "8-fold j=1": ((2e-11, 2e-11), 0.0727, 0.0516),
    "12-fold j=1 cutoff xi^-20": ((3e-3, 1e-5), 0.357, 0.0395),
}


@pytest.mark.parametrize("name", sorted(REFERENCE_MEMBERS))
def test_far_field_approaches_the_kernel_as_depth_grows(name):
    """The far field against full kernels of slabs of depth z at z (stored: their cost is
    minutes), with one slow-mode call. The transmitted force is reached by two routes,
    the slow modes' half-space amplitudes and the slab's sigma_hat_zz(0); the profiles'
    difference, max |far - kernel| / peak, falls from z = 100 to 500 (8-fold j = 1:
    7.3e-2 -> 5.2e-2, the O(z^-1/2) corrections the far field leaves out; 12-fold j = 1
    at the cutoff xi^-20: 0.357 -> 3.95e-2, its fast modes and wide, overlapping modes
    still felt at 100)."""
    record = json.loads(REFERENCE.read_text())[name]
    fp = REFERENCE_MEMBERS[name]()
    level = record["cutoff_level"]
    cutoff = None if level is None else fp.star.xi**level
    S = slow_modes(fp, cutoff=cutoff)
    (t100, t500), e100, e500 = MEASURED[name]
    errors = []
    for row, t_rtol in zip(record["kernels"], (t100, t500), strict=True):
        x, ref = np.array(row["x"]), np.array(row["sigma_zz"])
        F = far_field(fp, [row["z"]], x=x, modes=S, cutoff=cutoff)
        assert F.settings.cutoff == S.cutoff and F.settings.window == tuple(row["window"])
        assert F.transmitted == pytest.approx(row["transmitted"], rel=1.1 * t_rtol)
        errors.append(float(np.max(np.abs(F.sigma_zz[0] - ref)) / np.max(ref)))
    # The measured errors with a margin of 10 % (the differences of float formatting
    # and BLAS are 1e-5 of them): the decrease is what is tested.
    assert errors[0] <= 1.1 * e100 and errors[1] <= 1.1 * e500
    assert errors[1] <= 0.75 * errors[0]


def test_far_field_warns_where_it_is_no_slabs_kernel(j1):
    """8-fold j = 3 has bottom-controlled slow modes: the half space transmits 0.651 of the
    injected force, slabs of depth 100 and 300 0.757 (examples/farfield_accuracy.py)."""
    fp = fx.anisotropic(2, 3, 10.0)
    with pytest.warns(KernelWarning, match="bottom-controlled slow modes"):
        F = far_field(fp, [100.0])
    assert F.transmitted == pytest.approx(0.651, abs=1e-3)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        far_field(j1[0], [100.0], modes=j1[1])


def test_far_field_refuses_bad_input(j1):
    fp, S = j1
    with pytest.raises(ValueError, match="z must be > 0"):
        far_field(fp, [0.0, 10.0], modes=S)
    with pytest.raises(ValueError, match="modes must be those of"):
        far_field(fx.anisotropic(2, 3, 10.0), 10.0, modes=S)
    with pytest.raises(ValueError, match="modes were computed with cutoff"):
        far_field(fp, 10.0, modes=S, cutoff=0.01)
    with pytest.raises(ValueError, match="x must be increasing"):
        far_field(fp, 10.0, modes=S, x=[1.0, 0.0])
    with pytest.raises(TypeError, match="z must"):
        far_field(fp, "deep", modes=S)


def test_far_field_blocks_of_depths_change_nothing(j1):
    """The profiles are evaluated on blocks of about BLOCK_POINTS points (for the CPU
    caches): 30 depths on 4001 points are 4 blocks of 8 depths, and every row is the
    same, to the last bit, as the depth computed alone."""
    fp, S = j1
    x = np.linspace(-300.0, 300.0, 4001)
    z = np.geomspace(50.0, 500.0, 30)
    assert 1 < BLOCK_POINTS // x.size < z.size
    F = far_field(fp, z, x=x, modes=S)
    for i in (0, 7, 8, 29):  # either side of the first block's end, and the last
        alone = far_field(fp, [z[i]], x=x, modes=S)
        for name in ("sigma_zz", "sigma_xz", "sigma_xx"):
            np.testing.assert_array_equal(getattr(F, name)[i], getattr(alone, name)[0])


def test_slow_share_is_the_amplitudes_sum_where_it_is_conserved(j1):
    """8-fold j = 1 (hyperbolic): the top slow modes' share of the injected force solved afresh
    by an ordered Schur basis is the eigenvector amplitudes' sum at their own k (measured to
    6e-15), and the same at k / 10 (1.4e-11: the share is conserved), with a decaying subspace
    conditioned as 1.47."""
    _, S = j1
    k1 = min(m.sigma_k for m in S.top)
    total = S.transmitted.real / S.injected_force
    a, b = slow_share(S, k1), slow_share(S, k1 / 10)
    assert a.alpha == pytest.approx(total, rel=1e-12)
    assert b.alpha == pytest.approx(total, rel=1e-9)
    assert a.condition < 2 and a.k == k1


def test_isotropic_far_field_is_refused_where_no_force_reaches_it():
    """8-fold isotropic p = 10 (Jordan pairs of elliptic top modes, on the small windows of
    tol = 1e-3): their share of the injected force, solved by the Schur route, is 1.0940 k,
    1.0947 k and 1.0948 k at k = 1e-3, 1e-4, 1e-5 (as measured): it vanishes with k, and the
    amplitudes' sum, 3.17e-4 at their k = 2.89e-4, was what the far field divided by (it
    returned a kernel with transmitted 3.17e-4). No force reaches the far field: refused."""
    fp = fx.isotropic(2, 10.0, tol=1e-3)
    S = slow_modes(fp, window="given", extend=2)
    for k in (1e-3, 1e-4, 1e-5):
        assert slow_share(S, k).alpha / k == pytest.approx(1.0948, rel=1e-3)
    with pytest.raises(NoTransmissionError, match=r"not conserved as k -> 0: 0.0003168 at k"):
        far_field(fp, [1e3, 1e4], modes=S)


def test_far_field_is_refused_at_depths_its_share_does_not_reach():
    """16-fold j = 1, K = 0.5 at the cutoff 1e-4 (hyperbolic and elliptic top modes): the
    share is conserved as k -> 0 (0.9252 at the amplitudes' k = 2.0e-6, 0.9230 at 1e-6) but
    is 1.461 at k = 4.6e-3, one over the narrowest width at z = 1e4 (examples/farfield_share.py
    has 1.45 to 1.59 at k = 1e-5 .. 1e-2): no far field there; z = 1e3 (k = 0.046) is beyond
    the modes' ladder (k <= 0.01), refused unsolved; at z = 1e7 (0.885 at k = 4.6e-6, 4.3 %
    off, within SHARE_RTOL) there is one, per unit of the k -> 0 share."""
    fp = FamilySpec(16, j=1, K=0.5, key="x").build(1e-4)
    S = slow_modes(fp, cutoff=1e-4)
    with pytest.raises(ValueError, match=r"does not hold at z = 10000: .* k = 0.0046 .* is 1.461"):
        far_field(fp, [1e4, 1e5], modes=S, cutoff=1e-4)
    with pytest.raises(ValueError, match=r"z = 1000: its wavenumber k = 0.046 .* beyond"):
        far_field(fp, [1e3, 1e5], modes=S, cutoff=1e-4)
    F = far_field(fp, [1e7, 1e8], modes=S, cutoff=1e-4)
    assert F.transmitted == pytest.approx(S.transmitted.real / S.injected_force, rel=1e-12)


def test_far_field_refuses_top_modes_no_ladder_point_resolves(j1):
    """A top mode the ladder does not resolve and perturbation theory does not replace has no
    reliable kind or D (SlowMode.resolved): its far field is refused, as the 28-fold isotropic
    state's at the cutoff 1e-6 (20 such modes, a far field transmitting 1.78 of the force)
    and every 40-fold member with elliptic top modes (benchmarks/far_field.py --cutoff).
    Here 8-fold j = 1 with one of its top modes marked so."""
    fp, S = j1
    top = S.top[0]
    blind = dataclasses.replace(top, resolved=False, D_pt=math.nan)
    modes = tuple(blind if m is top else m for m in S.modes)
    with pytest.raises(ValueError, match=rf"c = {top.c:.4g} are resolved on no ladder point"):
        far_field(fp, [1e3], modes=dataclasses.replace(S, modes=modes))
    perturbative = dataclasses.replace(top, resolved=False)  # D_pt finite: taken from it
    assert np.isfinite(top.D_pt)
    modes = tuple(perturbative if m is top else m for m in S.modes)
    far_field(fp, [1e3], modes=dataclasses.replace(S, modes=modes))
