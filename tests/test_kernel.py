"""Response kernels: force balance, symmetry, reality, window and period checks, bad input."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from scipy.integrate import solve_bvp

import fixedpoints as fx
from fixedpoints.linear import transport
from response import kernel, make_load, solve_slab
from response.bvp.wavenumbers import solve_wavenumbers
from response.kernels.grids import UniformGrid

DEPTHS = np.array([1.0, 5.0, 10.0, 20.0, 40.0])
#: A grid that holds the 6-fold a >= 1.5 kernels to depth 40 (images < 1e-4 of the peak).
GRID = {"grid": UniformGrid(period=320.0, dx=0.5)}


@pytest.fixture(scope="module")
def small_8fold() -> fx.FixedPoint:
    """8-fold j = 1 member on a short window (cheap, still two sub-networks)."""
    return fx.anisotropic(2, 1, 10.0, tol=1e-4).with_window(-10, 2)


@pytest.mark.parametrize("a", [1.5, 2.0, 3.0])
def test_sixfold_transmitted_fraction_and_force_balance(a: float) -> None:
    K = kernel(fx.sixfold(a), 60.0, z=DEPTHS, **GRID)
    # Measured: |transmitted - (1 - a^-2)| <= 1.2e-14.
    assert K.transmitted == pytest.approx(1 - a**-2, abs=1e-8)
    dx = K.x[1] - K.x[0]
    # integral sigma_zz dx = 1 at every depth (normalisation), and the raw
    # k = 0 amplitude is depth-independent to rounding (measured ~4e-14).
    np.testing.assert_allclose(K.sigma_zz.sum(axis=1) * dx, 1.0, rtol=1e-10)
    assert K.errors.force_balance < 1e-10


@pytest.mark.parametrize("a", [1.5, 2.0, 3.0])
def test_sixfold_symmetric_load_gives_symmetric_kernel(a: float) -> None:
    K = kernel(fx.sixfold(a), 60.0, z=DEPTHS, **GRID)
    # x grid is -L/2 .. L/2 - dx; x -> -x maps index i to n - i (mod n).
    mirrored = np.roll(K.sigma_zz[:, ::-1], 1, axis=1)
    peak = np.abs(K.sigma_zz).max()
    assert np.abs(K.sigma_zz - mirrored).max() < 1e-12 * peak
    assert np.abs(K.sigma_xz + np.roll(K.sigma_xz[:, ::-1], 1, axis=1)).max() < 1e-12 * peak


def test_kernel_is_real_by_hermitian_spectrum(small_8fold: fx.FixedPoint) -> None:
    """Solving at -k explicitly gives conj(sigma_hat(k)): the x-kernel is real."""
    for fp in (fx.sixfold(2.0), fx.sixfold(2.0, theta0=0.3), small_8fold):
        T = transport(fp)
        ld = make_load(T, "needle", w0=1.0)
        k = np.array([0.05, 0.4, 1.3])
        plus = solve_wavenumbers(T, ld, k, DEPTHS, 50.0)
        minus = solve_wavenumbers(T, ld, -k, DEPTHS, 50.0)
        for s_p, s_m in ((plus.sigma_zz, minus.sigma_zz), (plus.sigma_xx, minus.sigma_xx)):
            scale = np.abs(s_p).max()
            assert np.abs(s_m - np.conj(s_p)).max() < 1e-11 * scale


def test_tilted_load_breaks_symmetry_and_carries_shear() -> None:
    fp = fx.sixfold(2.0)
    K = kernel(fp, 40.0, z=[5.0, 20.0], load="tilted", angle=0.2, **GRID)
    dx = K.x[1] - K.x[0]
    # More stress on the side the force leans to (+x).
    right = K.sigma_zz[:, K.x > 0].sum(axis=1)
    left = K.sigma_zz[:, K.x < 0].sum(axis=1)
    assert np.all(right > left)
    # integral sigma_xz dx is conserved too (horizontal force balance) and
    # equals t_x / t_z of the injected traction times the transmitted share
    # only at k = 0; here: depth-independent to rounding.
    shear = K.sigma_xz.sum(axis=1) * dx
    assert np.ptp(shear) < 1e-10 * abs(shear).max()


def test_window_enlargement_changes_kernel_less_than_claimed() -> None:
    """8-fold j = 1: extending the weak end from m = -14 to -18 moves the kernel little.

    Measured: max |diff| / peak = 2.0e-3 (-10 -> -14), 1.3e-4 (-14 -> -18):
    the error falls like f_{m_lo}^2, about a factor 16 per 4 levels.
    """
    base = fx.anisotropic(2, 1, 10.0, tol=1e-4)
    z = np.array([2.0, 10.0, 30.0])
    kw = {"grid": UniformGrid(period=240.0, dx=0.25), "window": "given"}
    K1 = kernel(base.with_window(-14, 2), 30.0, z=z, **kw)
    K2 = kernel(base.with_window(-18, 2), 30.0, z=z, **kw)
    diff = np.abs(K1.sigma_zz - K2.sigma_zz).max() / np.abs(K2.sigma_zz).max()
    assert diff < 5e-4
    assert K1.errors.force_balance < 1e-10 and K2.errors.force_balance < 1e-10


def test_period_doubling_changes_nothing_for_hyperbolic_kernel() -> None:
    fp = fx.sixfold(2.0)
    K1 = kernel(fp, 100.0, z=[10.0, 100.0], grid=UniformGrid())
    K2 = kernel(
        fp, 100.0, z=[10.0, 100.0], grid=UniformGrid(period=2 * K1.period, dx=K1.x[1] - K1.x[0])
    )
    # Interpolate the doubled-period kernel on the first grid (same spacing).
    offset = (K2.x.size - K1.x.size) // 2
    inner = K2.sigma_zz[:, offset : offset + K1.x.size]
    np.testing.assert_allclose(K2.x[offset : offset + K1.x.size], K1.x)
    assert np.abs(inner - K1.sigma_zz).max() < 1e-10 * np.abs(K1.sigma_zz).max()
    assert K1.errors.periodic_images < 1e-10


def _bvp_sigma_zz(fp: fx.FixedPoint, k: float, depth: float, z: np.ndarray) -> np.ndarray:
    """sigma_hat_zz(k, z) by scipy's collocation BVP solver on the real 2n system."""
    T = transport(fp)
    M = T.matrix(k)
    ld = make_load(T, "needle", w0=0.0)
    n = T.size
    R = np.block([[M.real, -M.imag], [M.imag, M.real]])

    def fun(_z, y):
        return R @ y

    def fun_jac(_z, y):
        # The system is linear: its Jacobian is R at every node (given
        # analytically, solve_bvp skips 2n finite-difference evaluations).
        return np.broadcast_to(R[:, :, None], (2 * n, 2 * n, y.shape[1]))

    def bc(ya, yb):
        top = np.concatenate([ya[T.down] - ld.g, ya[n + T.down]])
        bottom = np.concatenate([yb[T.up], yb[n + T.up]])
        return np.concatenate([top, bottom])

    # The boundary rows pick components: d bc / d ya and d bc / d yb are
    # constant selection matrices.
    rows_a = np.concatenate([T.down, n + T.down])
    rows_b = np.concatenate([T.up, n + T.up])
    eye = np.eye(2 * n)
    bc_a = np.vstack([eye[rows_a], np.zeros((rows_b.size, 2 * n))])
    bc_b = np.vstack([np.zeros((rows_a.size, 2 * n)), eye[rows_b]])

    def bc_jac(_ya, _yb):
        return bc_a, bc_b

    mesh = np.linspace(0.0, depth, 200)
    sol = solve_bvp(
        fun,
        bc,
        mesh,
        np.zeros((2 * n, mesh.size)),
        fun_jac=fun_jac,
        bc_jac=bc_jac,
        tol=1e-6,
        max_nodes=100000,
    )
    assert sol.success, sol.message
    y = sol.sol(z)
    u = y[:n] + 1j * y[n:]
    u_full = T.rebuild(k, u) if T.horizontal.size else u
    return (T.f * T.cos**2) @ u_full


