"""Bad input to the public API, by class: type, finiteness, range, consistency, size,
numerical trouble.

Every case names the parameter in the message it expects (docs/tolerances.rst, "What is
checked"). The classes are separate test functions so that ``pytest --collect-only -q``
counts the cases per class. The calls are refused before any slab is solved, except in
the numerical-trouble class, whose cases compute small kernels; the size class checks
that nothing is solved before its refusal.
"""

from __future__ import annotations

import math
import os
import warnings

import numpy as np
import pytest

import fixedpoints as fx
import response.kernels.build as build_mod
import response.kernels.memory as memory_mod
import response.kernels.spectra as spectra_mod
import response.modes.windows as windows_mod
import response.sweeps.runner as runner_mod
from fixedpoints import validate
from fixedpoints.linear import transport
from response import (
    IsotropicElastic,
    KernelWarning,
    NoTransmissionError,
    OrthotropicElastic,
    PerDepthGrid,
    SlowModeWarning,
    UniformGrid,
    analyse_peaks,
    elastic_kernel,
    find_peaks_at_depth,
    fit_linear,
    fit_power_law,
    flamant,
    half_plane_kernel,
    kernel,
    make_load,
    slow_modes,
    solve_slab,
    solve_wavenumbers,
    spectrum,
    sweep,
    track_peaks,
    window_changes,
)
from response.bvp.loads import MAX_LOAD
from response.cli.commands import main
from response.kernels.build import MAX_KERNEL_ORDER
from response.kernels.memory import subnetwork_order
from response.kernels.planning import MAX_GRID_POINTS, MAX_X_POINTS
from response.modes.closedforms import sixfold_diffusion, sixfold_speed, sixfold_transmitted
from response.modes.slow import MAX_SLOW_ORDER

FP6 = fx.sixfold(2.0)
FP8 = fx.anisotropic(2, 1, 10.0, tol=1e-4)
T6 = transport(FP6)
T8 = transport(FP8)
ISO = IsotropicElastic(0.3)
X = np.linspace(-10.0, 10.0, 81)
Z = np.array([1.0, 2.0, 3.0])
SIGMA = np.exp(-0.5 * (X[None, :] / Z[:, None]) ** 2)
ZF, YF = np.array([1.0, 2.0, 4.0, 8.0]), np.array([1.0, 1.5, 2.1, 2.9])


@pytest.fixture(scope="module")
def k6():
    """A cheap 6-fold kernel (0.1 s) for the checks that take one."""
    return kernel(FP6, 10.0, z=[5.0, 10.0])


def _call(case, k6):
    return case(k6) if case.__code__.co_argcount else case()


TYPE = {
    "sixfold a str": lambda: fx.sixfold("2"),
    "sixfold a bool": lambda: fx.sixfold(True),
    "sixfold a None": lambda: fx.sixfold(None),
    "sixfold theta0 str": lambda: fx.sixfold(2.0, "0"),
    "isotropic N float": lambda: fx.isotropic(2.0, 10.0),
    "isotropic N bool": lambda: fx.isotropic(True, 10.0),
    "isotropic p str": lambda: fx.isotropic(2, "10"),
    "isotropic s float": lambda: fx.isotropic(3, 10.0, s=1.0),
    "isotropic tol str": lambda: fx.isotropic(2, 10.0, tol="1e-4"),
    "anisotropic j float": lambda: fx.anisotropic(2, 1.0, 10.0),
    "anisotropic symmetric int": lambda: fx.anisotropic(2, 1, 10.0, symmetric=1),
    "anisotropic q0 str": lambda: fx.anisotropic(2, 1, 10.0, q0="1"),
    "anisotropic x0 None": lambda: fx.anisotropic(2, 1, 10.0, x0=None),
    "anisotropic phase list": lambda: fx.anisotropic(2, 1, 10.0, phase=[0.1]),
    "zeta N float": lambda: fx.zeta(2.0, 1),
    "eigenvector star": lambda: fx.eigenvector("star", 1, 0.0),
    "with_window m_lo float": lambda: FP8.with_window(-3.0, 2),
    "windowed tol str": lambda: FP8.windowed("1e-4"),
    "density m str": lambda: FP8.density("0"),
    "normal_form fp": lambda: fx.normal_form("fp"),
    "transport fp": lambda: fx.transport(None),
    "neutral_manifold fp": lambda: fx.neutral_manifold(None),
    "neutral_manifold rtol str": lambda: fx.neutral_manifold(FP6, rtol="1e-10"),
    "contact_forces fp": lambda: fx.contact_forces(None),
    "tail_exponent cf": lambda: fx.tail_exponent(None),
    "peak_level fp": lambda: fx.peak_level(None),
    "rhs star": lambda: fx.rhs(None, FP6.P),
    "rhs P str": lambda: fx.rhs(FP6.star, "P"),
    "kernel fixed_point None": lambda: kernel(None, 10.0),
    "kernel depth None": lambda: kernel(FP6, None),
    "kernel depth str": lambda: kernel(FP6, "10"),
    "kernel depth bool": lambda: kernel(FP6, True),
    "kernel z str": lambda: kernel(FP6, 10.0, z="5"),
    "kernel z complex": lambda: kernel(FP6, 10.0, z=[5 + 1j]),
    "kernel tol bool": lambda: kernel(FP6, 10.0, tol=True),
    "kernel tol str": lambda: kernel(FP6, 10.0, tol="1e-4"),
    "kernel w0 str": lambda: kernel(FP6, 10.0, w0="1"),
    "kernel level float": lambda: kernel(FP6, 10.0, level=0.0),
    "kernel angle str": lambda: kernel(FP6, 10.0, load="tilted", angle="0.1"),
    "kernel grid str": lambda: kernel(FP6, 10.0, grid="uniform"),
    "kernel progress int": lambda: kernel(FP6, 10.0, progress=1),
    "kernel workers float": lambda: kernel(FP6, 10.0, workers=1.5),
    "kernel rtol str": lambda: kernel(FP6, 10.0, rtol="1e-4"),
    "kernel check_window str": lambda: kernel(FP6, 10.0, check_window="yes"),
    "kernel normalise int": lambda: kernel(FP6, 10.0, normalise=0),
    "kernel g_bottom str": lambda: kernel(FP6, 10.0, g_bottom="0"),
    "kernel load None": lambda: kernel(FP6, 10.0, load=None),
    "kernel load bool array": lambda: kernel(FP6, 10.0, load=[True, False]),
    "kernel z bool among ints": lambda: kernel(FP6, 10.0, z=[True, 5]),
    "kernel z bool among floats": lambda: kernel(FP6, 10.0, z=[5.0, np.True_]),
    "kernel load bool among floats": lambda: kernel(FP6, 10.0, load=[1.0, True]),
    "make_load T": lambda: make_load("T"),
    "make_load w0 str": lambda: make_load(T6, w0="1"),
    "UniformGrid dx str": lambda: UniformGrid(dx="1"),
    "UniformGrid period bool": lambda: UniformGrid(period=True),
    "UniformGrid max_doublings float": lambda: UniformGrid(max_doublings=1.5),
    "PerDepthGrid tol str": lambda: PerDepthGrid("1e-4"),
    "slow_modes fixed_point": lambda: slow_modes(None),
    "slow_modes k_max str": lambda: slow_modes(FP6, k_max="1"),
    "slow_modes n_k float": lambda: slow_modes(FP6, n_k=14.0),
    "slow_modes extend float": lambda: slow_modes(FP8, extend=1.5),
    "spectrum fixed_point": lambda: spectrum(None, 0.1),
    "spectrum k str": lambda: spectrum(FP6, "0.1"),
    "window_changes kernel": lambda: window_changes(None, 1e-2, weak_levels=2),
    "window_changes weak_levels str": lambda k6: window_changes(k6, 1e-2, weak_levels="2"),
    "window_changes n_sample float": lambda k6: window_changes(
        k6, 1e-2, weak_levels=2, n_sample=2.5
    ),
    "window_changes search int": lambda k6: window_changes(k6, 1e-2, weak_levels=2, search=1),
    "Kernel.depth_spectrum i float": lambda k6: k6.depth_spectrum(0.0),
    "Kernel.plot depths str": lambda k6: k6.plot(depths="5"),
    "Kernel.plot depths bool": lambda k6: k6.plot(depths=[True]),
    "Kernel.plot ax str": lambda k6: k6.plot(ax="axes"),
    "Kernel.plot scaled int": lambda k6: k6.plot(scaled=1),
    "sweep quantities None": lambda: sweep(2, quantities=None),
    "sweep store int": lambda: sweep(2, store=123),
    "sweep progress str": lambda: sweep(2, progress="no"),
    "find_peaks profile str": lambda: find_peaks_at_depth(X, "profile"),
    "find_peaks periodic int": lambda: find_peaks_at_depth(X, SIGMA[0], periodic=1),
    "track_peaks symmetric str": lambda: track_peaks(X, Z, SIGMA, symmetric="no"),
    "analyse_peaks symmetric None": lambda: analyse_peaks(X, Z, SIGMA, symmetric=None),
    "analyse_peaks x None": lambda: analyse_peaks(None, Z, SIGMA, symmetric=True),
    "fit_power_law y str": lambda: fit_power_law(ZF, ["a", "b", "c", "d"]),
    "fit_linear absolute_sigma int": lambda: fit_linear(ZF, YF, absolute_sigma=1),
    "IsotropicElastic nu str": lambda: IsotropicElastic("0.3"),
    "OrthotropicElastic s66 str": lambda: OrthotropicElastic(1.0, 1.0, 0.0, "1"),
    "elastic_kernel period str": lambda: elastic_kernel(ISO, 10.0, [1.0], period="10", n_x=64),
    "elastic_kernel n_x float": lambda: elastic_kernel(ISO, 10.0, [1.0], period=10.0, n_x=64.0),
    "elastic_kernel material": lambda: elastic_kernel("iso", 10.0, [1.0], period=10.0, n_x=64),
    "flamant x str": lambda: flamant("x", [1.0]),
    "half_plane_kernel z None": lambda: half_plane_kernel(ISO, [0.0], None),
}

