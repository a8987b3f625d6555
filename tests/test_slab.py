"""Tests of the stable slab solver `response.bvp.slab.solve_slab`."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from scipy.integrate import solve_bvp
from scipy.linalg import expm

from response.bvp.slab import SlabWarning, _eig_groups, _propagate, _schur_groups, solve_slab


def _well_conditioned(n: int, rng: np.random.Generator, complex_: bool = False) -> np.ndarray:
    """Random (n, n) matrix with condition number below 30."""
    while True:
        S = rng.standard_normal((n, n)) + (1j * rng.standard_normal((n, n)) if complex_ else 0)
        if np.linalg.cond(S) < 30:
            return S


def _jordan_matrix(sizes: list[int], others: list[float], rng: np.random.Generator) -> np.ndarray:
    """``S J S^-1``: Jordan blocks at 0 of the given sizes plus simple ``others``."""
    n = sum(sizes) + len(others)
    J = np.diag(np.r_[np.zeros(sum(sizes)), others])
    start = 0
    for m in sizes:
        J[np.arange(start, start + m - 1), np.arange(start + 1, start + m)] = 1.0
        start += m
    S = _well_conditioned(n, rng)
    return S @ J @ np.linalg.inv(S)


def _separated_matrix(n_dec: int, n_grow: int, rng: np.random.Generator) -> np.ndarray:
    """Complex matrix with ``Re lambda`` in ``[-2, -0.3]`` (n_dec) and ``[0.3, 2]`` (n_grow)."""
    re = np.r_[-rng.uniform(0.3, 2, n_dec), rng.uniform(0.3, 2, n_grow)]
    lam = re + 1j * rng.uniform(-2, 2, n_dec + n_grow)
    S = _well_conditioned(n_dec + n_grow, rng, complex_=True)
    return S @ np.diag(lam) @ np.linalg.inv(S)


def _separated_problem(seed: int, n_dec: int, n_grow: int, p: int):
    """A :func:`_separated_matrix` and a random :func:`_problem` with p top rows for it."""
    rng = np.random.default_rng(seed)
    A = _separated_matrix(n_dec, n_grow, rng)
    return (A, *_problem(A, p, rng))


def _problem(A: np.ndarray, p: int, rng: np.random.Generator):
    """Random complex boundary matrices and data with p top rows."""
    n = A.shape[0]
    B_top = rng.standard_normal((p, n)) + 1j * rng.standard_normal((p, n))
    B_bot = rng.standard_normal((n - p, n)) + 1j * rng.standard_normal((n - p, n))
    return B_top, rng.standard_normal(p) + 1j, B_bot, rng.standard_normal(n - p) - 0.5j


def _expm_reference(A, d, z, B_top, g_top, B_bot, g_bot):
    """Exact ``u(z) = expm(A z) u0`` with ``[B_top; B_bot expm(A d)] u0 = g`` (small d only)."""
    u0 = np.linalg.solve(np.vstack([B_top, B_bot @ expm(A * d)]), np.r_[g_top, g_bot])
    return np.array([expm(A * zz) @ u0 for zz in z])


def _bvp_reference(A, d, z, B_top, g_top, B_bot, g_bot):
    """`scipy.integrate.solve_bvp` on the real form ``(Re u, Im u)`` of the problem."""
    n = A.shape[0]
    A_real = np.block([[A.real, -A.imag], [A.imag, A.real]])

    def bc(ya, yb):
        res = np.r_[B_top @ (ya[:n] + 1j * ya[n:]) - g_top, B_bot @ (yb[:n] + 1j * yb[n:]) - g_bot]
        return np.r_[res.real, res.imag]

    x = np.linspace(0, d, 101)
    ref = solve_bvp(
        lambda x, y: A_real @ y, bc, x, np.zeros((2 * n, x.size)), tol=1e-7, max_nodes=50000
    )
    assert ref.success, ref.message
    y = ref.sol(z)
    return (y[:n] + 1j * y[n:]).T


def _rel_err(u: np.ndarray, ref: np.ndarray) -> float:
    return float(np.max(np.abs(u - ref)) / np.max(np.abs(ref)))


def _slab_warnings(*args, **kwargs) -> tuple[object, list[str]]:
    """`solve_slab` result and the messages of every `SlabWarning` it issued."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sol = solve_slab(*args, **kwargs)
    return sol, [str(w.message) for w in caught if issubclass(w.category, SlabWarning)]


