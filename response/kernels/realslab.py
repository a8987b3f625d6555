"""The real-slab kernel: the linear response about the ``z``-dependent state the plates make.

:func:`slab_kernel` is what :func:`response.kernel` does with a
:class:`~fixedpoints.nonlinear.NonlinearSlab`. The slab's state ``P(z)`` is
linearised with the ``x``-gradients restored, ``C du/dz + i k S u = J(P(z)) u``,
and solved at each wavenumber on the box scheme's mesh and on every other node
of it, extrapolated to fourth order (:func:`richardson`;
:mod:`response.bvp.boxlinear`), with the plates' own conditions for the
perturbation: the load on the downward chains at the top; at the bottom zero
(absorbing or prescribed densities), the mirror image of the load (a
``"mirror"`` bottom, whose densities are the top's reflected) or the specular
reflection of the perturbation (``"reflecting"``). The grids, the inverse FFT
and the record are those of the homogeneous kernel
(:func:`response.kernels.planning.plan_grids` with a cache whose ``solve`` is
the box scheme, :func:`response.kernels.assembly.assemble`,
:class:`~response.kernels.result.Kernel`). :func:`collocation_spectrum` solves
the same problem by Chebyshev collocation with ``z``-dependent coefficients
(:func:`response.bvp.collocation.solve_collocation`), the independent check.
"""

from __future__ import annotations

import dataclasses
import functools
import warnings
from collections.abc import Mapping

import numpy as np

from fixedpoints.boltzmann import jacobian
from fixedpoints.fixedpoint import FixedPoint
from fixedpoints.linear import Transport, transport
from fixedpoints.nonlinear.mesh import size_problem
from fixedpoints.nonlinear.plates import chain_index, mirror_plate
from fixedpoints.nonlinear.record import NonlinearSlab
from fixedpoints.nonlinear.slab import _components
from fixedpoints.validate import boolean, depths, instance, integer, real, tolerance
from response.bvp.boxlinear import LinearBox, box_spectrum, linear_boxes, refined_mesh
from response.bvp.collocation import solve_collocation
from response.bvp.loads import Load, make_load
from response.bvp.wavenumbers import WavenumberSolution

from .build import DEFAULT_TOL, WINDOW_SAMPLE, _check_point_load, assemble_kernel
from .grids import Grid, PerDepthGrid, UniformGrid
from .planning import plan_grids
from .result import Kernel, KernelErrors, KernelWarning
from .spectra import SpectrumCache

__all__ = [
    "MAX_REFINE",
    "MESH_SAFETY",
    "SlabProblem",
    "collocation_spectrum",
    "richardson",
    "slab_kernel",
    "slab_load",
]

#: Most cuts of each mesh interval (the linear problem's cost grows with them).
MAX_REFINE = 64

#: Factor on the sampled Richardson estimate of the mesh error. Measured against the
#: exact homogeneous kernel of slabs sitting on a fixed point: the true error was 1.07
#: to 1.6 times the unscaled estimate (6-fold a = 2, d = 10, refine 1 and 4; 8-fold
#: j = 1, p = 10 on m = -11..3, d = 5, refine 1); extrapolated on the 6-fold slab's
#: mesh 1.76 times (1.5e-5 against 8.6e-6), 0.35 times with two cuts; the 8-fold BC1
#: slab at d = 20 (benchmarks/realslab_mesh.py), unextrapolated, 0.71 times.
MESH_SAFETY = 2.0


@dataclasses.dataclass(frozen=True, eq=False)
class SlabProblem:
    """The linearised slab at one load: its mesh, the state on it and the perturbation's plates.

    Attributes
    ----------
    slab : NonlinearSlab
        The state.
    plate : Transport
        The operator at the top plate's densities ``P(0)``: the load's chain
        order (``Transport.down``) and, with ``J`` replaced depth by depth, the
        collocation route's ``M(k, z)``.
    load : Load
        The load (``g`` over ``plate.down``).
    g_top, g_bottom : ndarray, shape (n_dirs, n_levels)
        Perturbation of the ingoing densities for a unit footprint.
    reflect : ndarray or None
        The specular bottom's map.
    components : list of ndarray
        The closed sub-networks (all chains together for a specular bottom).
    """

    slab: NonlinearSlab
    plate: Transport
    load: Load
    g_top: np.ndarray
    g_bottom: np.ndarray
    reflect: np.ndarray | None
    components: list[np.ndarray]

    def mesh(self, refine: int) -> tuple[np.ndarray, np.ndarray]:
        """The slab's mesh cut ``refine`` times and the state on it (linear between nodes)."""
        return refined_mesh(self.slab.z, self.slab.P, refine)

    def boxes(self, z: np.ndarray, P: np.ndarray) -> list[LinearBox]:
        """The linearised box scheme about the state ``P`` on the mesh ``z``."""
        s = self.slab
        return linear_boxes(
            s.star, s.m, z, P, self.components, self.g_top, self.g_bottom, self.reflect
        )