FINITE = {
    "sixfold a nan": lambda: fx.sixfold(math.nan),
    "sixfold a inf": lambda: fx.sixfold(math.inf),
    "sixfold theta0 nan": lambda: fx.sixfold(2.0, math.nan),
    "isotropic p inf": lambda: fx.isotropic(2, math.inf),
    "anisotropic q0 nan": lambda: fx.anisotropic(2, 1, 10.0, q0=math.nan),
    "anisotropic x0 inf": lambda: fx.anisotropic(2, 1, 10.0, x0=math.inf),
    "anisotropic tol nan": lambda: fx.anisotropic(2, 1, 10.0, tol=math.nan),
    "density m nan": lambda: FP8.density([math.nan]),
    "kernel depth nan": lambda: kernel(FP6, math.nan),
    "kernel depth inf": lambda: kernel(FP6, math.inf),
    "kernel z nan": lambda: kernel(FP6, 10.0, z=[math.nan, 5.0]),
    "kernel w0 nan": lambda: kernel(FP6, 10.0, w0=math.nan),
    "kernel w0 inf": lambda: kernel(FP6, 10.0, w0=math.inf),
    "kernel angle nan": lambda: kernel(FP6, 10.0, load="tilted", angle=math.nan),
    "kernel tol nan": lambda: kernel(FP6, 10.0, tol=math.nan),
    "kernel rtol nan": lambda: kernel(FP6, 10.0, rtol=math.nan),
    "kernel load nan": lambda: kernel(FP6, 10.0, load=[math.nan, 1.0]),
    "kernel g_bottom inf": lambda: kernel(FP6, 10.0, g_bottom=[math.inf, 0.0]),
    "UniformGrid dx inf": lambda: UniformGrid(dx=math.inf),
    "UniformGrid speed nan": lambda: UniformGrid(speed=math.nan),
    "PerDepthGrid tol nan": lambda: PerDepthGrid(math.nan),
    "slow_modes k_max inf": lambda: slow_modes(FP6, k_max=math.inf),
    "slow_modes rtol nan": lambda: slow_modes(FP6, rtol=math.nan),
    "spectrum k nan": lambda: spectrum(FP6, [math.nan]),
    "Kernel.plot depths nan": lambda k6: k6.plot(depths=[math.nan]),
    "Kernel.plot depths inf": lambda k6: k6.plot(depths=math.inf, scaled=True),
    "find_peaks profile nan": lambda: find_peaks_at_depth(X, np.where(X > 0, np.nan, 1.0)),
    "analyse_peaks sigma inf": lambda: analyse_peaks(X, Z, SIGMA * np.inf, symmetric=True),
    "fit_power_law y nan": lambda: fit_power_law(ZF, [1.0, math.nan, 2.0, 3.0]),
    "IsotropicElastic nu nan": lambda: IsotropicElastic(math.nan),
    "IsotropicElastic E inf": lambda: IsotropicElastic(0.3, E=math.inf),
    "flamant x nan": lambda: flamant([math.nan], [1.0]),
    "elastic_kernel period inf": lambda: elastic_kernel(ISO, 10.0, [1.0], period=math.inf, n_x=64),
}

