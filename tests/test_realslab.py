"""The real-slab kernel (response.kernels.realslab): the linear response about the
z-dependent state of a nonlinear slab, checked against the nonlinear slab's own finite
difference, the homogeneous kernel of a slab sitting on a fixed point, Chebyshev
collocation with z-dependent coefficients, force balance and mesh refinement."""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pytest

import fixedpoints as fx
import response
from fixedpoints.linear import transport
from fixedpoints.nonlinear import nonlinear_slab, preset
from fixedpoints.nonlinear.closed import closed_fixed_point
from response.bvp.boxlinear import box_spectrum
from response.bvp.wavenumbers import solve_wavenumbers
from response.kernels import UniformGrid
from response.kernels.realslab import collocation_spectrum, richardson, slab_kernel, slab_load

SIX = fx.sixfold_star()
EIGHT = fx.fourfold_star(2)
QUICK = {"check": False, "relax_check": False}
#: A cheap wavenumber grid (9 wavenumbers) for the 8-fold comparisons.
SMALL = UniformGrid(period=8.0, dx=0.5)


def _slab(star, depth, top, bottom=None, levels=None):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # status warnings: the state is what is linearised
        return nonlinear_slab(star, depth, top, bottom, levels=levels, **QUICK)


def _sitting(fp, depth):
    """The slab whose plates carry ``fp``'s ingoing densities: it sits on ``fp``."""
    star = fp.star
    levels = (int(fp.m[0]), int(fp.m[-1])) if star.level_shift else None
    s = _slab(star, depth, fp.P * (star.cos > 0)[:, None], fp.P * (star.cos < 0)[:, None], levels)
    assert s.status == "unique" and np.abs(s.P - fp.P[None]).max() < 1e-12 * fp.P.max()
    return s


@pytest.mark.parametrize(
    "star, depth, top, bottom, load, levels",
    [
        (SIX, 10.0, {0: 2.0, 1: 3.0}, None, {0: 1.0, 1: 1.0}, None),
        (SIX, 10.0, {0: 2.0, 1: 3.0}, "mirror", {0: 1.0}, None),
        (SIX, 10.0, {0: 2.0, 1: 3.0}, "reflecting", {0: 1.0, 1: 0.5}, None),
        (EIGHT, 5.0, preset("BC1"), "mirror", {(0, 5): 1.0, (1, 5): 1.0}, (-6, 6)),
    ],
)
@pytest.mark.filterwarnings("ignore::response.kernels.GridWarning")  # k = 0 only matters
def test_k0_is_the_nonlinear_slabs_finite_difference(star, depth, top, bottom, load, levels):
    """k = 0 on the slab's own mesh is the exact derivative of the discrete nonlinear
    solution: perturbing the load's top densities by +-eps, d sigma_zz / d(injected force)
    equals K.transmitted. Measured relative differences: 1.4e-11 (6-fold absorbing),
    5.9e-9 (mirror), 6.2e-10 (reflecting), 2.8e-11 (8-fold BC1, mirror, d = 5)."""
    s = _slab(star, depth, top, bottom, levels)
    K = slab_kernel(s, [depth / 2, depth], load, grid=SMALL, refine=1, check_mesh=False)
    eps = 1e-5
    keys = set(top) | set(load)
    shifted = [
        _slab(
            star, depth, {q: top.get(q, 0.0) + e * load.get(q, 0.0) for q in keys}, bottom, levels
        )
        for e in (eps, -eps)
    ]
    slope = (shifted[0].sigma_zz[0] - shifted[1].sigma_zz[0]) / (2 * eps * K.load.injected_force[1])
    assert slope == pytest.approx(K.transmitted, rel=1e-7)
    assert K.errors.force_balance < 1e-12  # measured 2e-16 .. 1.1e-14