@pytest.mark.parametrize("sizes", [[2], [3], [2, 1]])
def test_jordan_block_matches_exact_expm(sizes):
    # Measured: 2e-15 at d = 0.5, 3e-12 at d = 3 (the reference itself loses ~e^9).
    rng = np.random.default_rng(sum(sizes) * 10 + len(sizes))
    A = _jordan_matrix(sizes, [-1.0, -2.5, 1.2, 3.0], rng)
    p = 2 + (sum(sizes) + 1) // 2
    B_top, g_top, B_bot, g_bot = _problem(A, p, rng)
    for d, tol in ((0.5, 1e-12), (3.0, 1e-10)):
        z = np.linspace(0, d, 31)
        sol = solve_slab(A, d, z, top=B_top, g_top=g_top, bottom=B_bot, g_bottom=g_bot)
        assert sol.method == "schur"
        assert _rel_err(sol.u, _expm_reference(A, d, z, B_top, g_top, B_bot, g_bot)) < tol
        assert sol.residual_ode < 1e-13 and sol.residual_bc < 1e-13


def test_jordan_block_plain_eig_path_is_detected():
    A = _jordan_matrix([3], [-1.0, 2.0], np.random.default_rng(3))
    lam, V = np.linalg.eig(A)
    assert np.linalg.cond(V) > 1e6
    kwargs = {"top": [0, 1, 2], "g_top": np.ones(3), "bottom": [3, 4]}
    forced, messages = _slab_warnings(A, 2.0, [0.0, 1.0], method="eig", **kwargs)
    assert forced.method == "eig" and any("modal basis" in m for m in messages)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert solve_slab(A, 2.0, [0.0, 1.0], **kwargs).method == "schur"


@pytest.mark.parametrize("eps", [1e-4, 1e-8, 1e-12])
def test_nearly_defective_matrix_uses_schur_and_stays_accurate(eps):
    # Measured: auto 6e-13..9e-13; forced "eig" 2e-8..4e-6 with residual_ode 1e-9..4e-7.
    rng = np.random.default_rng(3)
    S = _well_conditioned(7, rng)
    J = np.diag([eps, -eps, 0.0, -1.0, -2.5, 1.2, 3.0])
    J[0, 1] = J[1, 2] = 1.0
    A = S @ J @ np.linalg.inv(S)
    B_top, g_top, B_bot, g_bot = _problem(A, 4, rng)
    z = np.linspace(0, 3.0, 31)
    ref = _expm_reference(A, 3.0, z, B_top, g_top, B_bot, g_bot)
    sol = solve_slab(A, 3.0, z, top=B_top, g_top=g_top, bottom=B_bot, g_bottom=g_bot)
    assert sol.method == "schur" and _rel_err(sol.u, ref) < 1e-11
    eig, messages = _slab_warnings(
        A, 3.0, z, top=B_top, g_top=g_top, bottom=B_bot, g_bottom=g_bot, method="eig"
    )
    assert _rel_err(eig.u, ref) > 1e-9 and eig.residual_ode > 1e-10 and messages


def _clustered_matrix(eps: float, rng: np.random.Generator) -> np.ndarray:
    """A nearly defective pair ``1 +- eps`` (joined by a unit coupling) among growing
    and decaying simple eigenvalues, like the strong-level clusters of 24-fold ladders."""
    S = _well_conditioned(9, rng, complex_=True)
    J = np.diag([1.0 + eps, 1.0 - eps, 0.4 + 1j, 1.7, 2.5 - 0.5j, -0.6, -1.3 + 2j, -2.0, -3.1])
    J = J.astype(complex)
    J[0, 1] = 1.0
    return S @ J @ np.linalg.inv(S)


