"""Property-based tests of the public API (hypothesis).

Random valid parameters give finite kernels that satisfy force balance (the
vertical force ``integral sigma_zz dx`` is the same at every depth, and is 1
after normalisation) and, for a mirror-symmetric fixed point under a needle,
mirror symmetry (``sigma_zz`` even and ``sigma_xz`` odd in ``x``). Random
invalid parameters give ``ValueError`` or ``TypeError``, never another error.
Kept small (depths of a few ``lambda``, two depths, ``tol = 1e-3``) so that
the whole file runs in well under a minute.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import fixedpoints as fx
from response import GridWarning, KernelWarning, PerDepthGrid, UniformGrid, kernel, make_load

FAST = settings(
    max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True
)
SLOW = settings(max_examples=3, deadline=None, derandomize=True)


def _mirror(a: np.ndarray) -> np.ndarray:
    """``a(-x)`` on the grid ``x_i = (i - n/2) dx``, index ``i >= 1`` (``x_0 = -L/2`` has no
    partner inside the period)."""
    return a[..., :0:-1]


def _check_kernel(K, symmetric: bool) -> None:
    for name in ("sigma_zz", "sigma_xz", "sigma_xx"):
        assert np.all(np.isfinite(getattr(K, name))), name
    dx = K.x[1] - K.x[0]
    # Force balance: the transmitted force is the same at every depth (rounding), and the
    # normalised kernel integrates to 1 (the k = 0 amplitude is the integral on the grid).
    assert K.errors.force_balance < 1e-10
    np.testing.assert_allclose(K.sigma_zz.sum(axis=1) * dx, 1.0, rtol=0, atol=1e-10)
    if symmetric:
        peak = np.abs(K.sigma_zz).max()
        # A band's profile is periodic with its own period, so a depth's profile is mirror
        # symmetric to rounding inside the smallest period of its bands; beyond it, the edge
        # of a short band has no partner on the common grid (measured: 8e-5 of the peak at
        # tol = 1e-3; inside it 3e-16 for the 6-fold, 5e-11 for the non-normal 8-fold ladder).
        for i, bands in enumerate(K.settings.bands):
            inside = np.abs(K.x[1:]) < min(period for period, _ in bands) / 2
            for sign, name in ((1, "sigma_zz"), (-1, "sigma_xz")):
                row = getattr(K, name)[i]
                gap = np.abs(row[1:] - sign * _mirror(row))[inside]
                assert gap.max() <= 1e-9 * peak, (name, K.z[i])
        # No horizontal force is injected, so none is transmitted.
        assert np.abs(K.sigma_xz.sum(axis=1) * dx).max() <= 1e-10 * peak * K.period


@FAST
@given(
    a=st.floats(1.2, 5.0),
    depth=st.floats(1.0, 8.0),
    frac=st.floats(0.1, 0.9),
    w0=st.floats(0.5, 2.0),
    theta0=st.sampled_from([0.0, 0.0, 0.2, -0.4]),
    uniform=st.booleans(),
)
def test_sixfold_kernels_balance_forces_and_mirror(a, depth, frac, w0, theta0, uniform):
    fp = fx.sixfold(a, theta0)
    grid = UniformGrid() if uniform else None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", GridWarning)  # a uniform grid's images, warned
        K = kernel(fp, depth, z=[frac * depth, depth], w0=w0, tol=1e-3, grid=grid)
    _check_kernel(K, symmetric=theta0 == 0.0)
    assert 0 < K.transmitted <= 1


@SLOW
@given(
    family=st.sampled_from(["isotropic", "j=1", "j=3"]),
    p=st.floats(5.0, 30.0),
    depth=st.floats(1.0, 3.0),
)
def test_eightfold_kernels_balance_forces_and_mirror(family, p, depth):
    if family == "isotropic":
        fp = fx.isotropic(2, p, tol=1e-3)
    else:
        fp = fx.anisotropic(2, int(family[2]), p, tol=1e-3)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", KernelWarning)  # the window check at tol, warned
        K = kernel(fp, depth, z=[depth / 2, depth], tol=1e-3, window="given")
    _check_kernel(K, symmetric=True)
    assert K.errors.window is not None


_NOT_A_NUMBER = st.one_of(
    st.text(max_size=3), st.booleans(), st.none(), st.lists(st.floats(), max_size=2)
)
_NOT_FINITE = st.sampled_from([math.nan, math.inf, -math.inf])


@FAST
@given(
    name=st.sampled_from(["depth", "tol", "w0", "rtol", "angle"]),
    value=st.one_of(_NOT_A_NUMBER, _NOT_FINITE, st.floats(-1e3, 0.0), st.floats(1.0, 1e3)),
)
def test_invalid_kernel_numbers_raise_value_or_type_error(name, value):
    kwargs = {"depth": 10.0, "z": [5.0, 10.0]}
    if name == "angle":
        kwargs["load"] = "tilted"
    if isinstance(value, float) and math.isfinite(value):
        if name == "angle":
            value = 0.6 + abs(value)  # beyond the needle chains' theta_1 = 0.524
        elif name == "w0":
            value = -1.0 - abs(value)  # any w0 >= 0 is valid
        elif name == "depth" and value > 0:
            kwargs["z"] = [2 * value]  # beyond the slab
    kwargs[name] = value
    with pytest.raises((ValueError, TypeError), match=name):
        kernel(fx.sixfold(2.0), **kwargs)


@FAST
@given(
    constructor=st.sampled_from(["sixfold", "isotropic", "anisotropic"]),
    value=st.one_of(_NOT_A_NUMBER, _NOT_FINITE, st.floats(-1e6, 1.0)),
)
def test_invalid_fixed_point_parameters_raise_value_or_type_error(constructor, value):
    with pytest.raises((ValueError, TypeError)):
        if constructor == "sixfold":
            fx.sixfold(value if not isinstance(value, float) or value <= 0 else 1e7 / value)
        elif constructor == "isotropic":
            fx.isotropic(2, value)
        else:
            fx.anisotropic(2, 1, value)


@FAST
@given(
    field=st.sampled_from(["period", "dx", "image_tol", "max_doublings", "factor"]),
    value=st.one_of(_NOT_A_NUMBER, _NOT_FINITE, st.floats(-1e3, 0.0), st.integers(-10, -1)),
)
def test_invalid_grid_fields_raise_value_or_type_error(field, value):
    if field != "max_doublings" and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    if value is None and field in ("period", "dx", "max_doublings"):
        value = "none"  # None is their default
    with pytest.raises((ValueError, TypeError), match=field):
        UniformGrid(**{field: value})
    if field in ("period", "dx"):
        with pytest.raises((ValueError, TypeError), match=field):
            PerDepthGrid(1e-4, **{field: value})


@FAST
@given(
    level=st.one_of(st.integers(-1000, -25), st.integers(4, 1000), st.floats(), _NOT_A_NUMBER),
)
def test_invalid_load_levels_raise_value_or_type_error(level):
    T = fx.transport(fx.anisotropic(2, 1, 10.0, tol=1e-4))  # window m = -24..3
    if level is None:
        level = "none"  # None is the default level
    with pytest.raises((ValueError, TypeError), match="level"):
        make_load(T, "needle", level=level)