def test_sixfold_slab_on_a_fixed_point_gives_its_kernel():
    """The slab with the a = 2 point's densities on both plates sits on it; its kernel is
    the homogeneous kernel (rigid bottom both: zero perturbation there) to tol. Measured:
    the slab's mesh alone errs by 3.7e-4 (6.2e-4 sigma_xx; estimated 9.7e-4 with
    MESH_SAFETY); cut 6 times 1.0e-5 (1.7e-5), estimated 2.7e-5. The default extrapolates
    on the slab's mesh (1.5 times its cost, against 6): 1.5e-5 (sigma_zz) and 2.7e-5
    (sigma_xx) of each depth's peak, estimated 1.7e-5; transmitted to 3.4e-9."""
    fp = fx.sixfold(2.0)
    s = _sitting(fp, 10.0)
    z = np.array([0.5, 5.0, 10.0])
    K = response.kernel(s, z)
    H = response.kernel(fp, 10.0, z)
    assert K.settings.extrapolated and K.errors.mesh < 1e-4
    assert K.sigma_zz.shape == H.sigma_zz.shape
    for ours, theirs in ((K.sigma_zz, H.sigma_zz), (K.sigma_xx, H.sigma_xx)):
        err = np.abs(ours - theirs).max(axis=1) / np.abs(theirs).max(axis=1)
        assert err.max() < 1e-4
        assert err.max() < 2 * K.errors.mesh  # the estimate is not far below the error
    assert K.transmitted == pytest.approx(H.transmitted, rel=1e-6)
    assert K.fixed_point is s and K.to_xarray().attrs["family"] == "nonlinear slab"


@pytest.mark.filterwarnings("ignore::response.kernels.GridWarning")  # one grid for both
@pytest.mark.filterwarnings("ignore::response.kernels.KernelWarning")  # the closed window
def test_eightfold_slab_on_a_closed_fixed_point_gives_its_kernel():
    """8-fold j = 1, p = 10 moved onto its closed window m = -11..3: the slab of depth 5
    sits on it. Measured on this grid with refine = 2: 2.9e-5 of the peak at worst
    (estimated 6.0e-5), force balance 9e-16."""
    fp = closed_fixed_point(fx.anisotropic(2, 1, 10.0).windowed(1e-2))
    s = _sitting(fp, 5.0)
    z = np.array([0.5, 2.5, 5.0])
    K = slab_kernel(s, z, grid=SMALL, refine=2)
    H = response.kernel(fp, 5.0, z, grid=SMALL, window="given", check_window=False)
    err = np.abs(K.sigma_zz - H.sigma_zz).max(axis=1) / np.abs(H.sigma_zz).max(axis=1)
    assert err.max() < 1e-4 and K.errors.mesh < 1e-4
    assert K.errors.force_balance < 1e-12


def test_box_scheme_converges_at_second_order_to_the_homogeneous_solution():
    """On the slab sitting on a = 2 the box scheme's error against the modal solution
    falls by 4.00 per halving (measured 3.99 and 4.00 from the slab's mesh to four cuts)."""
    fp = fx.sixfold(2.0)
    problem = slab_load(_sitting(fp, 10.0), "needle")
    z, k = np.array([0.5, 5.0, 10.0]), np.array([0.0, 0.5, 1.0, 2.0])
    exact = solve_wavenumbers(transport(fp), problem.load, k, z, 10.0).sigma_zz
    errors = []
    for refine in (1, 2, 4):
        boxes = problem.boxes(*problem.mesh(refine))
        sigma = box_spectrum(boxes, k, problem.load.footprint, z)[0][0]
        errors.append(np.abs(sigma - exact).max() / np.abs(exact).max())
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.all((3.9 < ratios) & (ratios < 4.1)) and errors[-1] < 1e-5


def test_extrapolation_converges_at_fourth_order_to_the_homogeneous_solution():
    """Richardson on the slab sitting on a = 2 (each mesh and every other node of it,
    (4 f_h - f_2h) / 3), depths off the nodes included (z = 0.5: the cubic interpolation
    to the depths is fourth order too). Measured against the modal solution: 5.1e-6 on
    the slab's mesh (plain: 1.5e-4), then 9.3e-8, 5.8e-9, 3.6e-10 cut 2, 4, 8 times
    (ratios 16.1, 16.0)."""
    fp = fx.sixfold(2.0)
    problem = slab_load(_sitting(fp, 10.0), "needle")
    z, k = np.array([0.5, 5.0, 10.0]), np.array([0.0, 0.5, 1.0, 2.0])
    exact = solve_wavenumbers(transport(fp), problem.load, k, z, 10.0).sigma_zz
    errors = []
    for refine in (1, 2, 4, 8):
        fine_z, fine_P = problem.mesh(refine)
        fine, coarse = (
            box_spectrum(
                problem.boxes(fine_z[::step], fine_P[::step]), k, problem.load.footprint, z
            )[0][0]
            for step in (1, 2)
        )
        errors.append(np.abs(richardson(fine, coarse) - exact).max() / np.abs(exact).max())
    plain = box_spectrum(problem.boxes(*problem.mesh(1)), k, problem.load.footprint, z)[0][0]
    assert errors[0] < np.abs(plain - exact).max() / np.abs(exact).max() / 10
    ratios = np.array(errors[1:-1]) / np.array(errors[2:])
    assert np.all((15 < ratios) & (ratios < 17)) and errors[-1] < 1e-9


