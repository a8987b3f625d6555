"""The x-independent nonlinear slab (fixedpoints.nonlinear.slab): conservation, two methods,
refinement, selection, non-uniqueness, and the cross-check with the linear response."""

from __future__ import annotations

import math

import numpy as np
import pytest

import fixedpoints as fx
from fixedpoints.boltzmann import jacobian, rhs
from fixedpoints.linear import transport
from fixedpoints.nonlinear.closed import closed_fixed_point
from fixedpoints.nonlinear.mesh import mesh_nodes, slab_mesh
from fixedpoints.nonlinear.nearest import fit_fixed_points
from fixedpoints.nonlinear.plates import chain_index, mirror_plate, plate_densities
from fixedpoints.nonlinear.selection import NEAR_TOL
from fixedpoints.nonlinear.slab import SelectionWarning, _remap, nonlinear_slab
from fixedpoints.nonlinear.window import level_share
from response.bvp.loads import make_load
from response.bvp.wavenumbers import solve_wavenumbers
from response.modes.closedforms import sixfold_transmitted

SIX = fx.sixfold_star()
EIGHT = fx.fourfold_star(2)


@pytest.mark.parametrize("N, s", [(2, 1), (3, 1), (3, 2)])
def test_conservative_closure_balances_force_and_matches_jacobian(N, s):
    star = fx.fourfold_star(N, s)
    P = np.random.default_rng(N + s).uniform(0, 2, (star.n_dirs, 6))
    F = rhs(star, P, closure="conservative")
    f = star.levels(np.arange(6) - 3)
    scale = np.sum(np.abs(F) * f)
    assert abs(np.sum(F * f * star.cos[:, None])) < 1e-14 * scale
    assert abs(np.sum(F * f * star.sin[:, None])) < 1e-14 * scale
    # the truncated window leaks force, so the identity above is a real test
    F_cut = rhs(star, P)
    assert abs(np.sum(F_cut * f * star.cos[:, None])) > 1e-3 * scale
    # jacobian(closure="conservative") is the derivative of the closed rhs
    J = jacobian(star, P, "conservative").toarray()
    e = 1e-6
    for k in range(0, P.size, 7):
        d = np.zeros(P.size)
        d[k] = e
        up = rhs(star, P + d.reshape(P.shape), closure="conservative")
        down = rhs(star, P - d.reshape(P.shape), closure="conservative")
        assert np.max(np.abs((up - down).ravel() / (2 * e) - J[:, k])) < 1e-8


def test_paper_index_map():
    # paper n = 0, 1: the two downward directions next to the vertical, -+pi/(4N)
    for star, half in ((SIX, math.pi / 6), (EIGHT, math.pi / 8)):
        n0, n1 = chain_index(star, 0), chain_index(star, 1)
        assert math.isclose(star.theta[n1], half) and math.isclose(
            star.theta[n0], 2 * math.pi - half
        )
        assert chain_index(star, star.n_dirs) == n0 and chain_index(star, -1) == star.n_dirs - 2
    P = plate_densities(EIGHT, {(0, 5): 1.0, (1, 5): 2.0}, np.arange(0, 8), "top")
    assert P[7, 5] == 1.0 and P[0, 5] == 2.0 and P.sum() == 3.0
    # mirror through the horizontal: theta -> pi - theta
    bottom = mirror_plate(EIGHT, P)
    up = np.flatnonzero(bottom.sum(axis=1))
    assert sorted(np.round(np.degrees(EIGHT.theta[up]), 6)) == [157.5, 202.5]
    with pytest.raises(ValueError, match="not ingoing at the top"):
        plate_densities(EIGHT, {(3, 5): 1.0}, np.arange(0, 8), "top")
    with pytest.raises(ValueError, match="outside the window"):
        plate_densities(EIGHT, {(0, 9): 1.0}, np.arange(0, 8), "top")
    with pytest.raises(TypeError, match="pairs"):
        plate_densities(EIGHT, {0: 1.0}, np.arange(0, 8), "top")