@pytest.mark.parametrize("eps", [1e-5, 1e-8])
def test_schur_path_splits_off_only_the_ill_conditioned_cluster(eps):
    # The growing group is a triangular block holding the pair plus diagonal modes, the
    # decaying group is diagonal; each group spans an invariant subspace of A.
    A = _clustered_matrix(eps, np.random.default_rng(11))
    scale = float(np.linalg.norm(A, 2))
    groups, _, basis_cond = _schur_groups(A, 3.0, scale, 1.0, 1e-4, 1e6)
    shapes = sorted((g.W.shape[1], g.T.ndim) for g in groups)
    assert shapes == [(2, 2), (3, 1), (4, 1)]
    for g in groups:
        WT = g.W * g.T if g.T.ndim == 1 else g.W @ g.T
        assert np.linalg.norm(A @ g.W - WT) <= 1e-12 * scale * np.linalg.norm(g.W)
    assert basis_cond < 1e3  # measured 30 (the whole eigenvector basis: 7.5e5 and 1e8)


@pytest.mark.parametrize("eps", [1e-5, 1e-8])
def test_clustered_matrix_schur_path_matches_exact_expm(eps):
    # Measured: 3.5e-12 (eps = 1e-5) and 2.3e-12 (1e-8), limited by the expm reference;
    # forced "eig" 4.4e-12 and 4.0e-10.
    rng = np.random.default_rng(11)
    A = _clustered_matrix(eps, rng)
    B_top, g_top, B_bot, g_bot = _problem(A, 4, rng)
    z = np.linspace(0, 3.0, 31)
    ref = _expm_reference(A, 3.0, z, B_top, g_top, B_bot, g_bot)
    sol = solve_slab(
        A, 3.0, z, top=B_top, g_top=g_top, bottom=B_bot, g_bottom=g_bot, method="schur"
    )
    assert _rel_err(sol.u, ref) < 1e-11
    assert sol.residual_ode < 1e-12 and sol.residual_bc < 1e-12


def test_jordan_block_deep_slab_vs_solve_bvp():
    # Measured: 1e-10 (limited by solve_bvp at tol 1e-8).
    rng = np.random.default_rng(7)
    A = _jordan_matrix([2, 1], [-1.0, -0.7, 0.8, 1.5], rng)
    B_top, g_top, B_bot, g_bot = _problem(A, 4, rng)
    z = np.linspace(0, 8.0, 17)
    sol = solve_slab(A, 8.0, z, top=B_top, g_top=g_top, bottom=B_bot, g_bottom=g_bot)
    assert sol.method == "schur"
    assert _rel_err(sol.u, _bvp_reference(A, 8.0, z, B_top, g_top, B_bot, g_bot)) < 1e-8


@pytest.mark.parametrize(("n", "d", "seed"), [(6, 5.0, 0), (9, 8.0, 1), (12, 10.0, 5)])
def test_random_complex_matrix_vs_solve_bvp(n, d, seed):
    # Measured: 1e-11 .. 1e-10.
    rng = np.random.default_rng(seed)
    A = 2 * (rng.standard_normal((n, n)) + 1j * rng.standard_normal((n, n))) / np.sqrt(2 * n)
    p = int(np.sum(np.linalg.eigvals(A).real < 0))
    assert 0 < p < n
    B_top, g_top, B_bot, g_bot = _problem(A, p, rng)
    z = np.linspace(0, d, 41)
    sol = solve_slab(A, d, z, top=B_top, g_top=g_top, bottom=B_bot, g_bottom=g_bot)
    assert sol.method == "eig"
    assert _rel_err(sol.u, _bvp_reference(A, d, z, B_top, g_top, B_bot, g_bot)) < 1e-6