RANGE = {
    "sixfold a 0": lambda: fx.sixfold(0.0),
    "sixfold a negative": lambda: fx.sixfold(-1.0),
    "sixfold a 1e7 (spread)": lambda: fx.sixfold(1e7),
    "sixfold a 1e-7 (spread)": lambda: fx.sixfold(1e-7),
    "sixfold theta0 1e12 (unresolved angle)": lambda: fx.sixfold(2.0, 1e12),
    "anisotropic phase 1e300 (unresolved angle)": lambda: fx.anisotropic(2, 1, 10.0, phase=1e300),
    "isotropic N 1": lambda: fx.isotropic(1, 10.0),
    "isotropic p 1": lambda: fx.isotropic(2, 1.0),
    "isotropic s >= N": lambda: fx.isotropic(2, 10.0, s=2),
    "isotropic tol 0": lambda: fx.isotropic(2, 10.0, tol=0.0),
    "anisotropic j 0": lambda: fx.anisotropic(2, 0, 10.0),
    "anisotropic j 4N": lambda: fx.anisotropic(2, 8, 10.0),
    "anisotropic q0 0": lambda: fx.anisotropic(2, 1, 10.0, q0=0.0),
    "anisotropic tol 1": lambda: fx.anisotropic(2, 1, 10.0, tol=1.0),
    "eigenvector j 4N": lambda: fx.eigenvector(fx.fourfold_star(2), 8, 0.0),
    "with_window 6-fold level 1": lambda: FP6.with_window(0, 1),
    "with_window too wide": lambda: FP8.with_window(-1000, 5),
    "jacobian closure": lambda: FP8.jacobian("open"),
    "transport closure": lambda: fx.transport(FP8, "open"),
    "kernel depth 0": lambda: kernel(FP6, 0.0),
    "kernel depth negative": lambda: kernel(FP6, -1.0),
    "kernel tol 0": lambda: kernel(FP6, 10.0, tol=0.0),
    "kernel tol 1.5": lambda: kernel(FP6, 10.0, tol=1.5),
    "kernel w0 negative": lambda: kernel(FP6, 10.0, w0=-1.0),
    "kernel rtol 2": lambda: kernel(FP6, 10.0, rtol=2.0),
    "kernel workers 0": lambda: kernel(FP6, 10.0, workers=0),
    "kernel window": lambda: kernel(FP6, 10.0, window="wide"),
    "kernel load kind": lambda: kernel(FP6, 10.0, load="sideways"),
    "kernel level outside window": lambda: kernel(FP8, 10.0, level=99),
    "kernel tilted angle": lambda: kernel(FP6, 10.0, load="tilted", angle=1.0),
    "kernel load above MAX_LOAD": lambda: kernel(FP6, 10.0, load=[1e308, 1e308]),
    "Kernel.plot depths beyond z": lambda k6: k6.plot(depths=[5.0, 20.0]),
    "sweep store empty": lambda: sweep(2, store=""),
    "UniformGrid max_doublings -1": lambda: UniformGrid(max_doublings=-1),
    "UniformGrid dx 0": lambda: UniformGrid(dx=0.0),
    "UniformGrid image_tol 0": lambda: UniformGrid(image_tol=0.0),
    "UniformGrid factor negative": lambda: UniformGrid(factor=-1.0),
    "PerDepthGrid tol 1": lambda: PerDepthGrid(1.0),
    "PerDepthGrid period negative": lambda: PerDepthGrid(1e-4, period=-8.0),
    "slow_modes n_k 2": lambda: slow_modes(FP6, n_k=2),
    "slow_modes k_min 0": lambda: slow_modes(FP6, k_min=0.0),
    "slow_modes extend 0": lambda: slow_modes(FP8, extend=0),
    "slow_modes window": lambda: slow_modes(FP6, window="wide"),
    "slow_modes max_levels 1": lambda: slow_modes(FP8, max_levels=1),
    "window_changes rtol 0": lambda k6: window_changes(k6, 1e-2, weak_levels=2, rtol=0.0),
    "window_changes tol 1": lambda k6: window_changes(k6, 1.0, weak_levels=2),
    "window_changes weak_levels 0": lambda k6: window_changes(k6, 1e-2, weak_levels=0),
    "window_changes strong_levels 0": lambda k6: window_changes(
        k6, 1e-2, weak_levels=2, strong_levels=0
    ),
    "window_changes max_levels 0": lambda k6: window_changes(k6, 1e-2, weak_levels=2, max_levels=0),
    "Kernel.depth_spectrum i beyond z": lambda k6: k6.depth_spectrum(2),
    "find_peaks rel_prominence 1.5": lambda: find_peaks_at_depth(X, SIGMA[0], rel_prominence=1.5),
    "find_peaks overlap negative": lambda: find_peaks_at_depth(X, SIGMA[0], overlap=-0.1),
    "find_peaks width_method": lambda: find_peaks_at_depth(X, SIGMA[0], width_method="fwhm"),
    "find_peaks x 3 points": lambda: find_peaks_at_depth(X[:3], SIGMA[0, :3]),
    "analyse_peaks fit_from_depth negative": lambda: analyse_peaks(
        X, Z, SIGMA, symmetric=True, fit_from_depth=-1.0
    ),
    "fit_power_law z negative": lambda: fit_power_law(-ZF, YF),
    "IsotropicElastic nu 0.5": lambda: IsotropicElastic(0.5),
    "IsotropicElastic plane": lambda: IsotropicElastic(0.3, plane="shell"),
    "IsotropicElastic E 0": lambda: IsotropicElastic(0.3, E=0.0),
    "OrthotropicElastic s11 0": lambda: OrthotropicElastic(0.0, 1.0, 0.0, 1.0),
    "elastic_kernel n_x 1": lambda: elastic_kernel(ISO, 10.0, [1.0], period=10.0, n_x=1),
    "elastic_kernel depth negative": lambda: elastic_kernel(ISO, -1.0, [1.0], period=10.0, n_x=64),
    "flamant z 0": lambda: flamant([0.0], [0.0]),
}