def _plate_transport(slab: NonlinearSlab) -> Transport:
    """The transport operator at the top plate's state ``P(0)`` (the load's chain order)."""
    state = FixedPoint(
        star=slab.star,
        family="nonlinear slab",
        label=f"{slab.label} (state at z = 0)",
        params={},
        m=slab.m,
        P=slab.P[0],
    )
    return transport(state, "conservative" if slab.star.level_shift else "truncate")


def _mapping_load(slab: NonlinearSlab, spec: Mapping) -> np.ndarray:
    """A plate mapping ``{(n, m): weight}`` (6-fold ``{n: weight}``) as an array (n_dirs, M).

    Raises
    ------
    TypeError
        For keys that are not (pairs of) integers, or weights that are not real numbers.
    ValueError
        For a non-finite weight, a level outside the slab's window, or a chain
        that is not ingoing (downward) at the top plate.
    """
    star, m = slab.star, slab.m
    out = np.zeros((star.n_dirs, m.size))
    for key, value in spec.items():
        if star.level_shift:
            if not (isinstance(key, tuple) and len(key) == 2):
                raise TypeError(f"load keys must be (n, m) pairs (4N-fold model), got {key!r}")
            n, level = integer(key[0], "load direction n"), integer(key[1], "load level m")
        else:
            n, level = integer(key, "load direction n"), 0
        i = chain_index(star, n)
        if i not in star.down:
            raise ValueError(
                f"load: direction n = {n} (theta = {np.degrees(star.theta[i]):.4g} deg) is not "
                "ingoing at the top plate; ingoing there are the paper's n in "
                f"{sorted(int((c + 1) % star.n_dirs) for c in star.down)}"
            )
        if not m[0] <= level <= m[-1]:
            raise ValueError(f"load: level m = {level} lies outside the window {m[0]} .. {m[-1]}")
        out[i, level - m[0]] = real(value, f"load[{key!r}]")
    return out


def slab_load(
    slab: NonlinearSlab,
    load: str | Mapping | np.ndarray = "needle",
    *,
    w0: float = 1.0,
    level: int | None = None,
    angle: float = 0.0,
) -> SlabProblem:
    """The linearised slab under a top load (see :func:`slab_kernel` for the arguments).

    Raises
    ------
    TypeError, ValueError
        For a slab that is not a converged solve, and a load as
        :func:`response.bvp.loads.make_load` refuses it (names, arrays) or as
        :func:`_mapping_load` does (mappings).
    """
    instance(slab, "slab", NonlinearSlab)
    if slab.status == "not converged" or not np.all(np.isfinite(slab.P)):
        raise ValueError(
            f"{slab.label}: the slab's solve has not converged (status {slab.status!r}: "
            f"{'; '.join(slab.messages)}); its linear response is not defined"
        )
    star = slab.star
    T = _plate_transport(slab)
    spec = _mapping_load(slab, load) if isinstance(load, Mapping) else load
    ld = make_load(T, spec, w0=w0, level=level, angle=angle)
    g_top = np.zeros(star.n_dirs * slab.m.size)
    g_top[T.active[T.down]] = ld.g
    g_top = g_top.reshape(star.n_dirs, slab.m.size)
    reflect = None
    components = _components(star, slab.m.size)
    g_bottom = np.zeros_like(g_top)
    if slab.bottom == "mirror":
        g_bottom = mirror_plate(star, g_top)  # the bottom's densities follow the top's
    elif slab.bottom == "reflecting":
        reflect = mirror_plate(star, np.arange(star.n_dirs))
        components = [np.arange(g_top.size)]
    return SlabProblem(slab, T, ld, g_top, g_bottom, reflect, components)


