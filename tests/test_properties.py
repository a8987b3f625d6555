"""Property-based tests of the public API (hypothesis).

Random valid parameters give finite kernels that satisfy force balance (the
vertical force ``integral sigma_zz dx`` is the same at every depth, and is 1
after normalisation) and, for a mirror-symmetric fixed point under a needle,
mirror symmetry (``sigma_zz`` even and ``sigma_xz`` odd in ``x``). Random
invalid parameters give ``ValueError`` or ``TypeError``, never another error;
random requests too large to finish (depths too shallow or too many, models
too large) are refused at once, naming the size and the limit.
Kept small (depths of a few ``lambda``, two depths, ``tol = 1e-3``) so that
the whole file runs in well under a minute.
"""

from __future__ import annotations

import functools
import math
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import fixedpoints as fx
from response import (
    GridWarning,
    KernelWarning,
    PerDepthGrid,
    UniformGrid,
    kernel,
    make_load,
    slow_modes,
    sweep,
)
from response.bvp.loads import MAX_LOAD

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


@functools.cache
def _k6():
    return kernel(fx.sixfold(2.0), 10.0, z=[5.0, 10.0])


_FP6 = fx.sixfold(2.0)
_Z = st.floats(0.5, 10.0)
#: ``(what the message names, the call)``: one invalid request of each kind.
_INVALID = st.one_of(
    # type: a bool among the depths or the load entries is no number
    st.lists(st.one_of(_Z, st.booleans()), min_size=1, max_size=4)
    .filter(lambda v: any(isinstance(x, bool) for x in v))
    .map(lambda v: ("z", lambda: kernel(_FP6, 10.0, z=v))),
    st.tuples(st.booleans(), _Z).map(lambda v: ("load", lambda: kernel(_FP6, 10.0, load=v))),
    # range: a load whose squared amplitudes overflow
    st.floats(2 * MAX_LOAD, 1e308).map(
        lambda g: ("MAX_LOAD", lambda: kernel(_FP6, 10.0, load=[g, 1.0]))
    ),
    # consistency: an option the chosen load does not use
    st.tuples(
        st.sampled_from(["needle", "needle-f0", "proportional", (1.0, 1.0)]),
        st.floats(1e-6, 0.5) | st.floats(-0.5, -1e-6),
    ).map(lambda v: ("angle", lambda: kernel(_FP6, 10.0, load=v[0], angle=v[1]))),
    st.tuples(st.sampled_from(["needle-f0", "proportional", (1.0, 1.0)]), st.integers(-5, 5)).map(
        lambda v: ("level", lambda: kernel(_FP6, 10.0, load=v[0], level=v[1]))
    ),
    # size: one depth so shallow that its x grid (spacing z / 4 on period 8) passes
    # 2^22 points, more than 256 depths of 2^18 points, a model beyond the orders
    st.floats(1e-12, 7e-6).map(lambda z: ("limit", lambda: kernel(_FP6, 10.0, z=[z, 5.0]))),
    st.integers(257, 2000).map(
        lambda n: ("limit", lambda: kernel(_FP6, 1e4, z=np.linspace(10.0, 1e4, n)))
    ),
    st.integers(13, 2000).map(lambda n: ("limit", lambda: slow_modes(fx.isotropic(n, 10.0)))),
    st.integers(13, 2000).map(lambda n: ("limit", lambda: sweep([2, n]))),
    # plots and sweeps: depths that are no finite depths of the kernel, wrong objects
    st.one_of(st.text(max_size=3), _NOT_FINITE, st.floats(10.5, 1e6), st.booleans()).map(
        lambda d: ("depths", lambda: _k6().plot(depths=[d] if isinstance(d, bool) else d))
    ),
    st.one_of(st.text(max_size=3), st.integers(), st.none()).map(
        lambda ax: ("ax", lambda: _k6().plot(ax=ax if ax is not None else "none"))
    ),
    st.one_of(st.integers(), st.floats(), st.just(""), st.booleans()).map(
        lambda v: ("store", lambda: sweep(2, store=v))
    ),
    st.one_of(st.text(max_size=3), st.integers(0, 1), st.none()).map(
        lambda v: ("progress", lambda: sweep(2, progress="none" if v is None else v))
    ),
)


@FAST
@given(case=_INVALID)
def test_invalid_requests_raise_value_or_type_error_at_once(case):
    match, call = case
    with pytest.raises((ValueError, TypeError), match=match):
        call()