CONSISTENCY = {
    "kernel z beyond depth": lambda: kernel(FP6, 10.0, z=[5.0, 11.0]),
    "kernel z negative": lambda: kernel(FP6, 10.0, z=[-1.0, 5.0]),
    "kernel z empty": lambda: kernel(FP6, 10.0, z=[]),
    "kernel z 2-D": lambda: kernel(FP6, 10.0, z=[[5.0, 10.0]]),
    "kernel g_bottom shape": lambda: kernel(FP6, 10.0, g_bottom=[0.0, 0.0, 0.0]),
    "kernel load vector shape": lambda: kernel(FP6, 10.0, load=[1.0, 1.0, 1.0]),
    "kernel load on upward chains": lambda: kernel(FP6, 10.0, load=np.eye(6, 1, -2)),
    "kernel load zero": lambda: kernel(FP6, 10.0, load=[0.0, 0.0]),
    "kernel angle with a needle": lambda: kernel(FP6, 10.0, load="needle", angle=0.1),
    "kernel angle with proportional": lambda: kernel(FP6, 10.0, load="proportional", angle=0.1),
    "kernel angle with an array load": lambda: kernel(FP6, 10.0, load=[1.0, 1.0], angle=0.1),
    "kernel level with proportional": lambda: kernel(FP6, 10.0, load="proportional", level=0),
    "kernel level with needle-f0": lambda: kernel(FP8, 10.0, load="needle-f0", level=-3),
    "kernel level with an array load": lambda: kernel(FP6, 10.0, load=[1.0, 1.0], level=0),
    "kernel z 0 under a point load": lambda: kernel(FP6, 10.0, z=[0.0, 5.0], w0=0.0),
    "kernel z 0 under a point load, given tol": lambda: kernel(
        FP6, 10.0, z=[0.0], w0=0.0, grid=PerDepthGrid(1e-3)
    ),
    "kernel inadmissible": lambda: kernel(fx.anisotropic(2, 2, 10.0), 10.0),
    "kernel uniform dx >= period": lambda: kernel(
        FP6, 10.0, z=[10.0], grid=UniformGrid(period=4.0, dx=8.0)
    ),
    "with_window m_hi < m_lo": lambda: FP8.with_window(2, -3),
    "anisotropic symmetric for j = 2N": lambda: fx.anisotropic(2, 4, 10.0, symmetric=True),
    "anisotropic phase for j > 2N": lambda: fx.anisotropic(2, 5, 10.0, phase=0.1),
    "normal_form of isotropic": lambda: fx.normal_form(fx.isotropic(2, 10.0)),
    "rhs P shape": lambda: fx.rhs(FP6.star, np.ones((4, 1))),
    "slow_modes k_min > k_max": lambda: slow_modes(FP6, k_min=1e-1, k_max=1e-2),
    "slow_modes inadmissible": lambda: slow_modes(fx.anisotropic(2, 2, 10.0)),
    "track_peaks z not increasing": lambda: track_peaks(X, Z[::-1], SIGMA),
    "track_peaks sigma shape": lambda: track_peaks(X, Z, SIGMA[:, :-1]),
    "analyse_peaks sigma shape": lambda: analyse_peaks(X, Z[:2], SIGMA, symmetric=True),
    "find_peaks x not uniform": lambda: find_peaks_at_depth(X**3, SIGMA[0]),
    "fit_linear length": lambda: fit_linear(ZF, YF[:3]),
    "OrthotropicElastic not positive definite": lambda: OrthotropicElastic(1.0, 1.0, 2.0, 1.0),
    "elastic_kernel infinite bottom, finite depth": lambda: elastic_kernel(
        ISO, 10.0, [1.0], period=10.0, n_x=64, bottom="infinite"
    ),
    "elastic_kernel z beyond depth": lambda: elastic_kernel(ISO, 10.0, [11.0], period=10.0, n_x=64),
}


def _params(cases: dict) -> list:
    return [pytest.param(case, id=name) for name, case in cases.items()]


@pytest.mark.parametrize("case", _params(TYPE))
def test_type(case, k6):
    """Wrong types (strings, ``bool``, None, complex, objects) raise ``TypeError``."""
    with pytest.raises(TypeError, match=r"must be|must hold"):
        _call(case, k6)


@pytest.mark.parametrize("case", _params(FINITE))
def test_finiteness(case, k6):
    """NaN and inf raise ``ValueError`` naming the parameter."""
    with pytest.raises(ValueError, match=r"finite|NaN|inf"):
        _call(case, k6)


@pytest.mark.parametrize("case", _params(RANGE))
def test_range(case, k6):
    """Values outside the allowed range raise ``ValueError`` saying the range."""
    with pytest.raises(ValueError, match=r"must|need|single level|at most"):
        _call(case, k6)


@pytest.mark.parametrize("case", _params(CONSISTENCY))
def test_consistency(case, k6):
    """Parameters that contradict each other (or the fixed point) raise ``ValueError``."""
    with pytest.raises(ValueError):
        _call(case, k6)


#: Requests too large to finish, refused before anything is solved (``nothing_solved``).
SIZE = {
    "kernel one depth too fine (z = 1e-6)": lambda: kernel(FP6, 10.0, z=[1e-6]),
    "kernel point load too shallow": lambda: kernel(FP6, 10.0, z=[1e-6, 5.0], w0=0.0),
    "kernel uniform grid too fine": lambda: kernel(
        FP6, 10.0, z=[5.0], grid=UniformGrid(dx=1e-5, max_doublings=0)
    ),
    "kernel depths times x points": lambda: kernel(FP6, 1e4, z=np.linspace(10.0, 1e4, 300)),
    "kernel operator order (4000-fold)": lambda: kernel(fx.isotropic(1000, 10.0), 5.0),
    "slow_modes operator order (800-fold)": lambda: slow_modes(fx.isotropic(200, 10.0)),
    "slow_modes given window order (160-fold)": lambda: slow_modes(
        fx.isotropic(40, 10.0), window="given"
    ),
    "sweep N = 200": lambda: sweep(200),
    "sweep N = 17 on 64 levels": lambda: sweep([2, 17], j=[0, 1]),
}