def test_bad_input():
    with pytest.raises(ValueError, match="depth must be > 0"):
        nonlinear_slab(SIX, -1.0, {0: 1.0, 1: 1.0})
    with pytest.raises(TypeError, match="model must be a Star"):
        nonlinear_slab("6-fold", 10.0, {0: 1.0})
    with pytest.raises(ValueError, match="bottom must be"):
        nonlinear_slab(SIX, 10.0, {0: 1.0}, "sticky")
    with pytest.raises(ValueError, match="at least one positive"):
        nonlinear_slab(SIX, 10.0, {0: 0.0})
    with pytest.raises(ValueError, match="h_min must be <="):
        slab_mesh(10.0, h_min=1.0, h_max=0.5)


@pytest.mark.parametrize("depth", [3.7, 10.0, 40.0])
def test_remap_onto_the_mirrored_mesh_is_plain_interpolation(depth):
    """The mirror check maps a solution onto ``d - z`` of the same depth: the query depths
    are then ``z`` itself, bitwise, and each column is ``np.interp`` of the old one."""
    z = slab_mesh(depth, h_max=0.3)
    z_mirror = depth - z[::-1]
    P = np.random.default_rng(0).uniform(size=(z.size, 3, 2))
    plain = np.stack([np.interp(z, z_mirror, c) for c in P.reshape(z.size, -1).T], axis=1).reshape(
        P.shape
    )
    assert np.array_equal(_remap(z_mirror, P, z), plain)


def test_sixfold_absorbing_bottom_selects_the_top_density():
    """Measured: with an absorbing bottom the bulk is the 6-fold point a = b from the
    top plate on (distance 2e-12); the bottom layer is about 4 lambda thick."""
    r = nonlinear_slab(SIX, 20.0, {0: 2.0, 1: 2.0})
    assert r.status == "unique" and r.unique and r.P.min() >= 0
    assert r.drift["zz"] < 1e-10 and r.drift["xz"] < 1e-10
    assert r.convergence["methods_difference"] < 1e-8  # Newton vs relaxation
    assert r.bulk["family"] == "sixfold"
    assert r.bulk["a"] == pytest.approx(2.0, abs=1e-9) and abs(r.bulk["theta0"]) < 1e-9
    # independent: the stress of the selected closed form, (3/4)(2a + 2/a)
    assert r.sigma_zz[0] == pytest.approx(0.75 * (2 * 2 + 2 / 2), rel=1e-10)
    assert 2 < r.layers[1] < 8 and r.layers[0] < 0.5
    assert r.convergence["mesh_error_sigma_zz"] < 1e-10
    assert r.bulk_fixed_point().params["a"] == pytest.approx(2.0, abs=1e-9)
    ds = r.to_xarray()
    assert ds["P"].shape == (r.z.size, 6, 1) and ds.attrs["status"] == "unique"


def test_sixfold_mirror_conditions_are_not_unique():
    """Mirror-image plates: a and 1/a carry the same sigma_zz, and the solution found has
    a transition layer between them, reported, never returned as the answer."""
    with pytest.warns(SelectionWarning, match="non-unique"):
        r = nonlinear_slab(SIX, 10.0, {0: 2.0, 1: 2.0}, "mirror", check=False)
    assert r.status == "non-unique" and not r.unique
    assert "can sit anywhere" in r.messages[-1]
    # measured: a = 1.998 near the top, its mirror image (P_down = 1/a) near the bottom
    top, bottom = r.nearest["theta0"][[0, -1]]
    assert abs(top) < 1e-9 and abs(abs(bottom) - math.pi) < 1e-9
    assert r.nearest["a"][0] == pytest.approx(r.nearest["a"][-1], rel=1e-12)
    # the Newton matrix is nearly singular: the layer is pinned only exponentially weakly
    assert r.convergence["sigma_min"] < 1e-6
    with pytest.raises(ValueError, match="no single fixed point"):
        r.bulk_fixed_point()
    assert r.drift["zz"] < 1e-10  # every solution conserves the stresses