@pytest.mark.parametrize(
    "star, depth, top, bottom, load, levels",
    [
        (SIX, 10.0, {0: 2.0, 1: 3.0}, None, {0: 1.0, 1: 1.0}, None),
        (SIX, 10.0, {0: 2.0, 1: 3.0}, "mirror", {0: 1.0}, None),
        (EIGHT, 2.0, preset("BC1"), "mirror", {(0, 5): 1.0, (1, 5): 0.5}, (-2, 6)),
    ],
)
def test_box_scheme_converges_to_collocation(star, depth, top, bottom, load, levels):
    """Collocation with z-dependent coefficients (no box rows, no Newton matrix) on the
    same piecewise-linear state, each stress relative to the larger of its own peak and
    sigma_zz's. Measured from the slab's mesh to four cuts: 6-fold absorbing 5.5e-5 ->
    3.4e-6 (ratio 16.2), mirror (a transition layer) 2.8e-3 -> 1.7e-4 (16.2), 8-fold BC1
    (d = 2, drifting) 5.0e-4 -> 3.1e-5 (16.0) (with linear interpolation to the depths
    the mirror case was 1.2e-2 -> 5.1e-4: z = 0.3 lies between nodes)."""
    problem = slab_load(_slab(star, depth, top, bottom, levels), load)
    z, k = np.array([0.3, depth / 2, depth]), np.array([0.0, 2.0])
    reference = collocation_spectrum(problem, k, z, n_points=10)
    peak = np.abs(reference).max(axis=(1, 2))
    scale = np.maximum(peak, peak[0])[:, None, None]
    errors = []
    for refine in (1, 4):
        sigma = box_spectrum(problem.boxes(*problem.mesh(refine)), k, problem.load.footprint, z)[0]
        errors.append(float((np.abs(sigma - reference) / scale).max()))
    assert errors[1] < 1e-3 and errors[0] / errors[1] > 10  # second order: 16 ideally


@pytest.mark.filterwarnings("ignore::response.kernels.GridWarning")  # k = 0 only matters
def test_force_balance_at_every_depth_of_a_z_dependent_slab():
    """6-fold over an absorbing bottom with unequal top densities: boundary layers at both
    plates. The vertical and the shear force through every depth (k = 0) are the ones
    through the top, to rounding (measured 2e-16 of sigma_zz), and the bottom takes
    what is transmitted: sigma_hat_zz(0, d) from the solution's own chains there."""
    s = _slab(SIX, 10.0, {0: 2.0, 1: 3.0})
    problem = slab_load(s, {0: 1.0, 1: 1.0})
    nodes = problem.mesh(1)[0]
    sigma = box_spectrum(problem.boxes(s.z, s.P), np.array([0.0]), problem.load.footprint, nodes)
    zz, xz = sigma[0][0, 0].real, sigma[0][1, 0].real
    assert np.ptp(zz) < 1e-13 * abs(zz[0]) and np.ptp(xz) < 1e-13 * abs(zz[0])
    K = slab_kernel(s, [2.0, 10.0], {0: 1.0, 1: 1.0}, grid=SMALL, refine=1, check_mesh=False)
    assert K.transmitted == pytest.approx(zz[0] / problem.load.injected_force[1], rel=1e-12)
    assert 0 < K.transmitted < 1  # the absorbing bottom takes what comes through