@pytest.fixture
def nothing_solved(monkeypatch):
    """Fail on any wavenumber solve, slow-mode operator, sweep case, or transport operator
    above order 1000 (the 6-fold's is built before its grids are sized)."""

    def refuse(*args, **kwargs):
        raise AssertionError("computed before the size was checked")

    real = build_mod.transport

    def small_transport(fp, *args):
        if fp.star.n_dirs * fp.n_levels > 1000:
            refuse()
        return real(fp, *args)

    monkeypatch.setattr(spectra_mod, "solve_wavenumbers", refuse)
    monkeypatch.setattr(windows_mod, "transport", refuse)
    monkeypatch.setattr(runner_mod, "run_case", refuse)
    monkeypatch.setattr(build_mod, "transport", small_transport)
    # The fixed limits, not this machine's memory, refuse these requests: with 11.7 GiB
    # available the memory check fired first on the shallow point load (check order).
    monkeypatch.setattr(memory_mod, "available_memory", lambda: 2**30)


@pytest.mark.parametrize("case", _params(SIZE))
def test_size(case, nothing_solved):
    """Requests that would not finish are refused first, naming the size and the limit."""
    with pytest.raises(ValueError, match=r"is \d+( points)?, above the limit of \d+"):
        case()


@pytest.mark.parametrize(
    ("call", "size", "limit"),
    [
        pytest.param(lambda: kernel(FP6, 10.0, z=[1e-6]), 2**25, MAX_X_POINTS, id="one depth"),
        pytest.param(
            lambda: kernel(FP6, 1e4, z=np.linspace(10.0, 1e4, 300)),
            300 * 2**18,
            MAX_GRID_POINTS,
            id="depths times x points",
        ),
        pytest.param(
            lambda: kernel(fx.isotropic(1000, 10.0, tol=1e-4), 5.0),
            subnetwork_order(4000, fx.isotropic(1000, 10.0, tol=1e-4).windowed(1e-4).n_levels),
            MAX_KERNEL_ORDER,
            id="kernel operator order",
        ),
        pytest.param(
            lambda: slow_modes(fx.isotropic(200, 10.0)), 800 * 64 // 2, MAX_SLOW_ORDER, id="slow"
        ),
        pytest.param(lambda: sweep(200), 800 * 64 // 2, MAX_SLOW_ORDER, id="sweep"),
    ],
)
def test_size_messages_give_the_estimate_and_the_limit(call, size, limit, nothing_solved):
    """The estimates, recomputed here: the 6-fold's first period ``8`` at spacing ``z / 4``
    is ``2^25`` points at ``z = 1e-6``; depth 10000 starts at period ``4 z`` rounded up,
    65536, at spacing 1/4 (``2^18`` points) for each of 300 depths; the 4N-fold operator
    splits into two parity sub-networks of ``4N levels / 2``."""
    with pytest.raises(ValueError) as info:
        call()
    assert f"is {size}" in str(info.value) and f"limit of {limit}" in str(info.value)


def test_sizes_inside_the_limits_are_computed():
    """The documented uses stay open: the 40-fold slow modes on 64 levels (order 1280,
    40 s in benchmarks/directions.py) and the 40-fold kernels on their ``tol = 1e-4``
    windows (19 levels, order 380) pass the checks, and so does one depth at ``z = 1e-5``
    (``2^22`` points, the limit; computed here at ``z = 1e-3``, ``2^15`` points)."""
    assert subnetwork_order(40, 64) == 1280 <= MAX_SLOW_ORDER
    assert subnetwork_order(40, 19) == 380 <= MAX_KERNEL_ORDER
    assert 8 / (1e-5 / 4) <= MAX_X_POINTS
    K = kernel(FP6, 10.0, z=[1e-3])
    assert K.settings.n_x <= MAX_X_POINTS and np.all(np.isfinite(K.sigma_zz))


def test_cli_kernel_inherits_the_size_refusal(tmp_path, capsys):
    """``dfcn-response kernel --a 2 --depth 10000 --nz 1000`` is inside every option's range
    but would take minutes: the kernel stage fails at once with the API's message (shown
    at ``--nz 300``, 312 depths of ``2^18`` points, whose arrays fit a small machine)."""
    main(
        ["kernel", "--a", "2", "--depth", "10000", "--nz", "300", "--no-progress"]
        + ["--npz", str(tmp_path / "k.npz")]
    )
    out = capsys.readouterr().out
    assert "above the limit of 67108864 points" in out and not (tmp_path / "k.npz").exists()


def test_store_that_is_a_file_or_unwritable_is_refused_before_computing(
    tmp_path, monkeypatch, nothing_solved
):
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(ValueError, match=r"store must be a folder, got the file"):
        sweep(2, store=blocker)
    with pytest.raises(ValueError, match=r"store must be a folder that accepts files"):
        sweep(2, store=blocker / "sub")

    def read_only(*args, **kwargs):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(validate.tempfile, "TemporaryFile", read_only)
    with pytest.raises(ValueError, match=r"cannot write to .*: Permission denied"):
        sweep(2, store=tmp_path / "ro")


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_read_only_store_folder_is_refused(tmp_path, nothing_solved):
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o500)
    try:
        with pytest.raises(ValueError, match=r"cannot write to"):
            sweep(2, store=folder)
    finally:
        folder.chmod(0o700)


def test_messages_name_the_parameter_the_range_and_the_value():
    with pytest.raises(TypeError, match=r"depth must be a real number, got NoneType None"):
        kernel(FP6, None)
    with pytest.raises(ValueError, match=r"z must lie in \[0, depth\] = \[0, 10\], .* 11"):
        kernel(FP6, 10.0, z=[5.0, 11.0])
    for call in (
        lambda: solve_slab(np.eye(2), 10.0, [5.0, 11.0], top=[0], g_top=[1.0], bottom=[1]),
        lambda: solve_wavenumbers(T6, make_load(T6), [0.5], [5.0, 11.0], 10.0),
        lambda: elastic_kernel(IsotropicElastic(0.3), 10.0, [5.0, 11.0], period=64.0, n_x=64),
    ):  # the one check (fixedpoints.validate.depths) behind every entry point
        with pytest.raises(ValueError, match=r"z must lie in \[0, depth\] = \[0, 10\], .* 11"):
            call()
    with pytest.raises(ValueError, match=r"max_doublings must be an integer >= 0, got -1"):
        UniformGrid(max_doublings=-1)
    with pytest.raises(ValueError, match=r"angle applies to load='tilted' only, .* 'needle'"):
        kernel(FP6, 10.0, load="needle", angle=0.1)
    with pytest.raises(ValueError, match=r"level applies .* got level = 0 with .*'proportional'"):
        kernel(FP6, 10.0, load="proportional", level=0)
    with pytest.raises(TypeError, match=r"z must hold real numbers \(not bool\)"):
        kernel(FP6, 10.0, z=[True, 5])
    with pytest.raises(TypeError, match=r"quantities must be a sequence of .*, got NoneType"):
        sweep(2, quantities=None)
    with pytest.raises(TypeError, match=r"ax must be an Axes, got str 'axes'"):
        kernel(FP6, 10.0, z=[5.0, 10.0]).plot(ax="axes")
    with pytest.raises(ValueError, match=r"a must lie in \[1e-06, 1e\+06\] .* got a = 1e\+200"):
        fx.sixfold(1e200)