def test_eightfold_methods_agree_and_mesh_converges():
    """A cheap slab (d = 4, window m = -4..4): Newton and relaxation agree and the mesh
    converges at second order, but the window does not. Measured: two more weak levels
    change sigma_zz by 3.3e-2 (m = -16..4 by 9 %; the old check, two weak levels fewer,
    reported 3e-3 and the status "unique"), and the slab is all boundary layer, its bulk
    0.25 from every member."""
    top = {(0, 2): 1.0, (1, 2): 1.0}
    with pytest.warns(SelectionWarning, match="window not converged"):
        r = nonlinear_slab(EIGHT, 4.0, top, levels=(-4, 4))
    assert r.status == "window not converged" and not r.unique
    assert r.drift["zz"] < 1e-10 and r.drift["xz"] < 1e-10
    assert r.convergence["methods_difference"] < 1e-8  # Newton vs relaxation
    # mesh refinement: twice (in r.convergence) and half the spacing; second order
    # makes the two differences differ by a factor 4 (measured: 4.0)
    fine = nonlinear_slab(
        EIGHT, 4.0, top, levels=(-4, 4), h_min=0.025, h_max=0.25, check=False, relax_check=False
    )
    e_coarse = r.convergence["mesh_error_sigma_zz"]
    e_fine = abs(r.sigma_zz[0] - fine.sigma_zz[0]) / abs(fine.sigma_zz[0])
    assert 3 < e_coarse / e_fine < 5 and e_fine < 1e-4
    # window: the weak-end error is the change to the window two levels deeper, solved
    # here from scratch; the strong end carries nothing (top level share 2e-6)
    with pytest.warns(SelectionWarning, match="drifting"):
        deeper = nonlinear_slab(EIGHT, 4.0, top, levels=(-6, 4), check=False, relax_check=False)
    change = abs(deeper.sigma_zz[0] - r.sigma_zz[0]) / abs(r.sigma_zz[0])
    assert r.convergence["window_error_weak_sigma_zz"] == pytest.approx(change, rel=1e-8)
    assert change > 1e-2 and r.convergence["window_error_strong_sigma_zz"] < 1e-4
    assert not r.convergence["window_converged"]
    assert any("no homogeneous fixed point is approached" in m for m in r.messages)


def _needle(fp):
    star = fp.star
    g = np.zeros_like(fp.P)
    level = int(np.argmax((fp.P * fp.f).sum(axis=0)))
    g[0, level] = g[-1, level] = 0.5
    return g, float(np.sum(star.cos[:, None] ** 2 * g * fp.f))


def _response(fp, depth, levels, eps=1e-4):
    """d sigma_zz / d (injected force) of the nonlinear slab sitting on fp, central difference."""
    star = fp.star
    top = fp.P * (star.cos > 0)[:, None]
    bottom = fp.P * (star.cos < 0)[:, None]
    g, injected = _needle(fp)
    base = nonlinear_slab(star, depth, top, bottom, levels=levels, check=False, relax_check=False)
    assert base.status == "unique"
    assert np.max(np.abs(base.P - fp.P[None])) < 1e-10 * fp.P.max()  # it sits on fp
    kw = {"levels": levels, "check": False, "relax_check": False}
    plus = nonlinear_slab(star, depth, top + eps * g, bottom, **kw)
    minus = nonlinear_slab(star, depth, top - eps * g, bottom, **kw)
    return (plus.sigma_zz[0] - minus.sigma_zz[0]) / (2 * eps * injected), g


def _linear_transmitted(fp, g, depth):
    T = transport(fp)
    load = make_load(T, g)
    W = solve_wavenumbers(T, load, np.array([0.0]), np.array([depth]), depth)
    return W.sigma_zz[0, 0].real / load.injected_force[1]


