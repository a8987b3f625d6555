"""The 6-fold benchmark (docs/numerics.rst) measured on kernels and compared with the spectrum.

The slow-mode values themselves, ``c = +-1/sqrt3`` and
``D(a) = 4 a^2 / (sqrt3 (a^4 - 1))`` for ``a`` in {1.2, 1.5, 2, 3, 5} to 1e-7
relative, are pinned in ``tests/test_spectrum.py::test_sixfold_hyperbolic_pair``
and not repeated here. This file checks that the kernels *behave* as those
values say: peak count and crossover, drift ``x = +-(c z - x0)`` and variance
growth ``width^2 = 2 D z + w^2``, with ``c`` and ``D`` taken from
:func:`response.modes.slow.slow_modes`.

Measured (needle, ``a = 2``, depth 200, Gaussian widths, fit over z in [20, 200]):

=====  =================  =========  ==========  ==========  =====  =====
w0     crossover z_c      z_c / 6D   c_fit/c-1   slope/2D-1  x0     w^2
=====  =================  =========  ==========  ==========  =====  =====
1.0    6.62 (6.5 .. 7.0)  1.79       -5.3e-4     +3.4e-4     1.51   -2.38
0.5    5.53 (5.5 .. 6.0)  1.50       -4.4e-4     +4.5e-4     1.52   -3.16
=====  =================  =========  ==========  ==========  =====  =====

(``c`` and ``D`` from the spectrum; ``6D = 2D/c^2 = 3.69``.)
The crossover lies beyond ``6D`` because the peaks lag the
characteristics by ``x0 ~ 1.5`` (boundary layer): two Gaussians at
``+-(c z - x0)`` are bimodal only once ``c z - x0`` exceeds the width.
Tolerances (3e-3 on ``c`` and on the slope) are about 6x the measured
deviations and inside the issue's requirements (1 % and 3 %).
"""

from __future__ import annotations

import numpy as np
import pytest

import fixedpoints as fx
from response import kernel
from response.kernels.grids import UniformGrid
from response.modes import slow_modes
from response.modes.closedforms import sixfold_speed
from response.peaks import track_peaks

#: Depths of the a = 2 kernels: fine through the crossover, then every 5 to 200.
Z_SHALLOW = np.arange(1.0, 20.0, 0.5)
Z_DEEP = np.arange(20.0, 201.0, 5.0)
#: A decade of depth well past the crossover (z_c <= 7).
FIT_RANGE = (20.0, 200.0)
#: Allowed relative deviation of c and of the variance slope (measured <= 5.3e-4).
TOL_C = 3e-3
TOL_SLOPE = 3e-3


@pytest.fixture(scope="module", params=[1.0, 0.5], ids=lambda w: f"w0={w}")
def sixfold_a2(request):
    """Kernel, peak tracks (Gaussian widths) and slow modes of the 6-fold a = 2 point."""
    fp = fx.sixfold(2.0)
    z = np.concatenate([Z_SHALLOW, Z_DEEP])
    K = kernel(fp, 200.0, z=z, w0=request.param)
    tracks = track_peaks(K.x, K.z, K.sigma_zz, symmetric=True, width_method="gaussian")
    return K, tracks, slow_modes(fp)


def test_one_central_peak_then_two(sixfold_a2):
    K, P, S = sixfold_a2
    (i2,) = np.nonzero(K.z == 2.0)[0]
    assert P.n_peaks[i2] == 1
    assert abs(P.positions("central")[i2]) < 1e-6
    assert np.all(P.n_peaks[K.z >= 20.0] == 2)
    D = S.top[0].D
    c = max(S.directions)
    # expected around 2D/c^2 = 6D; measured 1.79 x (w0 = 1) and 1.50 x (w0 = 0.5)
    assert 2 * D / c**2 < P.crossover_depth < 2 * (2 * D / c**2)
    lo, hi = P.crossover_bracket
    assert lo <= P.crossover_depth <= hi


