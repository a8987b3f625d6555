"""The far field of the slow modes alone (response.kernels.farfield)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import fixedpoints as fx
from response import Kernel, far_field, kernel, slow_modes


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


def test_far_field_transmits_the_kernels_force_and_approaches_it_with_depth(j1):
    """The slow modes' amplitudes (a half-space problem at small k) and the slab's
    sigma_hat_zz(0) (the kernel's normalisation) are two routes to the transmitted force;
    they agree to 1.5e-11 (measured). The far field differs from the kernel by
    max |difference| / peak = 7.3e-2 at z = 100 and 5.3e-2 at z = 400 (measured), falling
    with the O(z^-1/2) corrections it leaves out (docs/numerics.rst, "The far field")."""
    fp, S = j1
    errors = []
    for z in (100.0, 400.0):
        K = kernel(fp, z, z=[z])
        F = far_field(fp, K.z, x=K.x, modes=S)
        assert F.transmitted == pytest.approx(K.transmitted, rel=1e-9)
        errors.append(float(np.max(np.abs(F.sigma_zz - K.sigma_zz)) / np.max(K.sigma_zz)))
    assert errors[1] < 0.8 * errors[0]
    assert errors[0] < 0.1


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