def test_numpy_scalars_and_zero_d_arrays_are_numbers():
    K = kernel(
        fx.sixfold(np.float64(2.0)),
        np.array(10.0),
        z=np.array([5.0, 10.0], dtype=np.float32),
        tol=np.float32(1e-4),
        w0=np.float32(1.0),
        workers=np.int64(1),
    )
    assert K.settings.rtol == pytest.approx(1e-4, rel=1e-6)
    assert K.transmitted == pytest.approx(sixfold_transmitted(2.0), abs=1e-5)
    assert fx.anisotropic(np.int64(2), np.int32(1), np.float32(10.0)).admissible


# ------------------------------------------------------------ the nonlinear slab

SIX = fx.sixfold_star()
EIGHT = fx.fourfold_star(2)
BC2 = fx.nonlinear.preset("BC2")

#: Refused before anything is solved: (call, error, words of the message).
SLAB = {
    "check str": (
        lambda: fx.nonlinear_slab(SIX, 10.0, {0: 2.0}, check="no"),
        TypeError,
        "check must be True or False, got str 'no'",
    ),
    "relax_check None": (
        lambda: fx.nonlinear_slab(SIX, 10.0, {0: 2.0}, relax_check=None),
        TypeError,
        "relax_check must be True or False, got NoneType",
    ),
    "check int": (
        lambda: fx.nonlinear_slab(SIX, 10.0, {0: 2.0}, check=1),
        TypeError,
        "check must be True or False",
    ),
    "levels int": (
        lambda: fx.nonlinear_slab(EIGHT, 10.0, BC2, levels=5),
        TypeError,
        "levels must be a pair (m_lo, m_hi) of integers, got int 5",
    ),
    "levels int 6-fold": (
        lambda: fx.nonlinear_slab(SIX, 10.0, {0: 2.0}, levels=5),
        TypeError,
        "levels must be a pair",
    ),
    "levels str": (
        lambda: fx.nonlinear_slab(EIGHT, 10.0, BC2, levels="-20,8"),
        TypeError,
        "levels must be a pair",
    ),
    "levels float": (
        lambda: fx.nonlinear_slab(EIGHT, 10.0, BC2, levels=(-20, 8.0)),
        TypeError,
        "levels[1] (m_hi) must be an integer",
    ),
    "levels three": (
        lambda: fx.nonlinear_slab(EIGHT, 10.0, BC2, levels=(-20, 0, 8)),
        ValueError,
        "levels must be a pair",
    ),
    "top str": (
        lambda: fx.nonlinear_slab(SIX, 10.0, "abc"),
        TypeError,
        "top must be a mapping {(n, m): density} ({n: density}, 6-fold) or an array, got str 'abc'",
    ),
    "top None": (
        lambda: fx.nonlinear_slab(EIGHT, 10.0, None),
        TypeError,
        "top must be a mapping {(n, m): density} ({n: density}, 6-fold) or an array, got "
        "NoneType None",
    ),
    "top number": (lambda: fx.nonlinear_slab(SIX, 10.0, 2.0), TypeError, "top must be a mapping"),
    "bottom bytes": (
        lambda: fx.nonlinear_slab(SIX, 10.0, {0: 2.0}, b"mirror"),
        TypeError,
        "bottom must be a mapping {(n, m): density} ({n: density}, 6-fold), an "
        "array, 'mirror', 'reflecting' or None, got bytes b'mirror'",
    ),
    "bottom str": (
        lambda: fx.nonlinear_slab(SIX, 10.0, {0: 2.0}, "sticky"),
        ValueError,
        "bottom must be a mapping, an array, 'mirror', 'reflecting' or None",
    ),
    "density 1e300": (
        lambda: fx.nonlinear_slab(SIX, 10.0, {0: 1e300, 1: 1e300}),
        ValueError,
        "top[0] must lie in [0, 1e+06] (a density, at most MAX_DENSITY), got 1e+300",
    ),
    "density 2e6 bottom": (
        lambda: fx.nonlinear_slab(SIX, 10.0, {0: 2.0}, {3: 2e6}),
        ValueError,
        "bottom[3] must lie in [0, 1e+06]",
    ),
    "density negative": (
        lambda: fx.nonlinear_slab(SIX, 10.0, {0: -1.0, 1: 2.0}),
        ValueError,
        "top[0] must lie in [0, 1e+06]",
    ),
    "density nan": (
        lambda: fx.nonlinear_slab(SIX, 10.0, {0: math.nan}),
        ValueError,
        "top[0] must be finite",
    ),
    "density inf 8-fold": (
        lambda: fx.nonlinear_slab(EIGHT, 10.0, {(0, 1): math.inf}),
        ValueError,
        "top[(0, 1)] must be finite",
    ),
    "density str": (
        lambda: fx.nonlinear_slab(SIX, 10.0, {0: "2"}),
        TypeError,
        "top[0] must be a real number",
    ),
    "array density 1e300": (
        lambda: fx.nonlinear_slab(SIX, 10.0, np.where(SIX.cos[:, None] > 0, 1e300, 0.0)),
        ValueError,
        "top densities must lie in [0, 1e+06]",
    ),
    "array density nan": (
        lambda: fx.nonlinear_slab(SIX, 10.0, np.where(SIX.cos[:, None] > 0, math.nan, 0.0)),
        ValueError,
        "top densities must be finite",
    ),
    "h_min 1e-9 (mesh size)": (
        lambda: fx.nonlinear_slab(SIX, 10.0, {0: 2.0}, h_min=1e-9),
        ValueError,
        "more than MAX_NODES = 100000",
    ),
    "depth 1e7 (mesh size)": (
        lambda: fx.nonlinear_slab(SIX, 1e7, {0: 2.0}),
        ValueError,
        "about 2e+07 nodes (depth = 1e+07, h_min = 0.05, h_max = 0.5)",
    ),
    "h_max 0": (
        lambda: fx.nonlinear_slab(SIX, 10.0, {0: 2.0}, h_max=0.0),
        ValueError,
        "h_max must be > 0",
    ),
    "h_min > h_max": (
        lambda: fx.nonlinear_slab(SIX, 10.0, {0: 2.0}, h_min=1.0),
        ValueError,
        "h_min must be <= h_max",
    ),
    "32-fold (Newton step size)": (
        lambda: fx.nonlinear_slab(fx.fourfold_star(8), 50.0, fx.nonlinear.preset("BC1", 8)),
        ValueError,
        "the 32-fold slab, levels -9..8: 161 mesh nodes x 288 unknowns per node make a "
        "Newton step of nodes x unknowns^3 = 3.85e+09 operations, more than MAX_WORK = 2e+09",
    ),
    "8-fold d = 1000 (Newton step size)": (
        lambda: fx.nonlinear_slab(EIGHT, 1000.0, BC2),
        ValueError,
        "more than MAX_WORK",
    ),
    "window_tol 1": (
        lambda: fx.nonlinear_slab(EIGHT, 10.0, BC2, window_tol=1.0),
        ValueError,
        "window_tol must lie in (0, 1)",
    ),
}