def test_drift_and_diffusion_match_the_spectrum(sixfold_a2):
    K, P, S = sixfold_a2
    assert S.classification == "hyperbolic"
    assert P.labels.count("right") == 1 and P.labels.count("left") == 1
    x0 = []
    for label in ("right", "left"):
        mode = min(S.top, key=lambda m: m.c) if label == "left" else max(S.top, key=lambda m: m.c)
        drift = P.fit_drift(label, z_min=FIT_RANGE[0], z_max=FIT_RANGE[1])
        variance = P.fit_variance(label, z_min=FIT_RANGE[0], z_max=FIT_RANGE[1])
        assert drift.n_points == Z_DEEP.size
        assert abs(drift.slope / mode.c - 1) < TOL_C
        assert abs(abs(drift.slope) / sixfold_speed() - 1) < TOL_C
        assert abs(variance.slope / (2 * mode.D) - 1) < TOL_SLOPE
        x0.append(-np.sign(drift.slope) * drift.intercept)
    # the mirror image: the same lag x0 (about 1.5) on both sides
    assert x0[0] == pytest.approx(x0[1], rel=1e-9)
    assert 0 < x0[0] < 3


# The a = 1 point has all four reduced eigenvalues zero at k = 0; its smallest
# wavenumbers take the Schur path, whose modal basis is ill-conditioned (cond
# up to 5e7) while the slab residuals stay below 1e-11 (asserted below).
@pytest.mark.filterwarnings("ignore::response.bvp.slab.SlabWarning")
def test_isotropic_point_is_elliptic_with_one_peak():
    """a = 1: one peak whose half width at half maximum grows linearly with depth.

    HWHM is used because the profile has negative side lobes (about -0.2 of the
    peak), which a Gaussian fit without baseline does not describe. The slab is
    deep (d = 2000) against the fitted depths (z <= d/10) because the kernel of a
    finite elliptic slab also carries a broad hump at ``|x| ~ 0.8 d`` (it holds
    the net transmitted force, ~1.3/d of the injected) of relative height
    ``~ 0.8 (z/d)^2``: 7.8e-3 at z = d/10, measured. Measured width exponent over
    z in [20, 200]: 0.9989 +- 0.0021 (d = 1000 gives 1.016; z in [2, 200]: 0.917,
    where footprint and boundary layer still matter).
    """
    assert slow_modes(fx.sixfold(1.0)).classification == "elliptic"
    depth = 2000.0
    K = kernel(
        fx.sixfold(1.0),
        depth,
        z=np.geomspace(2.0, 200.0, 21),
        grid=UniformGrid(period=32768.0, dx=1.0),
        rtol=1e-8,
    )
    assert K.errors.residual_bc < 1e-10 and K.errors.residual_ode < 1e-10
    near = np.abs(K.x) < depth / 4
    P = track_peaks(K.x[near], K.z, K.sigma_zz[:, near], width_method="hwhm", symmetric=True)
    assert np.all(P.n_peaks == 1)
    assert P.labels == ("central",)
    fit = P.fit_widths("central", z_min=20.0)
    assert fit.n_points == 11
    assert abs(fit.exponent - 1) < 0.01  # requirement 0.05; measured 1.1e-3
    # all other maxima on the full grid are the weak bottom-scale hump
    full = track_peaks(K.x, K.z, K.sigma_zz, width_method="hwhm")
    for row in full.peaks:
        top = max(p.height for p in row)
        others = [p for p in row if abs(p.position) > 1e-6]
        assert all(abs(p.position) > depth / 2 and p.height < 1e-2 * top for p in others)


@pytest.mark.parametrize("a", [0.5, 0.9])
def test_below_one_is_bottom_controlled_not_a_crash(a):
    """a < 1: the spectrum says bottom-controlled, the kernel refuses cleanly.

    Fed from the top, only fast modes decaying with depth remain, so the
    transmitted force falls off exponentially with the slab depth (measured:
    a = 0.5: 1.5e-3 at d = 5, 3.2e-6 at d = 10; a = 0.9: 0.131, 0.044, 7.6e-3
    at d = 5, 10, 20) until no normalised kernel exists (ValueError, not a
    numerical failure).
    """
    fp = fx.sixfold(a)
    S = slow_modes(fp)
    assert S.classification == "bottom-controlled"
    assert all(m.side == "bottom" for m in S.modes) and len(S.modes) == 2
    # The transmitted fraction is the slab's (k = 0); one depth z = d serves (the 100
    # default depths give it to 5e-13 relative, at 40 times the cost).
    shallow, deeper = (kernel(fp, d, z=[d]).transmitted for d in (5.0, 10.0))
    assert 0 < deeper < 0.5 * shallow < 0.1
    with pytest.raises(ValueError, match="transmits no vertical force"):
        kernel(fp, 200.0)