class _SlabSpectra(SpectrumCache):
    """The spectrum cache whose wavenumbers are solved by the linearised box scheme.

    With ``coarse`` boxes (every other node of ``boxes``' mesh) each wavenumber is
    solved on both meshes and extrapolated, ``(4 fine - coarse) / 3``
    (:func:`richardson`); ``parts`` keeps both meshes' ``sigma_hat_zz`` by ``k`` for
    the mesh estimate.
    """

    def __init__(
        self,
        T,
        load,
        z,
        depth,
        *,
        boxes: list[LinearBox],
        coarse: list[LinearBox] | None = None,
        unit: float = 1.0,
        progress: bool = False,
    ) -> None:
        super().__init__(T, load, z, depth, unit=unit)
        self.boxes, self.coarse, self.show = boxes, coarse, progress
        self.parts: dict[float, tuple[np.ndarray, np.ndarray]] = {}

    def solve(self, k: np.ndarray) -> WavenumberSolution:
        foot = self.load.footprint
        bar = f"{k.size} wavenumbers" if self.show else None
        sigma, res_bc, res_ode, methods = box_spectrum(self.boxes, k, foot, self.z, progress=bar)
        if self.coarse is not None:
            bar = bar and f"{bar}, every other node"
            other, bc, ode, _ = box_spectrum(self.coarse, k, foot, self.z, progress=bar)
            for i, kk in enumerate(k.tolist()):
                self.parts[kk] = (sigma[0, i], other[0, i])
            sigma = richardson(sigma, other)
            res_bc, res_ode = np.maximum(res_bc, bc), np.maximum(res_ode, ode)
        return WavenumberSolution(k, *sigma, res_bc, res_ode, methods, {"n_k": int(k.size)})


def richardson(fine: np.ndarray, coarse: np.ndarray, order: int = 2) -> np.ndarray:
    """Richardson extrapolation of a scheme of ``order`` from nested meshes ``h`` and ``2 h``.

    ``f_h = f + c h^p + O(h^(p+2))`` (the box scheme is the trapezoidal rule, whose
    error expansion has even powers only) gives
    ``f = (2^p f_h - f_2h) / (2^p - 1) + O(h^(p+2))``: ``(4 f_h - f_2h) / 3`` for the
    second-order scheme, fourth order.
    """
    w = 2.0**order
    return (w * fine - coarse) / (w - 1)


def _mesh_error(
    problem: SlabProblem,
    refine: int,
    solved: WavenumberSolution,
    z: np.ndarray,
    peaks: np.ndarray,
    parts: dict[float, tuple[np.ndarray, np.ndarray]] | None = None,
) -> float:
    """Estimated mesh error of ``sigma_zz(x, z)``, relative to each depth's peak ``peaks``.

    At ``WINDOW_SAMPLE + 1`` of the solved wavenumbers nearest to equal steps from
    0 to the largest solved, the kernel's ``sigma_hat_zz`` is compared with the
    same rule on a mesh twice as coarse, and the difference scaled by the rule's
    order: without extrapolation (``parts`` None) the scheme on every other node
    of the kernel's mesh (the slab's mesh cut ``refine`` times), second order,
    ``|f_h - f_2h| / 3``; with it (``parts``: each ``k``'s ``f_h`` and ``f_2h``)
    the extrapolation of ``f_2h`` and ``f_4h`` (every fourth node, the last node
    kept), fourth order, ``|R(h, 2h) - R(2h, 4h)| / 15``. ``|sigma(x)| <= (1/pi)
    integral_0^inf |sigma_hat(k)| dk`` turns it into a bound in ``x`` (the
    integral by the trapezoidal rule over the sample), times :data:`MESH_SAFETY`.
    """
    live = solved.k[solved.methods != "skipped"]
    want = np.linspace(0.0, live.max(), WINDOW_SAMPLE + 1)
    k = np.unique(live[np.abs(live[None, :] - want[:, None]).argmin(axis=1)])
    rows = np.searchsorted(solved.k, k)
    fine_z, fine_P = problem.mesh(refine)
    step = 2 if parts is None else 4
    keep = np.unique(np.r_[np.arange(0, fine_z.size, step), fine_z.size - 1])
    coarse = problem.boxes(fine_z[keep], fine_P[keep])
    other = box_spectrum(coarse, k, problem.load.footprint, z)[0][0]
    if parts is None:
        diff = np.abs(other - solved.sigma_zz[rows]) / 3
    else:
        twice = np.array([parts[kk][1] for kk in k.tolist()])
        diff = np.abs(richardson(twice, other) - solved.sigma_zz[rows]) / 15
    diff = MESH_SAFETY * diff
    bound = (diff.sum(axis=0) if k.size == 1 else np.trapezoid(diff, k, axis=0)) / np.pi
    return float(np.max(np.where(peaks > 0, bound / np.where(peaks > 0, peaks, 1.0), 0.0)))