def test_cross_check_sixfold_line():
    """Measured: 0.7499999998 (nonlinear) against 0.75000000000 (linear, k = 0)."""
    fp = fx.sixfold(2.0)
    slope, g = _response(fp, 20.0, None)
    linear = _linear_transmitted(fp, g, 20.0)
    assert linear == pytest.approx(sixfold_transmitted(2.0), abs=1e-6)  # deep: 1 - a^-2
    assert slope == pytest.approx(linear, abs=1e-8)


def test_cross_check_eightfold_family():
    """8-fold j = 1 member on its closed window m = -11..3. Measured: 0.8587947
    (nonlinear) against 0.8587952 (linear, k = 0), a difference of 4.4e-7 (the box
    scheme's mesh error; 5e-6 with the window m = -17..3 at d = 10)."""
    fp = closed_fixed_point(fx.anisotropic(2, 1, 10.0).windowed(1e-2))
    assert np.max(np.abs(rhs(fp.star, fp.P, closure="conservative"))) < 1e-12 * fp.P.max()
    levels = (int(fp.m[0]), int(fp.m[-1]))
    slope, g = _response(fp, 5.0, levels)
    linear = _linear_transmitted(fp, g, 5.0)
    assert 0 < linear < 1.5
    assert slope == pytest.approx(linear, abs=2e-6)


@pytest.mark.parametrize(
    "fp, expect",
    [
        (fx.isotropic(2, 10.0).windowed(1e-4), {"j": 0, "p": 10.0}),
        (fx.anisotropic(2, 1, 10.0).windowed(1e-4), {"j": 1, "p": 10.0, "x0": 1.0, "phase": 0}),
        (fx.anisotropic(2, 1, 10.0, phase=0.3, x0=0.5).windowed(1e-4), {"j": 1, "x0": 0.5}),
        (fx.anisotropic(2, 4, 3.0, x0=0.4).windowed(1e-4), {"j": 4, "p": 3.0, "x0": 0.4}),
    ],
)
def test_nearest_fit_recovers_family_members(fp, expect):
    fit = fit_fixed_points(fp.star, fp.m, fp.P[None])
    assert fit["distance"][0] < 1e-10
    for key, value in expect.items():
        assert fit[key][0] == pytest.approx(value, abs=1e-8)
    if "phase" not in expect and expect["j"] == 1:
        assert fit["phase"][0] == pytest.approx(0.3, abs=1e-8)


def test_sixfold_fit_recovers_a_and_theta0():
    fp = fx.sixfold(2.5, 0.2)
    fit = fit_fixed_points(fp.star, fp.m, fp.P[None])
    assert fit["a"][0] == pytest.approx(2.5, rel=1e-12)
    assert fit["theta0"][0] == pytest.approx(0.2, abs=1e-12) and fit["distance"][0] < 1e-14


def test_sixfold_absorbing_bottom_asymmetric_top():
    """Top P(-30deg) = 2, P(+30deg) = 3: the member whose downward densities are these,
    log P(+-30deg) = A cos(30deg -+ theta0), solved here by hand."""
    r = nonlinear_slab(SIX, 20.0, {0: 2.0, 1: 3.0}, check=False)
    c, s = (math.log(3) + math.log(2)) / (2 * math.cos(math.pi / 6)), math.log(1.5)
    A, theta0 = math.hypot(c, s), math.atan2(s, c)  # A cos(theta0), A sin(theta0)
    assert r.status == "unique" and r.convergence["methods_difference"] < 1e-8
    assert r.bulk["theta0"] == pytest.approx(theta0, abs=1e-9)
    assert r.bulk["a"] == pytest.approx(math.exp(A * math.cos(math.pi / 6)), rel=1e-9)
    assert r.sigma_zz[0] == pytest.approx(fx.sixfold(r.bulk["a"], theta0).stress().zz, rel=1e-9)


# --- the window of levels, transitions, drift ------------------------------------------