def test_exponentials_never_exceed_one():
    rng = np.random.default_rng(4)
    A = _separated_matrix(3, 3, rng)
    lam, V = np.linalg.eig(A)
    z = np.linspace(0, 1000.0, 201)
    for group in _eig_groups(lam, V, 1000.0, 1.0):
        E = _propagate(group, z, np.eye(group.W.shape[1]))
        assert np.max(np.abs(E)) <= 1.0 + 1e-14


@pytest.mark.parametrize("method", ["eig", "schur"])
def test_deep_slab_finite_and_independent_of_depth(method):
    # Measured: 1e-15 (eig) and 1e-14 (schur) between d = 500 and d = 1000 at z <= 20.
    A, B_top, g_top, B_bot, g_bot = _separated_problem(5, 4, 3, 4)
    z = np.linspace(0, 20.0, 21)
    sols = {}
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for d in (500.0, 1000.0):
            zz = np.r_[z, d / 2, d]
            sols[d] = solve_slab(
                A, d, zz, top=B_top, g_top=g_top, bottom=B_bot, g_bottom=g_bot, method=method
            )
            assert np.all(np.isfinite(sols[d].u)) and sols[d].residual_ode < 1e-13
    assert _rel_err(sols[1000.0].u[:21], sols[500.0].u[:21]) < 1e-12
    eig = solve_slab(A, 1000.0, z, top=B_top, g_top=g_top, bottom=B_bot, g_bottom=g_bot)
    assert _rel_err(sols[1000.0].u[:21], eig.u) < 1e-12


@pytest.mark.parametrize("method", ["eig", "schur"])
def test_infinite_depth_equals_deep_finite_slab(method):
    A, B_top, g_top, B_bot, g_bot = _separated_problem(6, 3, 4, 3)
    z = np.linspace(0, 15.0, 31)
    inf = solve_slab(A, np.inf, z, top=B_top, g_top=g_top, method=method)
    fin = solve_slab(A, 300.0, z, top=B_top, g_top=g_top, bottom=B_bot, g_bottom=g_bot)
    assert _rel_err(inf.u, fin.u) < 1e-12
    far = solve_slab(A, np.inf, [1e6], top=B_top, g_top=g_top, method=method)
    assert np.all(np.abs(far.u) < 1e-12)
    with pytest.raises(ValueError, match="3 modes stay bounded"):
        solve_slab(A, np.inf, z, top=B_top[:2], g_top=g_top[:2], method=method)


def test_infinite_depth_with_jordan_zero_keeps_only_constants():
    rng = np.random.default_rng(8)
    A = _jordan_matrix([2], [-1.0, -2.0, 1.5], rng)
    top = rng.standard_normal((3, 5))
    sol = solve_slab(A, np.inf, [0.0, 50.0, 1e4], top=top, g_top=np.ones(3))
    assert sol.method == "schur"
    assert np.allclose(sol.u[1], sol.u[2], atol=1e-12)
    assert np.allclose(A @ sol.u[2], 0, atol=1e-12)


def test_several_right_hand_sides_match_separate_calls():
    rng = np.random.default_rng(9)
    A = _separated_matrix(3, 2, rng)
    G_top = rng.standard_normal((3, 4))
    G_bot = rng.standard_normal((2, 4))
    z = np.linspace(0, 7.0, 15)
    both = solve_slab(A, 7.0, z, top=[0, 2, 4], g_top=G_top, bottom=[1, 3], g_bottom=G_bot)
    assert both.u.shape == (15, 5, 4)
    for j in range(4):
        one = solve_slab(
            A, 7.0, z, top=[0, 2, 4], g_top=G_top[:, j], bottom=[1, 3], g_bottom=G_bot[:, j]
        )
        assert np.allclose(both.u[..., j], one.u, rtol=0, atol=1e-14)