def slab_kernel(
    slab: NonlinearSlab,
    z: np.ndarray | None = None,
    load: str | Mapping | np.ndarray = "needle",
    *,
    tol: float = DEFAULT_TOL,
    grid: Grid | None = None,
    w0: float = 1.0,
    level: int | None = None,
    angle: float = 0.0,
    rtol: float | None = None,
    refine: int | None = None,
    extrapolate: bool | None = None,
    check_mesh: bool = True,
    normalise: bool = True,
    progress: bool = False,
) -> Kernel:
    """The stress response kernel about a nonlinear slab's state (the real-slab kernel).

    Parameters
    ----------
    slab : NonlinearSlab
        A converged solve of :func:`fixedpoints.nonlinear_slab` (any status
        but ``"not converged"``); its depth, window, mesh and bottom kind are used.
    z : array_like, optional
        Depths in ``[0, d]``; default 100 depths ``d/100 .. d``.
    load : mapping, {"needle", "needle-f0", "tilted", "proportional"} or array_like
        A plate mapping ``{(n, m): weight}`` in the paper's indexing (6-fold
        ``{n: weight}``; :mod:`fixedpoints.nonlinear.plates`), on downward
        chains and levels of the slab's window, weights real (of either
        sign); or a load of :func:`response.bvp.loads.make_load` for the
        state at the top plate: ``"needle"`` at its most stress-carrying
        level, ``"proportional"`` to its downward densities (the plate's own
        prescribed densities), an array over ``Transport.down`` or of shape
        ``(n_dirs, n_levels)``.
    tol, grid, w0, level, angle, rtol, normalise
        As for the homogeneous kernel (:func:`response.kernels.build.kernel`).
    refine : int, optional
        Cut each interval of the slab's mesh into ``refine`` equal ones (at
        most ``MAX_REFINE``) for the linear problem, the densities
        interpolated linearly (1: the slab's mesh, where ``k = 0`` is the
        exact derivative of the discrete nonlinear solution). Default: the
        slab's mesh, extrapolated, and if its mesh error exceeds ``tol`` the
        kernel once more on the slab's mesh cut
        ``r = 2 ceil((2 errors.mesh / tol)^(1/4) / 2)`` times (fourth order,
        aiming at ``tol / 2``; even, so that both meshes keep the slab's
        nodes, where the interpolated state has its kinks), or the most
        (even) cuts the size limit allows
        (:func:`fixedpoints.nonlinear.mesh.size_problem`; then the mesh error
        stays above ``tol`` and is warned of); the mesh error is then always
        estimated.
    extrapolate : bool, optional
        Solve every wavenumber on the kernel's mesh and on every other node of
        it and extrapolate, ``(4 f_h - f_2h) / 3`` (:func:`richardson`: the box
        scheme's error is even in ``h``, so fourth order, for 1.5 times one
        mesh's cost). Default: True, unless ``refine`` is given (then the one
        mesh, as asked).
    check_mesh : bool
        Estimate the mesh error (``errors.mesh``, relative to each depth's
        peak of ``sigma_zz``): the same rule on a mesh twice as coarse at
        ``WINDOW_SAMPLE + 1`` solved wavenumbers, the difference scaled by
        the rule's order (:func:`_mesh_error`) and integrated over ``k`` into
        a bound in ``x``; a :class:`KernelWarning` when it exceeds ``tol``.
    progress : bool
        Show a progress bar over each batch of wavenumbers (tqdm).

    Returns
    -------
    Kernel
        With ``fixed_point`` the slab (the background state); ``errors.window``
        is None (the window is the slab's, checked by the slab itself);
        ``settings.refine`` and ``settings.extrapolated`` say which mesh.

    Raises
    ------
    TypeError
        For a ``slab`` that is not a NonlinearSlab, and arguments of the wrong type.
    ValueError
        For a slab whose solve has not converged, a load on chains that are
        not ingoing at the top, NaN or infinite weights, depths outside
        ``[0, d]``, a linear problem too big to solve
        (:func:`fixedpoints.nonlinear.mesh.size_problem`), and as the
        homogeneous kernel does.
    """
    problem = slab_load(slab, load, w0=w0, level=level, angle=angle)
    depth = float(slab.depth)
    z = np.linspace(depth / 100, depth, 100) if z is None else depths(z, depth)
    tol = tolerance(tol)
    rtol = tol if rtol is None else tolerance(rtol, "rtol")
    grid = (
        PerDepthGrid(tol) if grid is None else instance(grid, "grid", (UniformGrid, PerDepthGrid))
    )
    if refine is not None:
        refine = integer(refine, "refine", lo=1, hi=MAX_REFINE)
    extrapolate = refine is None if extrapolate is None else boolean(extrapolate, "extrapolate")
    check_mesh = boolean(check_mesh, "check_mesh")
    normalise = boolean(normalise, "normalise")
    progress = boolean(progress, "progress")
    _check_point_load(problem.load, z, grid)
    settings = (z, grid, tol, rtol, normalise, progress)
    if refine is not None:
        K = _compute(problem, refine, extrapolate, check_mesh, *settings)
    else:
        # The slab's mesh first; a rule of order p with mesh error e asks for
        # (2 e / tol)^(1/p) cuts to reach tol / 2.
        K = _compute(problem, 1, extrapolate, True, *settings)
        if K.errors.mesh > tol:
            p = 4 if extrapolate else 2
            r = int(np.ceil((2 * K.errors.mesh / tol) ** (1 / p)))
            r = _largest_refine(problem, min(MAX_REFINE, r + r % 2 if extrapolate else r))
            if extrapolate:
                r -= r % 2
            if r > 1:  # else the slab's mesh is all that fits: its mesh error is warned of
                K = _compute(problem, r, extrapolate, True, *settings)
    _warn_slab(slab, K.errors, tol, rtol)
    return K