def test_default_window_grows_the_strong_end_to_the_deep_answer():
    """BC2 (loaded at m = 1) at d = 3 with window_tol = 0.05: the window starts at m_hi = 4,
    whose level carries 8 % of the level stress, and grows to m_hi = 5 (measured share
    1.3e-3); the answer is the deep window's (m_hi = 8) to 1e-6 (measured 1.7e-6), where
    m_hi = 4 was 2.3e-3 off at d = 4. No member is approached (distance 0.34)."""
    kw = {"window_tol": 0.05, "check": False, "relax_check": False}
    with pytest.warns(SelectionWarning, match="drifting"):
        r = nonlinear_slab(EIGHT, 3.0, fx.nonlinear.preset("BC2"), "mirror", **kw)
    assert (r.m[0], r.m[-1]) == (-8, 5) and r.convergence["window"] == (-8, 5)
    assert r.convergence["window_solves"] == 1 and r.convergence["strong_end_share"] < 0.05
    with pytest.warns(SelectionWarning, match="drifting"):
        deep = nonlinear_slab(
            EIGHT, 3.0, fx.nonlinear.preset("BC2"), "mirror", levels=(-8, 8), **kw
        )
    assert r.sigma_zz[0] == pytest.approx(deep.sigma_zz[0], rel=1e-5)
    assert level_share(EIGHT, deep.m, deep.P)[deep.m == 4][0] > 0.05  # the old m_hi = m* + 3
    # drifting: the bulk is 0.34 from the nearest member and still changes
    assert r.status == "drifting" and r.bulk["distance"] > NEAR_TOL
    with pytest.raises(ValueError, match=r"'drifting'.* beyond NEAR_TOL = 0.05"):
        r.bulk_fixed_point()


def test_window_check_flags_an_unconverged_strong_end():
    """A given window m = -8..3 for BC2 (loaded at m = 1): one more strong level changes
    sigma_zz by 4.1e-2 (measured), above window_tol = 1e-2; the weak end moves it 5.4e-3."""
    with pytest.warns(SelectionWarning, match="window not converged"):
        r = nonlinear_slab(
            EIGHT,
            4.0,
            fx.nonlinear.preset("BC2"),
            "mirror",
            levels=(-8, 3),
            window_tol=1e-2,
            relax_check=False,
        )
    c = r.convergence
    assert r.status == "window not converged" and not c["window_converged"]
    assert c["window_error_strong_sigma_zz"] > 1e-2 > c["window_error_weak_sigma_zz"] > 1e-3
    assert c["window_error_sigma_zz"] == c["window_error_strong_sigma_zz"]
    assert set(c["window_error_strong_bulk"]) == {"p", "x0"}
    assert "1 more strong level changes sigma_zz by 0.041" in r.messages[0]


@pytest.mark.parametrize("depth", [20.0, 50.0])
def test_algebraic_approach_is_unique_at_every_depth(depth):
    """Top {0: 1, 1: 3} over an absorbing bottom approaches a = 3, theta0 = pi/3 like 1/d:
    its halves differ by 0.0285 (d = 20) and 0.0107 (d = 50), which the old threshold 1e-2
    called a transition at d = 20 and 50 but not at 100 and 200. Their gap^2 / distance is
    1.08 and 1.06 at every depth (measured), below DRIFT_GAP^2 = 4."""
    r = nonlinear_slab(SIX, depth, {0: 1.0, 1: 3.0}, check=False, relax_check=False)
    assert r.status == "unique", r.messages
    assert r.bulk["a"] == pytest.approx(3.0, abs=2e-3)
    assert r.bulk["theta0"] == pytest.approx(math.pi / 3, abs=2e-3)
    half = r.z <= depth / 2
    far = np.argmin(np.where(half, np.inf, r.nearest["distance"]))
    gap = np.sum(np.abs(r.P[0] - r.P[far])) / np.sum(r.P[0])
    assert gap > 1e-2 if depth == 20.0 else gap > 5e-3  # the halves do differ


def test_mirror_plates_with_overlapping_layers_are_a_transition():
    """b = 1.5, d = 10: the pinned layer between a and its mirror image (gap^2 / distance
    30, measured) is still a transition."""
    with pytest.warns(SelectionWarning, match="transition"):
        r = nonlinear_slab(SIX, 10.0, {0: 1.5, 1: 1.5}, "mirror", check=False, relax_check=False)
    assert r.status == "transition" and "no single fixed point" in r.messages[-1]


