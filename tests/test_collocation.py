"""Tests of the multi-domain Chebyshev collocation solver (response.bvp.collocation).

References that use no eigenvectors: the propagator solution
``u(z) = expm(M z) u(0)`` with ``u(0)`` from the boundary conditions through
``expm(M d)`` (accurate while ``eps exp(max Re lambda d)`` is small, so only
for short slabs), exact polynomial differentiation, force balance at
``k = 0``, and refinement. The eigen-decomposition solver `solve_slab` is
checked against it at depths the propagator cannot reach.
"""

import numpy as np
import pytest
from scipy.linalg import expm

import fixedpoints as fx
from fixedpoints.linear import Transport, transport
from response.bvp.collocation import cheb, solve_collocation
from response.bvp.slab import solve_slab
from response.kernels.grids import UniformGrid

SIXFOLD = {a: transport(fx.sixfold(a)) for a in (1.0, 2.0)}
EIGHTFOLD = transport(fx.anisotropic(2, 1, 10.0, tol=1e-4).with_window(-8, 4))


def needle(T: Transport) -> np.ndarray:
    """``g_top`` of a needle: 1 on the two near-vertical downward chains at ``m = 0``."""
    fp = T.fixed_point
    level = int(np.flatnonzero(fp.m == 0)[0])
    flat = fp.star.needle_directions() * fp.n_levels + level
    return np.isin(T.active[T.down], flat).astype(float)


def sigma_zz(T: Transport, k: float, u: np.ndarray) -> np.ndarray:
    """``sigma_zz(k, z) = sum f cos^2 u`` over all chains; ``u`` of shape (nz, n)."""
    return (T.f * T.cos**2) @ T.rebuild(k, u.T)


def propagator(M, depth, z, top, g_top, bottom, g_bottom):
    """``expm(M z) u0`` with ``u0[top] = g_top`` and ``(expm(M d) u0)[bottom] = g_bottom``."""
    n = M.shape[0]
    A = np.vstack([np.eye(n)[top], expm(M * depth)[bottom]])
    u0 = np.linalg.solve(A, np.concatenate([g_top, g_bottom]))
    return np.array([expm(M * s) @ u0 for s in z])


def relative(u, ref):
    return np.abs(u - ref).max() / np.abs(ref).max()


def test_cheb_differentiates_polynomials_exactly():
    for N in (1, 2, 7, 16):
        x, D = cheb(N)
        assert np.all(np.diff(x) < 0) and x[0] == 1 and x[-1] == -1
        for m in range(N + 1):
            exact = m * x ** max(m - 1, 0) if m else np.zeros_like(x)
            np.testing.assert_allclose(D @ x**m, exact, atol=1e-12 * N**2)


@pytest.mark.parametrize(
    ("seed", "n", "complex_", "top", "bottom"),
    [
        (0, 3, False, [0], [1, 2]),
        (1, 6, True, [0, 1, 2], [3, 4, 5]),
        (2, 10, True, [9, 0, 4, 5, 7], [1, 2, 3, 6, 8]),
        # component 0 prescribed at both ends, component 3 at neither
        (3, 5, True, [0, 1], [0, 2, 4]),
        (4, 8, False, list(range(8)), []),
    ],
)
def test_random_matrices_match_propagator(seed, n, complex_, top, bottom):
    rng = np.random.default_rng(seed)
    M = rng.standard_normal((n, n)) + (1j * rng.standard_normal((n, n)) if complex_ else 0)
    depth = 2.0
    z = np.concatenate([[0.0, depth], rng.uniform(0, depth, 9)])
    g_top, g_bottom = rng.standard_normal(len(top)), rng.standard_normal(len(bottom))
    sol = solve_collocation(M, depth, z, top=top, g_top=g_top, bottom=bottom, g_bottom=g_bottom)
    ref = propagator(M, depth, z, top, g_top, bottom, g_bottom)
    assert relative(sol.u, ref) < 1e-10
    assert sol.error < 1e-9
    assert sol.u.dtype == (complex if complex_ else float)


def test_several_right_hand_sides_match_one_at_a_time():
    rng = np.random.default_rng(5)
    M = rng.standard_normal((6, 6))
    z = np.linspace(0, 3, 7)
    G = rng.standard_normal((3, 4)) + 1j * rng.standard_normal((3, 4))
    kw = dict(top=[0, 1, 2], bottom=[3, 4, 5])
    many = solve_collocation(M, 3.0, z, g_top=G, **kw)
    assert many.u.shape == (7, 6, 4)
    for c in range(4):
        one = solve_collocation(M, 3.0, z, g_top=G[:, c], **kw)
        np.testing.assert_allclose(many.u[:, :, c], one.u, rtol=0, atol=1e-13)