def _largest_refine(problem: SlabProblem, wanted: int) -> int:
    """``wanted``, or the most cuts whose linear problem fits the size limit
    (:func:`fixedpoints.nonlinear.mesh.size_problem`; at least 1)."""
    unknowns = max(c.size for c in problem.components)
    r = wanted
    while r > 1 and size_problem((problem.slab.z.size - 1) * r + 1, unknowns, "the slab"):
        r -= 1
    return r


def _compute(
    problem: SlabProblem,
    refine: int,
    extrapolate: bool,
    check_mesh: bool,
    z: np.ndarray,
    grid: Grid,
    tol: float,
    rtol: float,
    normalise: bool,
    progress: bool,
) -> Kernel:
    """The kernel on the slab's mesh cut ``refine`` times, extrapolated from every
    other node of it or not (see :func:`slab_kernel`)."""
    slab, ld = problem.slab, problem.load
    depth = float(slab.depth)
    nodes = (slab.z.size - 1) * refine + 1
    unknowns = max(c.size for c in problem.components)
    if why := size_problem(nodes, unknowns, f"the linearised {slab.star.n_dirs}-fold slab"):
        raise ValueError(why + " (each wavenumber is one such factorisation)")
    fine_z, fine_P = problem.mesh(refine)
    boxes = problem.boxes(fine_z, fine_P)
    coarse = problem.boxes(fine_z[::2], fine_P[::2]) if extrapolate else None
    cache, grids = plan_grids(
        grid,
        problem.plate,
        ld,
        z,
        depth,
        spectra=_SlabSpectra,
        leak="double",
        boxes=boxes,
        coarse=coarse,
        progress=progress,
    )
    parts = cache.parts if extrapolate else None
    return assemble_kernel(
        slab,
        ld,
        problem.plate,
        cache,
        grids,
        depth=depth,
        z=z,
        grid=grid,
        tol=tol,
        rtol=rtol,
        normalise=normalise,
        mesh_error=(lambda spec, peaks: _mesh_error(problem, refine, spec, z, peaks, parts))
        if check_mesh
        else None,
        window=(int(slab.m[0]), int(slab.m[-1])),
        matrix_size=int(unknowns),
        subnetworks=tuple(int(b.chains.size) for b in boxes),
        refine=refine,
        extrapolated=extrapolate,
    )