@pytest.mark.parametrize(
    ("family", "k"),
    [("6-fold", 0.0), ("6-fold", 0.2), ("6-fold", 1.0), ("8-fold", 0.5)],
)
def test_per_k_solution_matches_solve_bvp(
    family: str, k: float, small_8fold: fx.FixedPoint
) -> None:
    """An independent method (scipy collocation) agrees with the eigen-solver.

    The 8-fold case (a 6-level window, 48 components) costs ~8 s CPU in
    solve_bvp (with the analytic Jacobians and ``tol = 1e-6``; 27 s with
    finite-difference Jacobians at ``tol = 1e-8``), so it is run at one k;
    tests/test_collocation.py compares the two solvers at more k and depths.
    """
    depth, z = 8.0, np.array([0.5, 2.0, 5.0, 8.0])
    if family == "6-fold":
        cases = (fx.sixfold(2.0), fx.sixfold(1.0), fx.sixfold(1.5, theta0=0.2))
    else:
        cases = (small_8fold.with_window(-3, 2),)
    for fp in cases:
        T = transport(fp)
        ld = make_load(T, "needle", w0=0.0)
        ours = solve_wavenumbers(T, ld, np.array([k]), z, depth).sigma_zz[0]
        ref = _bvp_sigma_zz(fp, k, depth, z)
        # Measured: <= 5.7e-9 relative (6-fold), 2.0e-11 (8-fold).
        assert np.abs(ours - ref).max() < 1e-6 * np.abs(ref).max()