def test_mesh_size_is_known_before_the_mesh_is_built():
    for args in [(100.0,), (400.0, 0.05, 1.0), (4.0,), (7.3, 0.05, 0.5, 3.0), (0.01,)]:
        assert mesh_nodes(*args) == slab_mesh(*args).size
    assert abs(mesh_nodes(50.0, 0.2, 0.2) - slab_mesh(50.0, 0.2, 0.2).size) <= 2
    with pytest.raises(ValueError, match=r"about 3\.58e\+09 nodes .* MAX_NODES = 100000"):
        slab_mesh(10.0, h_min=1e-9)


def _small_problem(depth: float = 6.0):
    """The 8-fold BC1-like slab on the window m = -4..6, one sub-network, and its start."""
    from fixedpoints.nonlinear.boxscheme import BoxProblem
    from fixedpoints.nonlinear.slab import _components, _plates, _start

    m = np.arange(-4, 7)
    plates = _plates(EIGHT, {(0, 5): 1.0, (1, 5): 1.0}, "mirror", m)
    chains = next(c for c in _components(EIGHT, m.size) if plates[0].ravel()[c].any())
    z = slab_mesh(depth, h_min=0.1, h_max=1.0)
    pr = BoxProblem(EIGHT, z, m.size, chains, plates[0], plates[1], plates[2])
    x0 = pr.pack(np.repeat(_start(EIGHT, m, plates[0]).P[None], z.size, axis=0))
    return pr, x0


def test_box_scheme_assembly_matches_the_direct_products():
    """The residual and the Jacobian on the fixed pattern equal ``D x - A F``, ``-H F`` and
    ``D - A J_F``, ``-H J_F`` built from the per-node Jacobians of
    :func:`fixedpoints.boltzmann.jacobian` (measured: equal to the last bit), and the
    Jacobian matches central differences of the residual; the colouring of the chains
    in ``_affine`` gives the same ``G`` as one perturbation a chain."""
    import scipy.sparse as sp

    from fixedpoints.nonlinear.boxscheme import _affine

    pr, x0 = _small_problem()
    x = x0 * np.random.default_rng(3).uniform(0.5, 1.5, x0.size)
    nodes, K = pr.z.size, pr.K
    P = pr.full(x)
    blocks = [jacobian(EIGHT, P[j], "conservative")[pr.chains][:, pr.chains] for j in range(nodes)]
    JF = sp.block_diag(blocks, format="csr")
    F = [rhs(EIGHT, P[j], closure="conservative").ravel()[pr.chains] for j in range(nodes)]
    F = np.concatenate(F)
    D, A, H, B = pr._linear
    top, bottom = pr._plates
    r_ref = np.concatenate([D @ x - A @ F, -(H @ F), B @ x - np.concatenate([top, bottom])])
    J_ref = sp.vstack([D - A @ JF, -(H @ JF), B], format="csr")[pr._order]
    J = pr.jacobian(x)
    scale = abs(J_ref).max()
    assert abs(J - J_ref).max() <= 1e-14 * scale
    assert np.max(np.abs(pr.residual(x) - r_ref[pr._order])) <= 1e-13 * np.abs(r_ref).max()
    e = 1e-6 * np.random.default_rng(4).standard_normal(x.size)
    central = (pr.residual(x + e) - pr.residual(x - e)) / 2
    assert np.max(np.abs(central - J @ e)) <= 1e-9 * np.max(np.abs(J @ e))
    # G by colouring against G one chain at a time (F is quadratic: exact either way)
    rows, cols, J0, G = _affine(EIGHT, 11, tuple(int(c) for c in pr.chains))
    for k in range(K):
        unit = np.zeros(EIGHT.n_dirs * 11)
        unit[pr.chains[k]] = 1.0
        Jk = jacobian(EIGHT, unit.reshape(EIGHT.n_dirs, 11), "conservative")
        assert np.array_equal(Jk[pr.chains][:, pr.chains].toarray()[rows, cols], J0 + G[:, k])