def _warn_slab(slab: NonlinearSlab, errors: KernelErrors, tol: float, rtol: float) -> None:
    """A :class:`KernelWarning` for a mesh error above ``tol``, residuals above ``rtol``,
    or a state whose Newton matrix is near-singular (the response is then magnified)."""
    problems = []
    if errors.mesh is not None and errors.mesh > tol:
        problems.append(
            f"the mesh error of sigma_zz is estimated at {errors.mesh:.2e} of its peak "
            f"(> tol = {tol:g}); pass refine=2 or more, or solve the slab on a finer mesh"
        )
    if not max(errors.residual_bc, errors.residual_ode) <= rtol:
        problems.append(
            f"the linear box systems leave residuals {errors.residual_bc:.2e} (plates) and "
            f"{errors.residual_ode:.2e} (equations), above rtol = {rtol:g}"
        )
    if slab.status in ("singular", "non-unique"):
        problems.append(
            f"the slab's status is {slab.status!r} (Newton matrix sigma_min / max|J| = "
            f"{slab.convergence.get('sigma_min', float('nan')):.2g}): its linear response "
            "is that of a state free to move, magnified near the singularity"
        )
    for text in problems:
        warnings.warn(f"{slab.label}: {text}", KernelWarning, stacklevel=3)


def collocation_spectrum(
    problem: SlabProblem, k: np.ndarray, z: np.ndarray, *, n_points: int = 12
) -> np.ndarray:
    """``sigma_hat_ab(k, z)`` by Chebyshev collocation with ``z``-dependent coefficients.

    ``du_a/dz = M(k, z) u_a`` with ``M(k, z)`` the operator of
    :mod:`fixedpoints.linear` at the state ``P(z)`` (horizontal chains
    eliminated by their Schur complement at each depth), ``P`` interpolated
    linearly between the slab's nodes, one collocation subinterval per
    interval of the slab's mesh (``P`` is linear on each, so the coefficients
    are smooth there and the collocation converges spectrally);
    ``sigma_hat = w_eff(k, z) . u_a`` (:meth:`fixedpoints.linear.Transport.weights`).
    Independent of the box scheme: no box rows, no Newton matrix.

    Returns
    -------
    ndarray, shape (3, len(k), len(z)), complex

    Raises
    ------
    ValueError
        For a specular bottom (its rows ``u_up(d) = u_partner(d)`` are no
        prescribed values, which the collocation solver takes).
    """
    if problem.reflect is not None:
        raise ValueError("collocation_spectrum takes prescribed bottom rows, not a specular bottom")
    s, T = problem.slab, problem.plate
    flat = s.P.reshape(s.z.size, -1)
    closure = "conservative" if s.star.level_shift else "truncate"

    @functools.cache
    def at(depth_: float) -> Transport:  # the operator at one depth, shared by every k
        P = np.array([np.interp(depth_, s.z, flat[:, c]) for c in range(flat.shape[1])])
        J = jacobian(s.star, P.reshape(s.P.shape[1:]), closure).toarray()
        return dataclasses.replace(T, J=J)

    g_top = problem.g_top.ravel()[T.active[T.down]]
    g_bot = problem.g_bottom.ravel()[T.active[T.up]]
    z = np.asarray(z, dtype=float)
    out = np.zeros((3, len(k), z.size), dtype=complex)
    for i, kk in enumerate(np.asarray(k, dtype=float).tolist()):
        ph = float(problem.load.footprint(kk))

        def M(zs: np.ndarray, kk=kk) -> np.ndarray:
            return np.stack([at(zz).matrices(kk)[0] for zz in zs])

        sol = solve_collocation(
            M,
            s.depth,
            z,
            top=T.down,
            g_top=ph * g_top,
            bottom=T.up,
            g_bottom=ph * g_bot,
            n_points=n_points,
            breakpoints=s.z,
        )
        for j, zz in enumerate(z.tolist()):
            out[:, i, j] = at(zz).weights(kk)[0] @ sol.u[j]
    return out
