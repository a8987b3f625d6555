"""Plane elasticity through the slab engine: closed forms, deep-slab limits, k = 0, bad input.

Also: the elastic slab goes through the force chains' wavenumber solve and FFT, and the
half-plane path of that solve.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad

import fixedpoints as fx
from fixedpoints.linear import transport
from response.bvp.loads import make_load
from response.bvp.slab import solve_slab
from response.bvp.wavenumbers import solve_wavenumbers
from response.kernels.elastic import (
    ElasticKernel,
    ElasticOperator,
    IsotropicElastic,
    OrthotropicElastic,
    characteristic_roots,
    elastic_fourier,
    elastic_kernel,
    flamant,
    half_plane_kernel,
    system_matrix,
)

ISO = IsotropicElastic(0.3)
#: Mildly anisotropic, 2 s12 + s66 > 2 sqrt(s11 s22): mu = i beta_1, i beta_2.
MILD = OrthotropicElastic(1.0, 0.6, -0.3, 3.0)
#: Strongly anisotropic, 2 s12 + s66 < 0: mu = +-a + i b with b < a (two peaks).
STRONG = OrthotropicElastic(1.0, 1.5, -1.0, 0.3)
COMPONENTS = ("sigma_zz", "sigma_xz", "sigma_xx")


def _errors(kernel, reference) -> dict[str, float]:
    """Largest error of each component over the whole grid, relative to the peak of sigma_zz."""
    peak = np.abs(reference.sigma_zz).max(axis=1, keepdims=True)
    return {
        c: float(np.max(np.abs(getattr(kernel, c) - getattr(reference, c)) / peak))
        for c in COMPONENTS
    }


def _periodic_flamant(x: np.ndarray, z: np.ndarray, period: float):
    """Flamant summed over a row of unit forces at x = n L, in closed form.

    ``S = sum_n 1/((x - nL)^2 + z^2) = (pi/(L z)) sinh a / (cosh a - cos b)``,
    ``a = 2 pi z/L``, ``b = 2 pi x/L``; then ``sum 1/r^4 = -S_z/(2z)``,
    ``sum x_n/r^4 = -S_x/2`` and ``sum x_n^2/r^4 = S + z S_z/2``.
    """
    X, Z = x[None, :], z[:, None]
    w = 2 * np.pi / period
    a, b = w * Z, w * X
    q = np.cosh(a) - np.cos(b)
    G = np.sinh(a) / q
    S = np.pi / (period * Z) * G
    S_z = -S / Z + np.pi / (period * Z) * w * (1 - np.cosh(a) * np.cos(b)) / q**2
    S_x = -np.pi / (period * Z) * w * np.sinh(a) * np.sin(b) / q**2
    return ElasticKernel(
        x,
        z,
        -(Z**2) / np.pi * S_z,
        -(Z**2) / np.pi * S_x,
        2 * Z / np.pi * (S + Z * S_z / 2),
    )


def _half_plane_fourier(material, k: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, ...]:
    """Closed-form amplitudes (sigma_zz, sigma_xz, sigma_xx) for distinct roots."""
    p = -1j * characteristic_roots(material)
    K, Z = np.abs(k)[:, None], z[None, :]
    e1, e2 = np.exp(-p[0] * K * Z), np.exp(-p[1] * K * Z)
    g, dp = p[0] * p[1], p[1] - p[0]
    zz = (p[1] * e1 - p[0] * e2) / dp
    xz = 1j * np.sign(k)[:, None] * g * (e2 - e1) / dp
    xx = g * (p[1] * e2 - p[0] * e1) / dp
    return zz, xz, xx


# --- materials and the system matrix -------------------------------------------------


def test_isotropic_compliances_and_plane_strain_reduction():
    nu = 0.3
    st = IsotropicElastic(nu, "stress", E=2.0).compliance
    assert (st.s11, st.s22, st.s12, st.s66) == pytest.approx((0.5, 0.5, -0.15, 1.3))
    sn = IsotropicElastic(nu, "strain").compliance
    red = OrthotropicElastic.plane_strain(1.0, 1.0, 1.0, -nu, -nu, -nu, 2 * (1 + nu))
    assert (red.s11, red.s22, red.s12, red.s66) == pytest.approx(
        (sn.s11, sn.s22, sn.s12, sn.s66), rel=1e-14
    )


def test_characteristic_roots():
    assert np.allclose(characteristic_roots(ISO), [1j, 1j])
    mild = characteristic_roots(MILD)
    assert np.allclose(mild.real, 0) and np.all(mild.imag > 0)
    assert mild[0] != pytest.approx(mild[1])
    a, b = characteristic_roots(STRONG)[1].real, characteristic_roots(STRONG)[1].imag
    assert np.allclose(characteristic_roots(STRONG), [-a + 1j * b, a + 1j * b]) and a > b > 0
    for m in (MILD, STRONG):
        mu = characteristic_roots(m)
        assert np.allclose(m.s11 * mu**4 + (2 * m.s12 + m.s66) * mu**2 + m.s22, 0, atol=1e-13)


@pytest.mark.parametrize("material", [MILD, STRONG, ISO])
def test_system_matrix_eigenvalues_are_i_k_mu(material):
    mu = characteristic_roots(material)
    for k in (0.7, -2.5):
        lam = np.linalg.eigvals(system_matrix(material, k))
        expected = 1j * k * np.concatenate([mu, -mu])
        gap = np.abs(lam[:, None] - expected[None, :])
        assert gap.min(axis=0).max() < 1e-7 * abs(k) and gap.min(axis=1).max() < 1e-7 * abs(k)
    assert np.allclose(np.linalg.matrix_power(system_matrix(material, 0.0), 2), 0)


# --- Fourier amplitudes: closed form, k = 0, rigid bottom -----------------------------


@pytest.mark.parametrize("material", [MILD, STRONG])
def test_half_plane_amplitudes_match_closed_form(material):
    k = np.array([-3.0, -0.4, 0.05, 1.0, 6.0])
    z = np.array([0.0, 0.3, 1.0, 4.0])
    f = elastic_fourier(material, k, np.inf, z)
    zz, xz, xx = _half_plane_fourier(material, k, z)
    assert np.abs(f.u[..., 3] - zz).max() < 1e-12
    assert np.abs(f.u[..., 2] - xz).max() < 1e-12
    assert np.abs(f.sigma_xx - xx).max() < 1e-12
    assert f.residual_bc < 1e-12 and f.residual_ode < 1e-12


def test_isotropic_half_plane_amplitudes():
    """Jordan-block case: (1 + kz) e^{-kz}, -i sgn(k) kz e^{-kz}, (1 - kz) e^{-kz}."""
    k = np.array([-2.0, -0.5, 0.3, 1.0, 4.0])
    z = np.array([0.0, 0.2, 1.0, 3.0])
    f = elastic_fourier(ISO, k, np.inf, z)
    kz = np.abs(k)[:, None] * z[None, :]
    assert np.abs(f.u[..., 3] - (1 + kz) * np.exp(-kz)).max() < 1e-10
    assert np.abs(f.u[..., 2] + 1j * np.sign(k)[:, None] * kz * np.exp(-kz)).max() < 1e-10
    assert np.abs(f.sigma_xx - (1 - kz) * np.exp(-kz)).max() < 1e-10


@pytest.mark.parametrize("material", [ISO, STRONG, IsotropicElastic(-0.5, "stress")])
def test_k0_mode_is_the_limit_of_small_k(material):
    m = material.compliance if isinstance(material, IsotropicElastic) else material
    depth = 10.0
    z = np.array([0.0, 1.0, 5.0, 10.0])
    f = elastic_fourier(material, np.array([0.0, 1e-7, -1e-7]), depth, z)
    assert np.allclose(f.u[0, :, 3], 1) and np.allclose(f.u[0, :, 2], 0)
    assert np.allclose(f.sigma_xx[0], -m.s12 / m.s11)
    assert np.allclose(f.u[0, :, 1], (m.s11 * m.s22 - m.s12**2) / m.s11 * (depth - z))
    for i in (1, 2):
        assert np.abs(f.u[i] - f.u[0]).max() < 1e-5 * np.abs(f.u[0]).max()
        assert np.abs(f.sigma_xx[i] - f.sigma_xx[0]).max() < 1e-5
    # half-plane: amplitudes depend on |k| z; k -> 0 is the surface value sqrt(s22/s11)
    h = elastic_fourier(material, np.array([0.0, 1e-9, 0.5, 3.0]), np.inf, np.array([0.0, 1.0]))
    assert np.allclose(h.sigma_xx[:, 0], np.sqrt(m.s22 / m.s11), atol=1e-12)
    assert np.allclose(h.sigma_xx[1], h.sigma_xx[0], atol=1e-8)
    assert np.all(np.isnan(h.u[0, :, :2]))


def test_rigid_bottom_holds_and_force_balance():
    depth = 3.0
    z = np.linspace(0, depth, 7)
    f = elastic_fourier(STRONG, np.array([0.2, 1.0, -4.0, 30.0]), depth, z)
    assert np.abs(f.u[:, -1, :2]).max() < 1e-12
    K = elastic_kernel(STRONG, depth, z[1:], period=60.0, n_x=2048)
    h = K.x[1] - K.x[0]
    assert np.allclose(K.sigma_zz.sum(axis=1) * h, 1.0, atol=1e-12)
    assert np.allclose(K.sigma_xx.sum(axis=1) * h, -STRONG.s12 / STRONG.s11, atol=1e-12)
    assert np.abs(K.sigma_xz.sum(axis=1) * h).max() < 1e-12


def test_young_modulus_drops_out_of_stresses():
    z = np.array([0.5, 2.0])
    k = np.array([0.0, 0.3, 2.0])
    a = elastic_fourier(IsotropicElastic(0.25, E=1.0), k, 2.0, z)
    b = elastic_fourier(IsotropicElastic(0.25, E=7.0), k, 2.0, z)
    assert np.allclose(a.u[..., 2:], b.u[..., 2:], atol=1e-13)
    assert np.allclose(a.sigma_xx, b.sigma_xx, atol=1e-13)
    assert np.allclose(a.u[..., :2], 7.0 * b.u[..., :2], atol=1e-12)


# --- closed forms in x ---------------------------------------------------------------


def test_closed_forms_flamant_limit_and_resultants():
    x = np.linspace(-5, 5, 41)
    z = np.array([0.5, 2.0])
    for nu, plane in ((0.3, "strain"), (-0.4, "stress")):
        assert _errors(half_plane_kernel(IsotropicElastic(nu, plane), x, z), flamant(x, z)) == (
            pytest.approx(dict.fromkeys(COMPONENTS, 0.0), abs=1e-15)
        )
    for m in (MILD, STRONG, ISO.compliance):

        def at(c, x, z=1.3, m=m):
            return float(getattr(half_plane_kernel(m, [x], [z]), c)[0, 0])

        assert quad(lambda x: at("sigma_zz", x), -np.inf, np.inf)[0] == pytest.approx(1, 1e-9)
        assert quad(lambda x: at("sigma_xx", x), -np.inf, np.inf)[0] == pytest.approx(
            np.sqrt(m.s22 / m.s11), 1e-9
        )
        # equilibrium d_x s_xx + d_z s_xz = 0, d_x s_xz + d_z s_zz = 0 (central differences)
        e = 1e-5
        for x0 in (-0.7, 0.2, 1.9):
            dxx = (at("sigma_xx", x0 + e) - at("sigma_xx", x0 - e)) / (2 * e)
            dzxz = (at("sigma_xz", x0, 1.3 + e) - at("sigma_xz", x0, 1.3 - e)) / (2 * e)
            dxxz = (at("sigma_xz", x0 + e) - at("sigma_xz", x0 - e)) / (2 * e)
            dzzz = (at("sigma_zz", x0, 1.3 + e) - at("sigma_zz", x0, 1.3 - e)) / (2 * e)
            assert abs(dxx + dzxz) < 1e-7 and abs(dxxz + dzzz) < 1e-7


# --- kernels by FFT against the closed forms --------------------------------------------


def test_half_plane_kernel_equals_periodic_flamant():
    """Engine vs the exact row-of-forces sum on a small grid: only the k-truncation is left."""
    z = np.array([1.0, 2.0])
    K = elastic_kernel(ISO, np.inf, z, period=32.0, n_x=256)
    assert max(_errors(K, _periodic_flamant(K.x, z, 32.0)).values()) < 1e-9


def test_deep_slab_limit_matches_flamant():
    """Half-plane (depth = inf) against Flamant itself to 1e-6 of the peak.

    Grid for z = 1: h = z/6 keeps the k-truncation at (K/2) e^{-K} ~ 6e-8
    (K = pi z/h); L = 4096 z keeps the periodic images (algebraic: worst for
    sigma_xx, ~5.9 (z/L)^2 ~ 3.5e-7 of the sigma_zz peak, at x = +-L/2) below 1e-6.
    """
    z = np.array([1.0])
    L, n_x = 4096.0, 24576
    K = elastic_kernel(ISO, np.inf, z, period=L, n_x=n_x)
    err = _errors(K, flamant(K.x, z))
    assert max(err.values()) < 1e-6, err
    images = _errors(_periodic_flamant(K.x, z, L), flamant(K.x, z))
    assert images["sigma_xx"] == pytest.approx(err["sigma_xx"], rel=0.2)


def test_rigid_deep_slab_tends_to_flamant():
    """A rough rigid base at d >> z: sigma_zz within 1e-6 of Flamant at d = 150 z.

    The base is felt at z << d as a smooth field of size F/d that the free top
    reduces to O(z/d) in sigma_xx, O((z/d)^2) in sigma_xz and O((z/d)^3) in
    sigma_zz (relative to the peak 2F/(pi z)): a physical difference, checked
    here through its order in d, not a numerical one.
    """
    z = np.array([1.0])
    err = {}
    for d in (75.0, 150.0):
        K = elastic_kernel(ISO, d, z, period=10 * d, n_x=int(60 * d))
        err[d] = _errors(K, flamant(K.x, z))
    assert err[150.0]["sigma_zz"] < 1e-6, err
    ratio = {c: err[75.0][c] / err[150.0][c] for c in COMPONENTS}
    assert ratio["sigma_zz"] > 5.0
    assert ratio["sigma_xz"] == pytest.approx(4.0, rel=0.1)
    assert ratio["sigma_xx"] == pytest.approx(2.0, rel=0.1)


@pytest.mark.parametrize("material", [MILD, STRONG])
def test_orthotropic_half_plane_kernel_matches_lekhnitskii(material):
    z = np.array([1.0])
    p_min = float(characteristic_roots(material).imag.min())
    L = 8192.0
    n_x = int(np.ceil(6 * L / p_min))
    K = elastic_kernel(material, np.inf, z, period=L, n_x=n_x)
    exact = half_plane_kernel(material, K.x, z)
    err = _errors(K, exact)
    assert max(err.values()) < 1e-6, err
    for c in COMPONENTS:  # also relative to each component's own peak
        own = np.abs(getattr(K, c) - getattr(exact, c)).max() / np.abs(getattr(exact, c)).max()
        assert own < 1e-6, (c, own)


def test_strong_anisotropy_gives_two_peaks():
    z = np.array([1.0])

    def peaks(material, period=128.0, n_x=2048):
        K = elastic_kernel(material, np.inf, z, period=period, n_x=n_x)
        s = K.sigma_zz[0]
        i = np.flatnonzero((s[1:-1] > s[:-2]) & (s[1:-1] > s[2:])) + 1
        return K.x[i[s[i] > 0.01 * s.max()]]

    assert np.allclose(peaks(ISO, 32.0, 512), [0.0])
    assert np.allclose(peaks(MILD), [0.0])
    mu = characteristic_roots(STRONG)
    a, b = abs(mu[0].real), mu[0].imag
    x_peak = z[0] * np.sqrt(a**2 - b**2)
    found = peaks(STRONG)
    assert found.size == 2
    assert np.allclose(found, [-x_peak, x_peak], atol=128.0 / 2048)


# --- bad input ---------------------------------------------------------------------


@pytest.mark.parametrize(
    ("make", "name"),
    [
        (lambda: IsotropicElastic(0.5), "nu"),
        (lambda: IsotropicElastic(-1.0), "nu"),
        (lambda: IsotropicElastic(0.7, "stress"), "nu"),
        (lambda: IsotropicElastic(0.3, "shell"), "plane"),
        (lambda: IsotropicElastic(0.3, E=-1.0), "E"),
        (lambda: OrthotropicElastic(-1.0, 1.0, 0.0, 1.0), "s11"),
        (lambda: OrthotropicElastic(1.0, 0.0, 0.0, 1.0), "s22"),
        (lambda: OrthotropicElastic(1.0, 1.0, 0.0, -1.0), "s66"),
        (lambda: OrthotropicElastic(1.0, 1.0, 1.0, 1.0), "s12"),
        (lambda: OrthotropicElastic(1.0, 1.0, np.nan, 1.0), "s12"),
        (lambda: OrthotropicElastic.plane_strain(1, 1, 1, 0.9, 0.9, -0.9, 1), "compliance"),
        (lambda: elastic_fourier(ISO, [1.0], -1.0, [0.0]), "depth"),
        (lambda: elastic_fourier(ISO, [1.0], 2.0, [3.0]), "z"),
        (lambda: elastic_fourier(ISO, [np.nan], 2.0, [1.0]), "k"),
        (lambda: elastic_fourier(ISO, [1.0], 2.0, [1.0], bottom="infinite"), "bottom"),
        (lambda: elastic_fourier(ISO, [1.0], np.inf, [1.0], bottom="rigid"), "bottom"),
        (lambda: elastic_kernel(ISO, -2.0, [1.0], period=10.0, n_x=64), "depth"),
        (lambda: elastic_kernel(ISO, 2.0, [1.0], period=0.0, n_x=64), "period"),
        (lambda: elastic_kernel(ISO, 2.0, [1.0], period=10.0, n_x=1), "n_x"),
        (lambda: flamant([0.0], [0.0]), "z"),
    ],
)
def test_bad_input_names_the_parameter(make, name):
    with pytest.raises(ValueError, match=name):
        make()


def test_material_type_is_checked():
    with pytest.raises(TypeError, match="material"):
        system_matrix("steel", 1.0)


# --- one pipeline: the wavenumber solve and the FFT of the force chains ------------------


def test_elastic_fourier_goes_through_solve_wavenumbers(monkeypatch):
    """Every k != 0 is solved by solve_wavenumbers on an ElasticOperator: a rigid slab at each
    |k| below the bottom cut, a half-plane (and the rigid slab above the cut) once at |k| = 1
    on the depths |k| z."""
    import response.kernels.elastic as el

    calls = []

    def spy(T, load, k, z, depth, **kw):
        calls.append((T, np.array(k), np.array(z), depth))
        return solve_wavenumbers(T, load, k, z, depth, **kw)

    monkeypatch.setattr(el, "solve_wavenumbers", spy)
    k = np.array([-2.0, 0.0, 0.5, 3.0])
    z = np.array([0.0, 1.0])
    for depth in (2.0, np.inf):
        el.elastic_fourier(MILD, k, depth, z)
    assert all(type(T) is ElasticOperator for T, *_ in calls)
    assert [T.bottom for T, *_ in calls] == ["rigid", "infinite"]
    np.testing.assert_array_equal(calls[0][1], [2.0, 0.5, 3.0])  # |k| d p_min < 50
    np.testing.assert_array_equal(calls[1][1], [1.0])
    np.testing.assert_array_equal(calls[1][2], np.outer([2.0, 0.5, 3.0], z).ravel())
    assert calls[1][3] == np.inf


@pytest.mark.parametrize("material", [MILD, STRONG, ISO])
def test_elastic_operator_members(material):
    op = ElasticOperator(material)
    m = material.compliance if isinstance(material, IsotropicElastic) else material
    k = np.array([-1.5, 0.2, 3.0])
    M = op.matrices(k)
    assert M.shape == (3, 4, 4) and op.hh_solve(k) is None and op.size == 4
    c = np.sqrt(m.s11 * m.s66)
    for i, kk in enumerate(k):  # D^-1 A D with D = diag(c/|k|, c/|k|, 1, 1)
        d = np.array([c / abs(kk), c / abs(kk), 1.0, 1.0])
        np.testing.assert_allclose(M[i], system_matrix(material, kk) * d / d[:, None], rtol=1e-15)
    np.testing.assert_array_equal(op.matrices(k, np.array([2, 3])), M[:, 2:, 2:])
    # weights: stresses and displacements of the scaled u, for a random physical u
    rng = np.random.default_rng(1)
    U = rng.normal(size=(3, 4)) + 1j * rng.normal(size=(3, 4))
    scaled = U.copy()
    scaled[:, :2] *= (np.abs(k) / c)[:, None]
    out = (op.weights(k) @ scaled[:, :, None])[..., 0]
    sxx = -(1j * k * U[:, 0] + m.s12 * U[:, 3]) / m.s11
    np.testing.assert_allclose(out, np.stack([U[:, 3], U[:, 2], sxx, U[:, 0], U[:, 1]], 1))
    (block,) = op.blocks
    np.testing.assert_array_equal(block.top, [2, 3])
    np.testing.assert_array_equal(block.bottom, op.up)
    np.testing.assert_array_equal(op.up, [0, 1])
    assert ElasticOperator(material, "infinite").up.size == 0
    assert ElasticOperator(material, "infinite").blocks[0].bottom.size == 0
    with pytest.raises(ValueError, match="k"):
        op.matrices(np.array([0.0, 1.0]))
    with pytest.raises(ValueError, match="bottom"):
        ElasticOperator(material, "soft")


@pytest.mark.parametrize("n_x", [64, 63])
def test_kernel_fft_centring_matches_the_direct_sum(n_x):
    """irfft with the centring phase = (1/L) sum_m sigma_hat e^{i k_m x_j}, even and odd n_x.

    Measured: 9e-16 of the sigma_zz peak (imaginary part of the direct sum: 6e-17).
    """
    z, L = np.array([0.4, 1.5]), 12.0
    K = elastic_kernel(STRONG, 3.0, z, period=L, n_x=n_x)
    m = np.arange(-(n_x // 2), n_x // 2 + 1)
    f = elastic_fourier(STRONG, 2 * np.pi / L * m, 3.0, z)
    if n_x % 2 == 0:  # the Nyquist term counts once, as its real part (irfft)
        f.u[[0, -1]] *= 0.5
        f.sigma_xx[[0, -1]] *= 0.5
    E = np.exp(1j * 2 * np.pi / L * m[None, :] * K.x[:, None]) / L
    assert np.allclose(K.x[n_x // 2], 0.0) and K.x.size == n_x
    for c, s in (("sigma_zz", f.u[..., 3]), ("sigma_xz", f.u[..., 2]), ("sigma_xx", f.sigma_xx)):
        direct = (E @ s).T
        assert np.abs(direct.imag).max() < 1e-15
        err = np.abs(getattr(K, c) - direct.real).max() / np.abs(K.sigma_zz).max()
        assert err < 1e-14, (c, err)


def test_half_plane_solve_wavenumbers_matches_solve_slab_for_force_chains():
    """depth = inf on a force-chain operator: the eig path agrees with solve_slab.

    Measured: 5e-14 relative (6-fold a = 2, uniform-in-k grid to k = 2.5).
    """
    T = transport(fx.sixfold(2.0))
    ld = make_load(T, "needle", w0=1.0)
    k = 2 * np.pi / 400 * np.arange(160)
    z = np.array([0.0, 0.3, 1.0, 4.0, 17.0, 50.0])
    fast = solve_wavenumbers(T, ld, k, z, np.inf)
    assert np.all(fast.methods == "eig")
    assert fast.residual_bc.max() < 1e-14 and fast.residual_ode.max() < 1e-12
    ref = np.zeros((3, k.size, z.size), dtype=complex)
    for i, kk in enumerate(k):
        M, u = T.matrix(kk), np.zeros((z.size, T.size), dtype=complex)
        for b in T.blocks:
            g = ld.footprint(kk) * ld.g[b.g_index]
            u[:, b.pos] = solve_slab(M[np.ix_(b.pos, b.pos)], np.inf, z, top=b.top, g_top=g).u
        ref[:, i] = T.stress_weights @ (T.rebuild(kk, u.T) if T.horizontal.size else u.T)
    for j, name in enumerate(COMPONENTS):
        got = getattr(fast, name)
        assert np.abs(got - ref[j]).max() < 1e-12 * np.abs(ref[j]).max(), name
    with pytest.raises(ValueError, match="g_bottom"):
        solve_wavenumbers(T, ld, k, z, np.inf, g_bottom=np.zeros(T.up.size))
    with pytest.raises(ValueError, match="depth"):
        solve_wavenumbers(T, ld, k, z, 0.0)