@pytest.mark.parametrize("k", [0.0, 0.3, 1.0, 3.0])
def test_sixfold_matches_propagator(k):
    # d = 3, ||M d|| ~ 19: the propagator's own error grows like
    # eps exp(max Re lambda d) and reaches 1e-9 by d = 5.
    T = SIXFOLD[2.0]
    M, depth, z = T.matrix(k), 3.0, np.linspace(0, 3.0, 13)
    g = needle(T)
    sol = solve_collocation(M, depth, z, top=T.down, g_top=g, bottom=T.up)
    ref = propagator(M, depth, z, T.down, g, T.up, np.zeros(T.up.size))
    assert relative(sol.u, ref) < 1e-10


@pytest.mark.parametrize("k", [0.0, 0.5])
def test_eightfold_matches_propagator(k):
    # max Re lambda ~ 12: d = 1 keeps the propagator accurate (||M d|| ~ 18).
    T = EIGHTFOLD
    M, depth, z = T.matrix(k), 1.0, np.linspace(0, 1.0, 9)
    g = needle(T)
    sol = solve_collocation(M, depth, z, top=T.down, g_top=g, bottom=T.up)
    ref = propagator(M, depth, z, T.down, g, T.up, np.zeros(T.up.size))
    assert relative(sol.u, ref) < 1e-10


@pytest.mark.parametrize(
    ("T", "k", "depth", "n_domains", "width", "points", "factor"),
    [
        # measured (error against n_points = 32): 1.8e-5, 1.6e-8, 4.0e-12, 5.3e-14
        (SIXFOLD[2.0], 1.0, 50.0, 10, 1.0, (8, 12, 16, 20), 300),
        # measured (error against n_points = 32): 2.6e-5, 1.9e-8, 2.5e-11, 5.7e-14
        (EIGHTFOLD, 0.5, 2.0, 3, 0.5, (8, 12, 16, 20), 100),
    ],
)
def test_geometric_convergence_under_refinement(T, k, depth, n_domains, width, points, factor):
    """On a fixed mesh the error falls by ``factor`` or more per 4 points, down to rounding."""
    M, z, g = T.matrix(k), np.linspace(0, depth, 41), needle(T)
    kw = dict(top=T.down, g_top=g, bottom=T.up, n_domains=n_domains, boundary_width=width)
    finest = solve_collocation(M, depth, z, n_points=max(points) + 12, **kw)
    errors, estimates = [], []
    for p in points:
        sol = solve_collocation(M, depth, z, n_points=p, **kw)
        errors.append(relative(sol.u, finest.u))
        estimates.append(sol.error)
    errors = np.array(errors)
    assert np.all(errors[1:] < np.maximum(errors[:-1] / factor, 1e-13))
    assert errors[-1] < 1e-12
    assert np.all(np.array(estimates) >= errors)  # the estimate is conservative


def test_mesh_widens_from_both_ends():
    rng = np.random.default_rng(6)
    M = rng.standard_normal((4, 4))
    kw = dict(top=[0, 1], g_top=[1.0, 0.0], bottom=[2, 3])
    w = np.diff(solve_collocation(M, 40.0, [0.0], boundary_width=0.5, **kw).breakpoints)
    np.testing.assert_allclose(w[:4], [0.5, 1.0, 2.0, 3.7], atol=0.05)  # doubling, then <= 4
    np.testing.assert_allclose(w, w[::-1], rtol=1e-12)
    assert w.max() <= 4.0 and np.isclose(w.sum(), 40.0)
    sol = solve_collocation(M, 40.0, [0.0], boundary_width=0.5, n_domains=7, **kw)
    w = np.diff(sol.breakpoints)
    assert sol.n_domains == 7 and np.isclose(w[0], 0.5) and np.isclose(w.sum(), 40.0)
    np.testing.assert_allclose(w[1:3] / w[:2], w[1] / w[0])  # one geometric ratio


def test_sixfold_deep_slab_conserves_force():
    """At ``k = 0`` force balance makes ``sigma_zz`` constant in ``z`` (docs/physics.rst).

    Its cost is measured by ``benchmarks/collocation.py``.
    """
    T, depth = SIXFOLD[2.0], 200.0
    z, g = np.linspace(0, depth, 21), needle(T)
    for k in (0.0, 0.3, 1.0, 3.0):
        sol = solve_collocation(T.matrix(k), depth, z, top=T.down, g_top=g, bottom=T.up)
        assert sol.error < 1e-10
        if k == 0:
            szz = sigma_zz(T, k, sol.u)
            np.testing.assert_allclose(szz, szz[0], rtol=1e-11)
            # transmitted fraction 1 - a^-2 of the injected sum cos^2 u_down
            injected = (T.f * T.cos**2)[T.active[T.down]] @ g
            np.testing.assert_allclose(szz.real, (1 - 2.0**-2) * injected, rtol=1e-9)