def test_bad_input():
    s = _slab(SIX, 5.0, {0: 2.0, 1: 2.0})
    with pytest.raises(TypeError, match="slab must be a NonlinearSlab"):
        slab_kernel(fx.sixfold(2.0), [1.0])
    with pytest.raises(ValueError, match="has not converged"):
        slab_kernel(dataclasses.replace(s, status="not converged"), [1.0])
    with pytest.raises(ValueError, match="not ingoing at the top plate"):
        slab_kernel(s, [1.0], {3: 1.0})
    with pytest.raises(ValueError, match="must be finite"):
        slab_kernel(s, [1.0], {0: float("nan")})
    with pytest.raises(ValueError, match="finite"):
        slab_kernel(s, [1.0], np.array([np.nan, 1.0]))
    with pytest.raises(ValueError, match=r"z must lie in \[0, depth\]"):
        slab_kernel(s, [6.0])
    with pytest.raises(ValueError, match="refine must"):
        slab_kernel(s, [1.0], refine=0)
    with pytest.raises(TypeError, match="extrapolate"):
        slab_kernel(s, [1.0], extrapolate="yes")
    with pytest.raises(TypeError, match="progress"):
        slab_kernel(s, [1.0], progress=1)
    with pytest.raises(TypeError, match="the depth is the slab's"):
        response.kernel(s, [1.0], [2.0], "needle-f0")
    with pytest.raises(TypeError, match="the window and the bottom are the slab's"):
        response.kernel(s, [1.0], g_bottom=[0.0, 0.0])
    e = _slab(EIGHT, 2.0, preset("BC1"), "mirror", (-2, 6))
    with pytest.raises(TypeError, match=r"\(n, m\) pairs"):
        slab_kernel(e, [1.0], {0: 1.0})
    with pytest.raises(ValueError, match="outside the window"):
        slab_kernel(e, [1.0], {(0, 9): 1.0})


def test_mirror_image_sub_network_reuses_the_factorisation(monkeypatch):
    """8-fold BC1: the two sub-networks are mirror images and the state is symmetric, so
    one LU per k serves both (the image's matrix is conj(A(k))). With the reuse switched
    off the separate solves give the same stresses, shear included (measured 8e-16)."""
    import response.bvp.boxlinear as boxlinear

    s = _slab(EIGHT, 2.0, preset("BC1"), "mirror", (-2, 6))
    problem = slab_load(s, {(0, 5): 1.0, (1, 5): 0.5})  # unequal: shear in the response
    z, k = np.array([0.3, 1.0, 2.0]), np.array([0.0, 2.0])
    shared = problem.boxes(s.z, s.P)
    monkeypatch.setattr(boxlinear, "MIRROR_RTOL", -1.0)  # no state counts as symmetric
    separate = problem.boxes(s.z, s.P)
    assert [b.mirrored for b in shared] == [(False, True)] and len(separate) == 2
    ours = box_spectrum(shared, k, problem.load.footprint, z)[0]
    theirs = box_spectrum(separate, k, problem.load.footprint, z)[0]
    assert np.abs(theirs[1]).max() > 5e-3 * np.abs(theirs[0]).max()  # measured 1.1e-2
    assert np.abs(ours - theirs).max() < 1e-13 * np.abs(theirs).max()


@pytest.mark.parametrize(
    "star, depth, top, bottom, load, levels",
    [
        (EIGHT, 2.0, preset("BC1"), "mirror", {(0, 5): 1.0, (1, 5): 0.5}, (-2, 6)),
        (SIX, 10.0, {0: 2.0, 1: 3.0}, "reflecting", {0: 1.0, 1: 0.5}, None),
        (SIX, 10.0, {0: 2.0, 1: 3.0}, None, {0: 1.0, 1: 1.0}, None),
    ],
)
def test_staircase_elimination_equals_sparse_lu(star, depth, top, bottom, load, levels):
    """The node-by-node dense elimination and SuperLU (COLAMD) solve the same systems:
    the stresses agree to rounding, mirror image and specular bottom included (measured
    3.5e-15, 6.5e-15, 2.3e-15 of the largest), and the staircase's plate and equation
    residuals are rounding (measured at most 8.9e-15)."""
    problem = slab_load(_slab(star, depth, top, bottom, levels), load)
    boxes = problem.boxes(*problem.mesh(2))
    z, k = np.array([0.3, depth / 2, depth]), np.array([0.0, 0.7, 3.0])
    fast = box_spectrum(boxes, k, problem.load.footprint, z, solver="staircase")
    ref = box_spectrum(boxes, k, problem.load.footprint, z, solver="superlu")
    assert np.abs(fast[0] - ref[0]).max() < 1e-12 * np.abs(ref[0]).max()
    assert max(fast[1].max(), fast[2].max()) < 1e-12
    with pytest.raises(ValueError, match="solver must be one of"):
        box_spectrum(boxes, k, problem.load.footprint, z, solver="dense")