@pytest.mark.parametrize(
    ("call", "error", "words"), [pytest.param(*v, id=k) for k, v in SLAB.items()]
)
def test_nonlinear_slab_refuses_bad_input_before_solving(call, error, words):
    """Each case names the parameter (and the size and its limit), in well under a second."""
    with pytest.raises(error) as info:
        call()
    assert words in str(info.value)


# ------------------------------------------------------------ numerical trouble


def _numerical_cases():
    return {
        "sixfold overflow refused": (lambda: fx.sixfold(1e200), ValueError, "spread"),
        "slab transmits too little": (
            lambda: kernel(fx.sixfold(0.5), 20.0, z=[10.0, 20.0]),
            ValueError,
            "transmits no vertical force to normalise by",
        ),
        "load injects no vertical force": (
            lambda: kernel(FP6, 10.0, z=[5.0, 10.0], load=[1.0, -1.0]),
            ValueError,
            "injects none",
        ),
        "divergent stress refused": (
            lambda: fx.anisotropic(2, 4, 10.0).stress(),
            ValueError,
            "stress diverges",
        ),
        "residual of an unrepresentable member refused": (
            lambda: fx.anisotropic(2, 1, 10.0, x0=1e3).residual(),
            ValueError,
            "not admissible",
        ),
    }


@pytest.mark.parametrize(
    ("call", "error", "match"),
    [pytest.param(*v, id=k) for k, v in _numerical_cases().items()],
)
def test_numerical_trouble_refused(call, error, match):
    with pytest.raises(error, match=match):
        call()


def test_no_transmission_is_its_own_value_error():
    """Both refusals of a kernel per unit transmitted force raise ``NoTransmissionError``, a
    ``ValueError`` (what the report tells from other failures), with the messages as before."""
    assert issubclass(NoTransmissionError, ValueError)
    cases = _numerical_cases()
    for name in ("slab transmits too little", "load injects no vertical force"):
        call, _, match = cases[name]
        with pytest.raises(NoTransmissionError, match=match) as info:
            call()
        assert "transmits no vertical force" in str(info.value)
    with pytest.raises(ValueError) as info:
        kernel(FP6, 10.0, z=[5.0, 11.0])
    assert not isinstance(info.value, NoTransmissionError)


def test_numerical_trouble_coarse_dx_warns_and_bounds_the_error():
    """``dx = 5`` for a unit-width load: 6 % and 11 % off (measured against ``dx = 0.156`` on
    the same period), which the beyond-Nyquist estimate must cover."""
    with pytest.warns(KernelWarning, match="too coarse"):
        coarse = kernel(FP6, 10.0, z=[5.0, 10.0], grid=UniformGrid(dx=5.0))
    fine = kernel(FP6, 10.0, z=[5.0, 10.0], grid=UniformGrid(period=coarse.period, dx=0.15625))
    idx = np.searchsorted(fine.x, coarse.x)
    np.testing.assert_allclose(fine.x[idx], coarse.x)
    true = np.abs(coarse.sigma_zz - fine.sigma_zz[:, idx]).max(axis=1)
    true /= np.abs(fine.sigma_zz).max(axis=1)
    assert np.all(true > 0.05)  # the case is really wrong
    estimates = np.array([g.k_tail for g in coarse.grids])
    assert np.all(estimates >= true) and coarse.errors.k_tail == estimates.max()
    assert fine.errors.k_tail < 1e-12  # resolved: nothing of the footprint beyond pi/dx