CROSS = [(SIXFOLD[a], k, d) for a in (2.0, 1.0) for k in (0.0, 0.3, 1.0, 3.0) for d in (5.0, 50.0)]
CROSS += [(EIGHTFOLD, 0.0, 10.0), (EIGHTFOLD, 0.5, 50.0)]


@pytest.mark.parametrize(("T", "k", "depth"), CROSS)
def test_sigma_zz_agrees_with_modal_solver(T, k, depth):
    """Collocation and `solve_slab` agree on ``sigma_zz(k, z)`` (measured: 4e-13 or better)."""
    z, g, M = np.linspace(0, depth, 26), needle(T), T.matrix(k)
    ours = solve_collocation(M, depth, z, top=T.down, g_top=g, bottom=T.up)
    theirs = solve_slab(M, depth, z, top=T.down, g_top=g, bottom=T.up)
    a, b = sigma_zz(T, k, ours.u), sigma_zz(T, k, theirs.u)
    assert np.abs(a - b).max() <= 1e-6 * np.abs(b).max()
    assert ours.error < 1e-10


GOOD = dict(M=np.eye(2), depth=1.0, z=[0.0, 0.5], top=[0], g_top=[1.0], bottom=[1], g_bottom=None)


@pytest.mark.parametrize(
    ("name", "value"),
    [
        ("M", np.ones((2, 3))),
        ("M", np.array([[np.nan, 0], [0, 1]])),
        ("depth", 0.0),
        ("depth", np.inf),
        ("z", [0.0, 1.5]),
        ("z", [[0.0]]),
        ("z", ["top"]),
        ("top", [2]),
        ("top", [0.5]),
        ("top", [0, 0]),
        ("bottom", [0, 1]),
        ("g_top", [1.0, 2.0]),
        ("g_top", [np.inf]),
        ("g_bottom", [[1.0]]),
        ("n_points", 7),
        ("n_points", 20.0),
        ("n_domains", 0),
        ("boundary_width", -1.0),
        ("max_width", np.nan),
    ],
)
def test_bad_input_names_the_parameter(name, value):
    kw = dict(GOOD, **{name: value})
    M, depth, z = kw.pop("M"), kw.pop("depth"), kw.pop("z")
    with pytest.raises(ValueError, match=name):
        solve_collocation(M, depth, z, **kw)


@pytest.mark.filterwarnings("ignore::response.kernels.grids.GridWarning")
@pytest.mark.parametrize(
    ("fp", "depth", "grid"),
    [
        (fx.sixfold(2.0), 20.0, UniformGrid(period=40.0, dx=0.5)),
        (fx.sixfold(1.0), 20.0, UniformGrid(period=40.0, dx=0.5)),
        (
            fx.anisotropic(2, 1, 10.0, tol=1e-4).with_window(-3, 2),
            8.0,
            UniformGrid(period=24.0, dx=1.0),
        ),
    ],
    ids=["6-fold a=2", "6-fold a=1", "8-fold j=1"],
)
def test_kernels_agree_after_inverse_fft(fp, depth, grid):
    """The kernel built from collocation solutions at every k equals kernel().

    Both use the same short period, so their periodic images (which the
    kernel warns about) are the same and cancel in the comparison.
    """
    from response import kernel, make_load
    from response.kernels.fft import irfft

    z = np.array([1.0, depth / 2, depth])
    K = kernel(fp, depth, z=z, grid=grid, window="given", rtol=1e-8)
    T = transport(fp)
    ld = make_load(T, "needle", w0=1.0)
    n_x = K.x.size
    spectrum = np.zeros((K.k.size, z.size), dtype=complex)
    for i, k in enumerate(K.k):
        sol = solve_collocation(
            T.matrix(k), depth, z, top=T.down, g_top=ld.g * ld.footprint(k), bottom=T.up
        )
        spectrum[i] = sigma_zz(T, k, sol.u)
    sigma = np.fft.fftshift(irfft(spectrum, n_x), axes=0).T * (n_x / K.period)
    sigma /= spectrum[0].real.mean()
    # Measured: 9e-15 (6-fold a=2), 3e-14 (a=1), 2e-14 (8-fold) of the peak.
    assert np.abs(sigma - K.sigma_zz).max() < 1e-9 * np.abs(K.sigma_zz).max()