def test_comparison_script_records_and_resumes(tmp_path):
    """examples/realslab_comparison.py on its quick 6-fold case (d = 4): one record with
    both kernels' peaks at every depth, force balance to rounding in both, and a rerun
    that finds the record computes nothing more."""
    import json
    import os
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    out = tmp_path / "c.jsonl"
    argv = [sys.executable, str(root / "examples/realslab_comparison.py"), "--quick"]
    argv += ["--cases", "6-fold-a2-absorbing", "--out", str(out)]
    argv += ["--figures", str(tmp_path / "fig"), "--cache", str(tmp_path / "cache")]
    env = {**os.environ, "PYTHONPATH": str(root)}
    for _ in range(2):
        subprocess.run(argv, check=True, env=env, capture_output=True, timeout=300)
    (record,) = [json.loads(line) for line in out.read_text().splitlines()]
    assert record["status"] == "unique" and record["near"] is True
    assert [len(r["real"]) > 0 and len(r["homogeneous"]) > 0 for r in record["rows"]] == [True] * 3
    for kind in ("real", "homogeneous"):
        assert record["errors"][kind]["force_balance"] < 1e-12
    assert (tmp_path / "fig" / "6-fold-a2-absorbing.png").stat().st_size > 1000


def test_refinement_is_capped_by_the_size_limit(monkeypatch):
    """The default refinement takes at most the cuts whose linear problem fits MAX_WORK
    (the 8-fold BC1 slab at d = 50 asked for 16 cuts, 2081 nodes, and was refused)."""
    import fixedpoints.nonlinear.mesh as mesh
    from response.kernels.realslab import _largest_refine

    problem = slab_load(_slab(SIX, 5.0, {0: 2.0, 1: 2.0}), "needle")
    nodes, K = problem.slab.z.size, max(c.size for c in problem.components)
    monkeypatch.setattr(mesh, "MAX_WORK", float((nodes - 1) * 3 + 1) * K**3)
    assert _largest_refine(problem, 10) == 3 and _largest_refine(problem, 2) == 2
    monkeypatch.setattr(mesh, "MAX_WORK", 1.0)
    assert _largest_refine(problem, 10) == 1


def test_interpolation_to_the_depths_is_cubic():
    """The node values reach the depths by cubics through four nodes: exact for a cubic
    on an uneven mesh (to rounding, measured 3.8e-16), the ends included, weights summing
    to one (k = 0 stresses, the same at every node, stay the same), and fourth order for
    a smooth function on a graded mesh (measured error ratios 15.5, 15.8 per halving)."""
    from response.bvp.boxlinear import _interpolation

    z = np.cumsum(np.r_[0.0, np.linspace(0.05, 0.5, 30)])
    z_out = np.linspace(0.0, z[-1], 57)
    Q = _interpolation(z, z_out)
    cubic = lambda t: 2 - t + 0.3 * t**2 - 0.05 * t**3  # noqa: E731
    assert np.abs(Q @ cubic(z) - cubic(z_out)).max() < 1e-12 * np.abs(cubic(z_out)).max()
    assert np.abs(Q.sum(axis=1) - 1).max() < 1e-14
    errors = []
    for n in (40, 80, 160):
        s = np.linspace(0.0, 3.0, n + 1)
        nodes = s + 0.2 * s**2  # graded
        t = np.linspace(0.0, nodes[-1], 4001)
        errors.append(np.abs(_interpolation(nodes, t) @ np.sin(nodes) - np.sin(t)).max())
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.all((14 < ratios) & (ratios < 18))