@pytest.mark.parametrize("dx", [2.0, 1.0])
def test_numerical_trouble_k_tail_follows_the_true_error(dx):
    """Measured: at ``dx = 1.25`` (``2.0`` rounded to a power of two) the true errors are
    4.7e-3, 1.1e-7 against estimates 5.5e-3, 5.2e-7; at ``dx = 0.625`` 5.4e-8, 3e-15 against
    3.6e-8, 2e-14 (the reference spacing is 16 times finer, on the same period)."""
    z = [1.0, 10.0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", KernelWarning)
        coarse = kernel(FP6, 10.0, z=z, grid=UniformGrid(dx=dx))
    grid = UniformGrid(period=coarse.period, dx=coarse.settings.dx / 16)
    fine = kernel(FP6, 10.0, z=z, grid=grid)
    idx = np.searchsorted(fine.x, coarse.x)
    true = np.abs(coarse.sigma_zz - fine.sigma_zz[:, idx]).max(axis=1)
    true /= np.abs(fine.sigma_zz).max(axis=1)
    estimates = np.array([g.k_tail for g in coarse.grids])
    big = true > 1e-12
    ratio = estimates[big] / true[big]
    assert np.all((ratio > 0.5) & (ratio < 10)), ratio


def test_numerical_trouble_unconverged_window_warns_with_the_true_change():
    """``m_lo = -6`` for the 8-fold ``j = 1`` member: adding 10 weak levels moves the kernel by
    1.6e-3 of its peak (measured, same grid); ``errors.window`` must say so."""
    short = FP8.with_window(-6, 2)
    grid = UniformGrid(period=64.0, dx=0.5)
    with pytest.warns(KernelWarning, match="not converged"):
        K = kernel(short, 10.0, z=[5.0, 10.0], window="given", grid=grid)
    wide = kernel(
        FP8.with_window(-16, 2), 10.0, z=[5.0, 10.0], window="given", grid=grid, check_window=False
    )
    change = np.abs(K.sigma_zz - wide.sigma_zz).max() / np.abs(wide.sigma_zz).max()
    assert change > 1e-3 and K.errors.window == pytest.approx(change, rel=0.3)
    assert wide.errors.window is None and "window not checked" in repr(wide)
    assert "window" not in wide.errors.to_dict()


def test_numerical_trouble_unnormalised_kernels():
    """``normalise=False``: the raw response, with NaN ``transmitted`` flagged by a warning."""
    with pytest.warns(KernelWarning, match="injects no vertical force"):
        K = kernel(FP6, 10.0, z=[5.0, 10.0], load=[1.0, -1.0], normalise=False)
    assert math.isnan(K.transmitted) and not K.normalised
    assert np.all(np.isfinite(K.sigma_zz))
    # Zero net vertical force at every depth (force balance), to rounding of the raw response.
    dx = K.x[1] - K.x[0]
    assert np.abs(K.sigma_zz.sum(axis=1) * dx).max() < 1e-12 * np.abs(K.sigma_zz).max()
    raw = kernel(FP6, 10.0, z=[5.0, 10.0], normalise=False)
    norm = kernel(FP6, 10.0, z=[5.0, 10.0])
    np.testing.assert_allclose(raw.sigma_zz, norm.sigma_zz * raw.transmitted * 0.75, atol=1e-12)


def test_numerical_trouble_point_load_works():
    """``w0 = 0`` (documented as a point load) is computed: its unsplit chains give spikes that
    no grid resolves, which a warning says; the transmitted force is still the closed form."""
    with pytest.warns(KernelWarning, match="point load"):
        K = kernel(FP6, 10.0, z=[2.0, 10.0], w0=0.0, grid=UniformGrid(period=64.0, dx=0.25))
    assert K.errors.k_tail == math.inf
    assert np.all(np.isfinite(K.sigma_zz))
    assert K.transmitted == pytest.approx(sixfold_transmitted(2.0), rel=1e-5)


def test_numerical_trouble_unresolved_slow_modes_use_perturbation_theory():
    """6-fold ``a = 1e6``: ``D = 2.3e-12`` is below the rounding floor on every ladder point;
    the modes must still be the closed-form hyperbolic pair (``D_pt`` within 3e-5, measured)."""
    with pytest.warns(SlowModeWarning, match="not resolved"):
        S = slow_modes(fx.sixfold(1e6))
    assert S.classification == "hyperbolic"
    np.testing.assert_allclose(S.directions, [-sixfold_speed(), sixfold_speed()], atol=1e-9)
    for m in S.modes:
        assert m.kind == "hyperbolic" and not m.resolved
        assert m.D == pytest.approx(sixfold_diffusion(1e6), rel=1e-4)
    with warnings.catch_warnings():
        warnings.simplefilter("error", SlowModeWarning)
        resolved = slow_modes(fx.sixfold(2.0))
    assert all(m.resolved for m in resolved.modes)


def test_numerical_trouble_underflowed_slab_is_refused_or_zero():
    """6-fold ``a = 1e-6``: its top-controlled (fast) modes decay at ``|Re lambda| = 1.15e6``
    (both slow ones are controlled from the bottom), so at ``z >= 0.05`` a top load leaves
    ``exp(-5.8e4)``, zero in floating point. The planner used to divide by that zero peak
    (ZeroDivisionError); now the kernel per unit transmitted force is refused, and the
    raw response is the exact zero."""
    fp = fx.sixfold(1e-6)
    lam = spectrum(fp, 0.0)
    fast = lam[np.abs(lam) > 1.0]
    assert fast.size == 2 and np.all(fast.real < 0)
    assert np.abs(fast.real).min() * 0.05 > -math.log(np.finfo(float).smallest_subnormal)
    with pytest.raises(NoTransmissionError, match="transmits no vertical force"):
        kernel(fp, 5.0)
    K = kernel(fp, 5.0, z=[0.05, 5.0], normalise=False)
    for name in ("sigma_zz", "sigma_xz", "sigma_xx"):
        assert np.all(getattr(K, name) == 0.0), name
    assert K.transmitted == 0.0 and K.errors.largest() < 1e-9


def test_numerical_trouble_load_scale_up_to_max_load_is_exact():
    """The problem is linear: a load ``MAX_LOAD * [1, 1]`` gives the kernel of ``[1, 1]``
    (measured 4e-16 apart) and ``MAX_LOAD`` times its raw response; beyond ``MAX_LOAD`` the
    solver's squared amplitudes overflowed (``1e308`` gave infinite fields with errors 0.0),
    so such a load is refused before solving."""
    z = [5.0, 10.0]
    unit = kernel(FP6, 10.0, z=z, load=[1.0, 1.0])
    big = kernel(FP6, 10.0, z=z, load=[MAX_LOAD, MAX_LOAD])
    peak = np.abs(unit.sigma_zz).max()
    assert np.abs(big.sigma_zz - unit.sigma_zz).max() <= 1e-14 * peak
    raw_unit = kernel(FP6, 10.0, z=z, load=[1.0, 1.0], normalise=False)
    raw_big = kernel(FP6, 10.0, z=z, load=[MAX_LOAD, MAX_LOAD], normalise=False)
    gap = np.abs(raw_big.sigma_zz / MAX_LOAD - raw_unit.sigma_zz).max()
    assert gap <= 1e-14 * np.abs(raw_unit.sigma_zz).max()
    with pytest.raises(ValueError, match=r"\|g\| <= MAX_LOAD = 1e\+150"):
        kernel(FP6, 10.0, z=z, load=[2 * MAX_LOAD, 1.0])


def test_numerical_trouble_non_finite_fields_are_never_returned(monkeypatch):
    """The last check of ``kernel``: an overflow that the checks at the door missed (here
    injected into the assembled fields) raises instead of returning with errors of 0."""
    real = build_mod.assemble

    def overflowing(*args):
        x, fields, period = real(*args)
        fields[0, 0, 0] = np.inf
        return x, fields, period

    monkeypatch.setattr(build_mod, "assemble", overflowing)
    with pytest.raises(FloatingPointError, match="1 of the .* stress values are not finite"):
        kernel(FP6, 10.0, z=[5.0, 10.0])