def test_index_boundaries_equal_identity_rows_and_default_zero_bottom():
    rng = np.random.default_rng(10)
    A = _separated_matrix(2, 2, rng)
    z = np.linspace(0, 4.0, 9)
    g = np.array([1.0, -2.0])
    idx = solve_slab(A, 4.0, z, top=[1, 3], g_top=g, bottom=[0, 2])
    mat = solve_slab(
        A, 4.0, z, top=np.eye(4)[[1, 3]], g_top=g, bottom=np.eye(4)[[0, 2]], g_bottom=[0, 0]
    )
    assert np.allclose(idx.u, mat.u, rtol=0, atol=1e-14)
    assert np.allclose(idx.u[0, [1, 3]], g) and np.allclose(idx.u[-1, [0, 2]], 0)


def test_derivative_equals_A_u():
    rng = np.random.default_rng(11)
    A = _separated_matrix(3, 3, rng)
    z = np.linspace(0, 6.0, 13)
    sol = solve_slab(A, 6.0, z, top=[0, 1, 2], g_top=np.ones(3), bottom=[3, 4, 5])
    assert np.allclose(sol.dudz, sol.u @ A.T, rtol=0, atol=1e-12 * np.abs(sol.u).max())


def test_singular_boundary_rows_warn():
    rng = np.random.default_rng(12)
    A = _separated_matrix(2, 2, rng)
    top = np.array([[1.0, 2.0, 0.0, 1.0], [2.0, 4.0, 0.0, 2.0]])
    sol, messages = _slab_warnings(A, 3.0, [0.0, 1.0], top=top, g_top=[1.0, 0.0], bottom=[2, 3])
    assert any("matching system ill-conditioned" in m for m in messages)
    assert any("residuals exceed" in m for m in messages)
    assert np.all(np.isfinite(sol.u)) and sol.residual_bc > 1e-3 and sol.condition > 1e12


def test_residual_above_rtol_warns():
    A = _separated_matrix(2, 2, np.random.default_rng(13))
    with pytest.warns(SlabWarning, match="residuals exceed"):
        solve_slab(A, 3.0, [0.0, 1.0], top=[0, 1], g_top=[1.0, 1.0], bottom=[2, 3], rtol=1e-300)


_A = np.diag([-1.0, 1.0])
_OK = {"top": [0], "g_top": [1.0], "bottom": [1]}


@pytest.mark.parametrize(
    ("args", "kwargs", "match"),
    [
        ((np.ones((2, 3)), 1.0, [0.0]), _OK, "A must be a square"),
        ((np.array([[np.nan, 0], [0, 1]]), 1.0, [0.0]), _OK, "A must be finite"),
        ((_A, 0.0, [0.0]), _OK, "depth must be > 0"),
        ((_A, -1.0, [0.0]), _OK, "depth must be > 0"),
        ((_A, 1.0, [0.0, 1.5]), _OK, r"z must lie in \[0, depth\] = \[0, 1\]"),
        ((_A, 1.0, [np.nan]), _OK, "z must be"),
        ((_A, 1.0, [0.0]), {**_OK, "g_top": [np.inf]}, "g_top must be finite"),
        ((_A, 1.0, [0.0]), {**_OK, "g_bottom": [np.nan]}, "g_bottom must be finite"),
        ((_A, 1.0, [0.0]), {**_OK, "bottom": [0, 1]}, "top and bottom must prescribe n = 2"),
        ((_A, 1.0, [0.0]), {**_OK, "top": [5]}, r"top indices must be .* in \[0, 1\]"),
        ((_A, 1.0, [0.0]), {**_OK, "top": [0.5]}, "top as a 1-D array must hold integer"),
        ((_A, 1.0, [0.0]), {**_OK, "top": [[np.nan, 0.0]]}, "top must be .* finite"),
        ((_A, 1.0, [0.0]), {**_OK, "g_top": [1.0, 2.0]}, r"g_top must have shape \(1,\)"),
        ((_A, np.inf, [0.0]), _OK, "bottom and g_bottom must be None for depth=inf"),
        ((_A, 1.0, [0.0]), {**_OK, "rtol": 0.0}, "rtol must be > 0"),
    ],
)
def test_invalid_input_raises(args, kwargs, match):
    with pytest.raises(ValueError, match=match):
        solve_slab(*args, **kwargs)