def test_deep_slab_no_overflow_and_agrees_with_half_depth() -> None:
    fp = fx.sixfold(2.0)
    z = np.array([1.0, 5.0, 20.0])
    kw = {"grid": UniformGrid(period=400.0, dx=0.25)}
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        K1000 = kernel(fp, 1000.0, z=z, **kw)
        K500 = kernel(fp, 500.0, z=z, **kw)
    assert np.all(np.isfinite(K1000.sigma_zz))
    assert K1000.transmitted == pytest.approx(K500.transmitted, rel=1e-12)
    assert np.abs(K1000.sigma_zz - K500.sigma_zz).max() < 1e-8 * np.abs(K500.sigma_zz).max()


def test_slab_solver_handles_each_k_at_depth_1000() -> None:
    T = transport(fx.sixfold(2.0))
    for k in (0.0, 1e-3, 0.1, 3.0):
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            sol = solve_slab(
                T.matrix(k),
                1000.0,
                np.array([0.0, 500.0, 1000.0]),
                top=T.down,
                g_top=np.ones(2),
                bottom=T.up,
            )
        assert np.all(np.isfinite(sol.u))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"depth": -1.0}, "depth"),
        ({"depth": np.nan}, "depth"),
        ({"depth": 10.0, "z": [0.0, 11.0]}, "z must lie"),
        ({"depth": 10.0, "load": np.array([np.nan, 1.0])}, "load must be finite"),
        ({"depth": 10.0, "w0": -1.0}, "w0"),
        ({"depth": 10.0, "load": "sideways"}, "load must be"),
        ({"depth": 10.0, "load": "tilted", "angle": 1.0}, "angle"),
    ],
)
def test_bad_input_raises_value_error(kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        kernel(fx.sixfold(2.0), **kwargs)


def test_bad_grid_period_raises_value_error() -> None:
    with pytest.raises(ValueError, match="period"):
        kernel(fx.sixfold(2.0), 10.0, grid=UniformGrid(period=-5.0))


def test_load_on_upward_chains_is_refused(small_8fold: fx.FixedPoint) -> None:
    P = np.zeros_like(small_8fold.P)
    P[3, 5] = 1.0  # theta_4 = 157.5 deg points up
    with pytest.raises(ValueError, match="downward"):
        kernel(small_8fold, 10.0, load=P, window="given")
    with pytest.raises(ValueError, match="level"):
        kernel(small_8fold, 10.0, level=40, window="given")


def test_inadmissible_fixed_point_is_refused() -> None:
    with pytest.raises(ValueError, match="not admissible"):
        kernel(fx.anisotropic(2, 2, 10.0), 10.0)


@pytest.mark.parametrize(
    "fp",
    [fx.sixfold(1.0), fx.isotropic(2, 10.0, tol=1e-4).with_window(-6, 2)],
    ids=["6-fold a=1", "8-fold isotropic"],
)
def test_exactly_defective_k0_matches_collocation(fp: fx.FixedPoint) -> None:
    """k = 0 exactly, where M(0) has Jordan blocks: the modal solver takes its
    Schur path and agrees with Chebyshev collocation, which uses no eigenvectors."""
    from fixedpoints.neutral import neutral_manifold
    from response.bvp.collocation import solve_collocation

    nm = neutral_manifold(fp)
    assert nm.zero_modes > nm.null_dim  # a Jordan block at k = 0
    T = transport(fp)
    ld = make_load(T, "needle", w0=0.0)
    z = np.array([0.0, 3.0, 10.0, 30.0])
    ours = solve_wavenumbers(T, ld, np.array([0.0]), z, 30.0)
    assert ours.methods[0] == "schur"
    ref = solve_collocation(T.matrix(0.0), 30.0, z, top=T.down, g_top=ld.g, bottom=T.up)
    ref_zz = (T.f * T.cos**2) @ (T.rebuild(0.0, ref.u.T) if T.horizontal.size else ref.u.T)
    # Measured: 9e-14 (6-fold), 1.2e-13 (8-fold) relative.
    assert np.abs(ours.sigma_zz[0] - ref_zz).max() < 1e-9 * np.abs(ref_zz).max()