def test_factorisation_reuse_reaches_the_reference_solution():
    """Newton with its chord steps and the relaxation with its lagged matrices reach the
    solutions of the reference variants (a fresh LU every step) to the solves' residual:
    measured 2e-13 (Newton, 2 LUs against 4) and 3e-13 (relaxation, 5 LUs against 25) of
    the largest density."""
    from fixedpoints.nonlinear.boxscheme import newton, relax

    pr, x0 = _small_problem()
    xr_ref, info_ref = relax(pr, x0, reuse=False)
    xr, info = relax(pr, x0)
    assert info_ref.converged and info.converged
    assert info.factorisations < info_ref.factorisations == info_ref.iterations
    scale = np.max(np.abs(xr_ref))
    assert np.max(np.abs(xr - xr_ref)) <= 1e-9 * scale
    guess = 0.9 * xr_ref
    xn_ref, info_ref = newton(pr, guess, reuse=False)
    xn, info = newton(pr, guess)
    assert info_ref.converged and info.converged
    assert info.factorisations < info_ref.factorisations
    assert np.max(np.abs(xn - xn_ref)) <= 1e-9 * scale
    assert np.max(np.abs(xn - xr_ref)) <= 1e-9 * scale


def test_mirror_image_sub_network_gives_the_solved_answer(monkeypatch):
    """Under x-symmetric plates the two 8-fold sub-networks are mirror images: the default
    solves one and reflects it; solving both (the reflection switched off) gives the same
    densities to the solves' residual (measured 8e-16 of the largest density), stresses,
    checks (to 1e-14) and status, with twice the factorisations."""
    import fixedpoints.nonlinear.slab as slab
    from fixedpoints.nonlinear.slab import _components, _x_mirror

    q = _x_mirror(EIGHT, 9)
    one, two = _components(EIGHT, 9)
    assert np.array_equal(np.sort(q[one]), two) and np.array_equal(q[q], np.arange(q.size))
    assert _x_mirror(SIX, 1) is not None
    top = {(0, 2): 1.0, (1, 2): 1.0}
    kw = {"levels": (-4, 4), "check": True}
    with pytest.warns(SelectionWarning):
        fast = nonlinear_slab(EIGHT, 4.0, top, **kw)
    monkeypatch.setattr(slab, "_x_mirror", lambda star, M: None)
    with pytest.warns(SelectionWarning):
        both = nonlinear_slab(EIGHT, 4.0, top, **kw)
    assert np.max(np.abs(fast.P - both.P)) <= 1e-11 * np.max(both.P)
    assert fast.status == both.status
    assert fast.sigma_zz[0] == pytest.approx(both.sigma_zz[0], rel=1e-12)
    for key in ("mesh_error_sigma_zz", "window_error_weak_sigma_zz", "sigma_min"):
        assert fast.convergence[key] == pytest.approx(both.convergence[key], rel=1e-6)
    lus = fast.convergence["newton_factorisations"] + fast.convergence["relax_factorisations"]
    lus_both = both.convergence["newton_factorisations"] + both.convergence["relax_factorisations"]
    assert 2 * lus == lus_both


def test_relaxation_ending_elsewhere_is_caught(monkeypatch):
    """The relaxation runs on the mesh with twice the spacing and is compared with Newton's
    solution there: a relaxation that ends 1e-6 (relative) from it, above AGREE_TOL, makes
    the answer non-unique, and Newton from the relaxed state on the slab's own mesh is
    reported (here it returns to Newton's solution, so no alternative is kept)."""
    import fixedpoints.nonlinear.slab as slab
    from fixedpoints.nonlinear.boxscheme import relax

    args = (SIX, 20.0, {0: 2.0, 1: 2.0})
    honest = nonlinear_slab(*args, check=False)
    assert honest.status == "unique" and honest.convergence["methods_difference"] < 1e-11

    def elsewhere(problem, x0, *, tol):
        x, info = relax(problem, x0, tol=tol)
        return x * (1 + 1e-6), info

    monkeypatch.setattr(slab, "relax", elsewhere)
    with pytest.warns(SelectionWarning, match="Newton and relaxation reached different"):
        r = nonlinear_slab(*args, check=False)
    assert r.status == "non-unique" and not r.unique
    assert r.convergence["methods_difference"] == pytest.approx(1e-6, rel=1e-3)
    assert "ends on Newton's solution" in r.messages[-1] and not r.alternatives
    assert np.array_equal(r.P, honest.P)


