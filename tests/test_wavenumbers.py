"""The batched per-wavenumber solver against the reference loop, and the per-depth grids.

The reference is ``oracle.reference_wavenumbers``: a Python loop calling
``solve_slab`` per ``k`` and sub-network. The stacked solver
(:func:`response.bvp.wavenumbers.solve_wavenumbers`) must reproduce it to ~1e-10 relative in the
stress amplitudes, route defective ``k`` (the ``k = 0`` Jordan block of the 6-fold
``a = 1`` point) through the Schur fallback, and use mirror shortcuts only
where the operator is mirror-symmetric.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from oracle import reference_wavenumbers

import fixedpoints as fx
from fixedpoints.linear import transport
from response import kernel
from response.bvp.loads import make_load
from response.bvp.slab import SlabWarning
from response.bvp.wavenumbers import solve_wavenumbers
from response.kernels.grids import PerDepthGrid, UniformGrid

FIELDS = ("sigma_zz", "sigma_xz", "sigma_xx")


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.abs(a - b).max() / np.abs(b).max())


def _both(fp, k, z, depth, *, level=None, w0=1.0, g_bottom=None, **kw):
    T = transport(fp)
    ld = make_load(T, "needle", w0=w0, level=level)
    ref = reference_wavenumbers(T, ld, k, z, depth, g_bottom=g_bottom)
    fast = solve_wavenumbers(T, ld, k, z, depth, g_bottom=g_bottom, **kw)
    return T, ref, fast


def _assert_agree(ref, fast, rtol=1e-10):
    for name in FIELDS:
        assert _rel(getattr(fast, name), getattr(ref, name)) < rtol, name
    np.testing.assert_array_equal(fast.methods, ref.methods)
    # The batch ODE residual is an upper bound of the reference's modal residual.
    solved = ref.methods != "skipped"
    assert np.all(fast.residual_ode[solved] >= 0.999 * ref.residual_ode[solved])
    assert fast.residual_bc.max() < 1e-12 and fast.residual_ode.max() < 1e-8


# Grids of wavenumbers that start at k = 0 exactly, and depths that include
# both boundaries; z uniform with >= 16 points uses the factorised exponentials.
K6 = 2 * np.pi / 400 * np.arange(160)
Z_UNIFORM = np.linspace(0.0, 50.0, 41)
Z_RAGGED = np.array([0.0, 0.3, 1.0, 4.0, 17.0, 49.5, 50.0])


@pytest.mark.parametrize("z", [Z_UNIFORM, Z_RAGGED], ids=["uniform-z", "ragged-z"])
def test_sixfold_a2_matches_reference_with_real_form(z):
    T, ref, fast = _both(fx.sixfold(2.0), K6, z, 50.0)
    _assert_agree(ref, fast)
    info = T.mirror
    assert info.symmetric and info.self_mirror == (True,)
    assert fast.stats["real_form"] == 1 and fast.stats["eig"] == {"4x4 real": K6.size}
    assert fast.stats["fallback"] == 0


def test_sixfold_a1_defective_k0_goes_through_schur():
    # a = 1: all four reduced eigenvalues vanish at k = 0 (a Jordan structure).
    T, ref, fast = _both(fx.sixfold(1.0), K6, Z_UNIFORM, 50.0)
    assert ref.methods[0] == "schur" and fast.methods[0] == "schur"
    assert np.all(fast.methods[1:] == "eig")
    assert fast.stats["fallback"] == 1
    _assert_agree(ref, fast)
    # k = 0 is the same reference computation in both.
    np.testing.assert_allclose(fast.sigma_zz[0], ref.sigma_zz[0], rtol=1e-13, atol=0)


@pytest.mark.parametrize("theta0", [0.2, 1e-9])
def test_nonsymmetric_sixfold_uses_no_mirror_shortcut(theta0):
    fp = fx.sixfold(2.0, theta0=theta0)
    T, ref, fast = _both(fp, K6, Z_RAGGED, 50.0)
    assert not T.mirror.symmetric
    assert fast.stats["real_form"] == 0 and fast.stats["mirror_reused"] == 0
    assert fast.stats["eig"] == {"4x4 complex": K6.size}
    _assert_agree(ref, fast)
    # The kernel of a tilted state is not mirror-symmetric (theta0 = 0.2).
    if theta0 > 0.1:
        assert np.abs(fast.sigma_xz[1:20].imag).max() > 1e-3 * np.abs(fast.sigma_zz[1:20]).max()


def test_eightfold_j1_small_window_mirror_reuse_matches_reference():
    fp = fx.anisotropic(2, 1, 10.0, tol=1e-4).with_window(-10, 2)
    k = np.r_[0.0, 2 * np.pi / 256 * np.arange(1, 40), 3.0, 5.5]
    z = np.array([1.0, 5.0, 10.0, 20.0, 50.0])
    T, ref, fast = _both(fp, k, z, 60.0, level=0)
    info = T.mirror
    assert info.symmetric and info.source == (0, 0) and info.self_mirror == (False, False)
    assert fast.stats["mirror_reused"] == 1
    assert fast.stats["eig"] == {"52x52 complex": k.size}  # one half-size decomposition per k
    _assert_agree(ref, fast)
    # Without the mirror: both sub-networks decomposed, same answer.
    plain = solve_wavenumbers(
        T, make_load(T, "needle", w0=1.0, level=0), k, z, 60.0, use_mirror=False
    )
    assert plain.stats["eig"] == {"52x52 complex": 2 * k.size}
    for name in FIELDS:
        assert _rel(getattr(plain, name), getattr(ref, name)) < 1e-10


def test_twelvefold_ill_conditioned_bases_take_the_schur_path_per_subnetwork():
    # 12-fold j = 1: cond(V) > 1e6 at small k on this window, so both solvers
    # use the Schur path there (per sub-network), the eig path above.
    fp = fx.anisotropic(3, 1, 10.0, tol=1e-4).with_window(-8, 4)
    k = np.array([0.0, 0.01, 0.3, 1.0, 2.0, 3.0])
    _, ref, fast = _both(fp, k, np.array([1.0, 5.0, 20.0]), 30.0, level=0)
    assert list(fast.methods) == ["schur"] * 4 + ["eig"] * 2
    assert fast.stats["eig"]["78x78 Schur, fallback"] == 8
    _assert_agree(ref, fast)


def test_worker_threads_give_the_single_thread_result_exactly():
    # Chunks (and the Schur fallbacks at small k) solved by 3 threads: every
    # wavenumber's arithmetic is the same as on one thread, so bit-identical.
    fp = fx.anisotropic(3, 1, 10.0, tol=1e-4).with_window(-8, 4)
    T = transport(fp)
    ld = make_load(T, "needle", w0=1.0, level=0)
    k = np.r_[0.0, 0.01, np.linspace(0.3, 3.0, 20)]
    z = np.array([1.0, 5.0, 20.0])
    one = solve_wavenumbers(T, ld, k, z, 30.0, workers=1)
    three = solve_wavenumbers(T, ld, k, z, 30.0, workers=3)
    assert one.stats["workers"] == 1 and three.stats["workers"] == 3
    assert three.stats["fallback"] == one.stats["fallback"] >= 2
    for name in FIELDS:
        np.testing.assert_array_equal(getattr(three, name), getattr(one, name))
    np.testing.assert_array_equal(three.methods, one.methods)
    np.testing.assert_array_equal(three.residual_ode, one.residual_ode)


@pytest.mark.parametrize(
    ("workers", "error"),
    [(0, ValueError), (-1, ValueError), (1.5, TypeError), (True, TypeError), ("2", TypeError)],
)
def test_invalid_workers_raise(workers, error):
    T = transport(fx.sixfold(2.0))
    with pytest.raises(error, match="workers"):
        solve_wavenumbers(T, make_load(T, "needle"), K6[:4], Z_RAGGED, 50.0, workers=workers)


def test_eightfold_antisymmetric_member_is_not_mirrored():
    # j = 3 antisymmetric: the mirror does not map J onto itself.
    fp = fx.anisotropic(2, 3, 10.0, symmetric=False, tol=1e-3)
    fp = fp.with_window(max(int(fp.m[0]), -8), int(fp.m[-1]))
    T = transport(fp)
    assert not T.mirror.symmetric
    k = 2 * np.pi / 128 * np.arange(12)
    _, ref, fast = _both(fp, k, np.array([1.0, 5.0, 20.0]), 30.0, level=0)
    assert fast.stats["mirror_reused"] == 0
    _assert_agree(ref, fast)


def test_operator_stack_equals_transport_matrix_and_rebuild():
    rng = np.random.default_rng(3)
    for fp in (fx.sixfold(2.0, theta0=0.3), fx.anisotropic(2, 1, 10.0, tol=1e-3)):
        T = transport(fp)
        k = np.array([0.0, 0.01, 0.7, 4.0])
        M = T.matrices(k, np.arange(T.size))
        W = T.weights(k)
        w = np.stack([T.f * T.cos**2, T.f * T.sin * T.cos, T.f * T.sin**2])
        for i, kk in enumerate(k):
            np.testing.assert_allclose(M[i], T.matrix(kk), rtol=1e-14, atol=1e-15)
            u = rng.standard_normal(T.size) + 1j * rng.standard_normal(T.size)
            np.testing.assert_allclose(W[i] @ u, w @ T.rebuild(kk, u), rtol=1e-12)


def test_bottom_values_and_exact_residuals():
    fp = fx.sixfold(2.0)
    T = transport(fp)
    gb = np.array([0.3, -0.2])
    _, ref, fast = _both(fp, K6[:60], Z_RAGGED, 50.0, g_bottom=gb)
    _assert_agree(ref, fast)
    ld = make_load(T, "needle", w0=1.0)
    exact = solve_wavenumbers(T, ld, K6[:60], Z_RAGGED, 50.0, g_bottom=gb, residuals="exact")
    # Same definition as solve_slab: both at rounding level, bound above exact.
    assert exact.residual_ode.max() < 1e-13
    assert np.all(fast.residual_ode >= 0.999 * exact.residual_ode)


def test_skipped_footprint_and_residual_warning():
    fp = fx.sixfold(2.0)
    T = transport(fp)
    ld = make_load(T, "needle", w0=4.0)  # footprint < 1e-17 beyond k ~ 2.2
    k = np.linspace(0.0, 4.0, 30)
    fast = solve_wavenumbers(T, ld, k, Z_RAGGED, 50.0)
    ref = reference_wavenumbers(T, ld, k, Z_RAGGED, 50.0)
    np.testing.assert_array_equal(fast.methods, ref.methods)
    assert np.any(fast.methods == "skipped")
    assert np.all(fast.sigma_zz[fast.methods == "skipped"] == 0)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        solve_wavenumbers(T, ld, k, Z_RAGGED, 50.0, rtol=1e-30)
    batch_warnings = [w for w in caught if issubclass(w.category, SlabWarning)]
    assert len(batch_warnings) == 1 and "residuals exceed" in str(batch_warnings[0].message)


def test_kernel_default_path_is_batched_and_matches_reference():
    fp = fx.sixfold(2.0)
    K = kernel(fp, 40.0, z=np.linspace(1.0, 40.0, 20), grid=UniformGrid(period=256.0, dx=0.5))
    T = transport(fp)
    ref = reference_wavenumbers(T, K.load, K.k, K.z, K.depth)
    assert _rel(K.spectrum.sigma_zz, ref.sigma_zz) < 1e-10


def test_per_depth_grids_meet_tolerance_against_a_fine_uniform_grid():
    fp = fx.sixfold(2.0)
    z = np.array([1.0, 10.0, 60.0])
    tol = 1e-6
    G = kernel(fp, 80.0, z, grid=PerDepthGrid(tol, dx=0.25))
    L_ref, n_ref = 2048.0, 8192  # dx = 0.25: the common x points are reference points
    ref = kernel(fp, 80.0, z=z, grid=UniformGrid(period=L_ref, dx=L_ref / n_ref))
    uniform_nk = int(max(g.k_max for g in G.grids) * max(g.period for g in G.grids) / (2 * np.pi))
    # Measured: 92 wavenumbers against 184 for one grid serving all three depths.
    assert G.settings.n_k_solved < 0.6 * uniform_nk
    assert G.x[1] - G.x[0] == 0.25 and G.sigma_zz.shape == (z.size, G.x.size)
    j = np.round((G.x + L_ref / 2) / (L_ref / n_ref)).astype(int)
    for i, g in enumerate(G.grids):
        r = ref.sigma_zz[i]
        inside = np.abs(G.sigma_zz[i] - r[j]).max()
        outside = np.abs(np.delete(r, j)).max()
        assert max(inside, outside) / np.abs(r).max() < tol, g
        # Each depth's profile is zero outside its own period.
        assert np.all(G.sigma_zz[i][np.abs(G.x) > g.period / 2 + 1e-9] == 0.0)
        k_i, s_i = G.depth_spectrum(i)
        assert k_i.size == g.n_k and np.allclose(np.diff(k_i[: g.bands[0].n_k]), k_i[1])
    assert abs(G.transmitted - ref.transmitted) < 1e-12
    assert max(G.errors.k_tail, G.errors.periodic_images) < tol
    assert G.spectrum.stats["n_k"] == G.k.size == G.settings.n_k_solved


def test_per_depth_kernel_rejects_a_bad_tol():
    with pytest.raises(ValueError, match="tol"):
        kernel(fx.sixfold(2.0), 10.0, [1.0, 5.0], grid=PerDepthGrid(tol=2.0))


def test_per_depth_kernel_shows_its_progress_bar(capsys):
    kernel(fx.sixfold(2.0), 10.0, [1.0, 5.0], grid=PerDepthGrid(1e-3), progress=True)
    assert "wavenumber chunks" in capsys.readouterr().err
    kernel(fx.sixfold(2.0), 10.0, [1.0, 5.0], grid=PerDepthGrid(1e-3))
    assert "wavenumber chunks" not in capsys.readouterr().err