def test_widened_weak_end_starts_shifted():
    """widen's guess for two more weak levels shifts the weak end's profiles down: on a
    cheap slab (d = 4, m = -10..4) its residual is 0.20 against 1.28 for the weakest
    level copied (measured), Newton from it takes one factorisation instead of two and
    reaches the same solution (measured 4e-14 apart); strong levels are added empty."""
    from fixedpoints.nonlinear import boxscheme
    from fixedpoints.nonlinear.slab import _components, _plates, _widen_plates
    from fixedpoints.nonlinear.window import widen

    top = {(0, 2): 1.0, (1, 2): 1.0}
    with pytest.warns(SelectionWarning, match="drifting"):
        r = nonlinear_slab(EIGHT, 4.0, top, "mirror", levels=(-10, 4), check=False)
    m, m_new = r.m, np.arange(r.m[0] - 2, r.m[-1] + 1)
    strong = widen(r.P, m, np.arange(m[0], m[-1] + 2))
    assert np.array_equal(strong[:, :, :-1], r.P) and not strong[:, :, -1].any()
    plates = _widen_plates(_plates(EIGHT, top, "mirror", m), m, m_new)
    chains = next(c for c in _components(EIGHT, m_new.size) if plates[0].ravel()[c].any())
    pr = boxscheme.BoxProblem(EIGHT, r.z, m_new.size, chains, *plates)
    copied = np.concatenate([r.P[:, :, :1], r.P[:, :, :1], r.P], axis=2)
    solved = []
    for guess in (copied, widen(r.P, m, m_new)):
        x0 = pr.pack(guess)
        x, info = boxscheme.newton(pr, x0)
        assert info.converged
        solved.append((np.max(np.abs(pr.residual(x0))) / pr.scale, info.factorisations, x))
    (res_copy, lus_copy, x_copy), (res_shift, lus_shift, x_shift) = solved
    assert res_shift < 0.2 * res_copy and lus_shift < lus_copy
    assert np.max(np.abs(x_shift - x_copy)) <= 1e-11 * np.max(x_copy)


def test_failed_continuation_is_rescued_by_the_relaxation_on_the_slabs_mesh(monkeypatch):
    """Where Newton's continuation fails, the relaxation is the solver: it runs on the
    slab's own mesh (not the check's coarse one) and Newton restarts from its state, so
    the answer is that of a continuation that had not failed (measured 2.3e-13 apart; the
    restarted Newton stops at once on the relaxed state: methods_difference 0)."""
    import fixedpoints.nonlinear.slab as slab
    from fixedpoints.nonlinear.boxscheme import SolveInfo

    args = (SIX, 20.0, {0: 2.0, 1: 2.0})
    honest = nonlinear_slab(*args, check=False)

    def stalled(problem_at, star, m, top, bottom, depth, mesh, tol, tell):
        z = slab_mesh(depth, **mesh)
        return np.zeros((z.size, star.n_dirs, m.size)), z, SolveInfo(False, 0, 1.0, "stalled")

    monkeypatch.setattr(slab, "_continue", stalled)
    r = nonlinear_slab(*args, check=False)
    assert r.status == "unique" and "Newton restarted from the relaxed solution" in r.messages[0]
    assert r.convergence["relax_factorisations"] > 0
    assert r.convergence["methods_difference"] < 1e-11
    assert np.max(np.abs(r.P - honest.P)) <= 1e-11 * np.max(honest.P)
