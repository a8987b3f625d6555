"""The ``x``-independent nonlinear slab: which homogeneous fixed point do plate conditions select?

:func:`nonlinear_slab` solves ``cos(theta_n) dP[n,m]/dz = F[n,m](P)`` on
``0 <= z <= d`` with the ingoing densities prescribed at the plates (Socolar
2003, "Remark on boundary conditions"), by two routes through the same box
scheme (:mod:`fixedpoints.nonlinear.boxscheme`): Newton with continuation (from a
homogeneous state, first in the plate data on a short slab, then in depth)
and pseudo-transient relaxation of the full slab from rest (on the mesh with twice the
spacing: it checks which solution is selected). It reports the
stresses against depth (``sigma_zz`` and ``sigma_xz`` are constant to the
residual of the solve), the nearest homogeneous fixed point at each depth
(:mod:`fixedpoints.nonlinear.nearest`), the fixed point the bulk approaches, the
boundary-layer thicknesses (:mod:`fixedpoints.nonlinear.selection`), and whether the
answer is unique, on a window of levels chosen and checked at both ends
(:mod:`fixedpoints.nonlinear.window`) and a mesh whose size is checked before it is
built (:mod:`fixedpoints.nonlinear.mesh`).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Mapping
from dataclasses import replace
from typing import Any

import numpy as np

from fixedpoints.families import isotropic, sixfold
from fixedpoints.fixedpoint import FixedPoint
from fixedpoints.star import Star
from fixedpoints.validate import boolean, positive, tolerance

from .boxscheme import BoxProblem, SolveInfo, newton, relax, smallest_singular_value
from .mesh import size_problem, slab_mesh
from .nearest import fit_fixed_points
from .plates import BOTTOM_KINDS, mirror_plate, plate_densities, plate_kind
from .record import NonlinearSlab
from .selection import bulk_and_layers, drifting, transition
from .subnetworks import _components, _mirror_source, _x_mirror
from .window import (
    BULK_KEYS,
    Solve,
    check_ends,
    grow_strong_end,
    initial_window,
    level_share,
    window_message,
)

__all__ = ["NonlinearSlab", "SelectionWarning", "nonlinear_slab"]

#: The two methods must agree to this, relative to the largest density.
AGREE_TOL = 1e-8

#: Newton matrices with sigma_min / max|J| below this are reported as near-singular
#: (measured: 3e-4 to 1e-2 for unique solutions with h_max = 0.5 up to d = 50).
SINGULAR_TOL = 1e-9

#: A transition layer with a Newton matrix below this (sigma_min / max|J|) is free to
#: move: measured 9e-9 (6-fold mirror plates, d = 10) and 1e-17 (d = 20), against
#: 2.6e-7 .. 1.6e-5 for the unique 8-fold BC1 slabs of d = 400 .. 50.
TRANSITION_SINGULAR_TOL = 1e-7

#: Newton from a starting guess (another window, another mesh) gives up after this many
#: iterations and continues from a homogeneous state instead (measured: 0 to 5 from a
#: converged neighbour; from the BC2 slab's state on m_hi = 4 at d = 100, on m_hi = 6,
#: 57 iterations before it stopped without descent).
GUESS_ITERATIONS = 20


class SelectionWarning(UserWarning):
    """The slab's answer is not unique, not converged, the methods disagree, the window has
    not converged, or no fixed point is approached."""


def _relax_from_rest(
    problem: BoxProblem, rest: FixedPoint, tol: float, tell: Callable[[str], None]
) -> tuple[np.ndarray, SolveInfo]:
    """Pseudo-time relaxation of ``problem`` from the homogeneous state ``rest`` at every node.

    One mechanism for both uses of :func:`relax` here: the solver where the continuation
    failed (the slab's mesh) and the selection check (the mesh with twice the spacing).
    """
    start = problem.pack(np.repeat(rest.P[None], problem.z.size, axis=0))
    x, info = relax(problem, start, tol=tol)
    tell(
        f"relaxation: {info.iterations} steps, {info.factorisations} factorisations, "
        f"residual {info.residual:.1e}"
    )
    return x, info


def _start(star: Star, m: np.ndarray, top: np.ndarray) -> FixedPoint:
    """The homogeneous state the continuation starts from.

    6-fold: the isotropic point ``a = 1``. 4N-fold: the isotropic point whose
    density on the strongest loaded level is ``1/e`` (``p = e^(2^-m)``).
    """
    if not star.level_shift:
        return sixfold(1.0)
    loaded = np.flatnonzero(top.max(axis=0) > 0)
    m_top = int(m[loaded[-1]]) if loaded.size else int(m[-1]) - 2
    fp = isotropic(star.n_dirs // 4, math.exp(2.0**-m_top), s=star.s)
    return fp.with_window(int(m[0]), int(m[-1]))


def _remap(z_old: np.ndarray, P_old: np.ndarray, z_new: np.ndarray) -> np.ndarray:
    """Densities ``P_old`` on the mesh ``z_old`` interpolated onto ``z_new``, column by column.

    Onto a deeper slab (the continuation in depth) both plates' layers are kept
    and the middle is filled with the densities at ``d_old / 2``; onto a slab
    of the same depth (``z_new[-1] == z_old[-1]``) every query depth is
    ``z_new`` itself, so this is plain linear interpolation.
    """
    d_old, d_new = z_old[-1], z_new[-1]
    zq = np.where(
        z_new <= d_old / 2,
        z_new,
        np.where(z_new >= d_new - d_old / 2, z_new - (d_new - d_old), d_old / 2),
    )
    flat = P_old.reshape(z_old.size, -1)
    out = np.stack([np.interp(zq, z_old, flat[:, k]) for k in range(flat.shape[1])], axis=1)
    return out.reshape((z_new.size,) + P_old.shape[1:])


def _continue(
    problem_at: Callable[[np.ndarray, np.ndarray, np.ndarray], BoxProblem],
    star: Star,
    m: np.ndarray,
    top: np.ndarray,
    bottom: np.ndarray,
    depth: float,
    mesh: dict[str, float],
    tol: float,
    tell: Callable[[str], None],
) -> tuple[np.ndarray, np.ndarray, SolveInfo]:
    """Newton with continuation: plate data on a short slab, then depth.

    Returns the densities, their mesh (the last one reached) and what happened;
    ``tell`` hears how far it got after every Newton solve.
    """
    fp = _start(star, m, top)
    d0 = min(depth, 4.0)
    z = slab_mesh(d0, **mesh)
    P = np.repeat(fp.P[None], z.size, axis=0)
    top0 = fp.P * (star.cos > 0)[:, None]
    bot0 = fp.P * (star.cos < 0)[:, None]
    s, ds, steps, lus = 0.0, 1.0, 0, 0
    info = SolveInfo(True, 0, 0.0, "")
    # Plate data: (1 - s) * the start's ingoing densities + s * the given ones.
    while s < 1.0:
        s_try = min(1.0, s + ds)
        pr = problem_at(z, (1 - s_try) * top0 + s_try * top, (1 - s_try) * bot0 + s_try * bottom)
        x, info = newton(pr, pr.pack(P), tol=tol)
        steps, lus = steps + info.iterations, lus + info.factorisations
        tell(f"plate data {s_try:.3g}/1, Newton iteration {steps}, residual {info.residual:.1e}")
        if info.converged:
            s, P = s_try, pr.full(x)
            ds = min(2 * ds, 1.0)
        else:
            ds /= 4
            if ds < 1e-4:
                stalled = f"continuation in the plate data stalled at s = {s:.4g}"
                return P, z, SolveInfo(False, steps, info.residual, stalled, lus)
    d = d0
    dd = d0
    while d < depth:
        d_try = min(depth, d + dd)
        z_new = slab_mesh(d_try, **mesh)
        pr = problem_at(z_new, top, bottom)
        x, info = newton(pr, pr.pack(_remap(z, P, z_new)), tol=tol)
        steps, lus = steps + info.iterations, lus + info.factorisations
        tell(f"depth {d_try:.4g}/{depth:g}, Newton iteration {steps}, residual {info.residual:.1e}")
        if info.converged:
            d, z, P = d_try, z_new, pr.full(x)
            dd *= 2
        else:
            dd /= 4
            if dd < 1e-2:
                stalled = f"continuation in depth stalled at d = {d:.4g}"
                return P, z, SolveInfo(False, steps, info.residual, stalled, lus)
    return P, z, SolveInfo(True, steps, info.residual, "converged", lus)


def _plates(
    star: Star, top, bottom, m: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Ingoing densities at both plates on the window ``m``, and a specular plate's map."""
    P_top = plate_densities(star, top, m, "top")
    if not P_top.any():
        raise ValueError("top must prescribe at least one positive ingoing density")
    if isinstance(bottom, str):
        P_bot = mirror_plate(star, P_top) if bottom == "mirror" else np.zeros_like(P_top)
        if bottom == "reflecting":
            return P_top, P_bot, mirror_plate(star, np.arange(star.n_dirs))
        return P_top, P_bot, None
    return P_top, plate_densities(star, bottom, m, "bottom"), None


def _widen_plates(
    plates: tuple[np.ndarray, np.ndarray, np.ndarray | None], m: np.ndarray, m_new: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """The plate densities on a window ``m_new`` containing ``m``: zero on the new levels."""
    k = int(m[0] - m_new[0])
    out = []
    for P in plates[:2]:
        wide = np.zeros((P.shape[0], m_new.size))
        wide[:, k : k + m.size] = P
        out.append(wide)
    return out[0], out[1], plates[2]


def _newton(
    star: Star,
    m: np.ndarray,
    plates: tuple[np.ndarray, np.ndarray, np.ndarray | None],
    depth: float,
    mesh: dict[str, float],
    tol: float,
    guess: np.ndarray | None = None,
    tell: Callable[[str], None] = lambda text: None,
) -> tuple[np.ndarray, list[tuple[np.ndarray, SolveInfo]]]:
    """Newton on each loaded closed sub-network, on the window ``m`` and the mesh ``mesh``.

    From ``guess`` (densities on that mesh and window) when given, falling back
    to the continuation of :func:`_continue` where Newton from it fails.
    Returns the densities on the mesh (continued to it where the continuation
    stalled) and, per loaded sub-network, its chains and what happened.
    ``tell`` hears how far each Newton solve got. A sub-network whose problem is
    the mirror image (``x -> -x``) of one solved before (:func:`_mirror_source`; the
    8-fold presets' two sub-networks) takes that one's solution reflected, once
    its residual passes ``tol``: no iterations.
    """
    P_top, P_bot, reflect = plates
    M = m.size
    z = slab_mesh(depth, **mesh)
    # A specular plate links each upward chain to a downward one of the other
    # sub-network (4N-fold): solve them together.
    components = [np.arange(star.n_dirs * M)] if reflect is not None else _components(star, M)
    q = _x_mirror(star, M)
    P = np.zeros((z.size, star.n_dirs, M))
    flat = P.reshape(z.size, -1)
    parts: list[tuple[np.ndarray, SolveInfo]] = []
    for chains in components:

        def problem_at(zz, t, b, chains=chains):
            return BoxProblem(star, zz, M, chains, t, b, reflect)

        if not (P_top.ravel()[chains].any() or P_bot.ravel()[chains].any()):
            continue  # an unloaded sub-network stays empty
        pr = problem_at(z, P_top, P_bot)
        src = _mirror_source(q, chains, [c for c, _ in parts], plates)
        if src is not None:
            # the mirror image of a solved sub-network: its solution, reflected
            flat[:, chains] = flat[:, src]
            done = next(i for c, i in parts if np.array_equal(c, np.sort(src)))
            res = float(np.max(np.abs(pr.residual(pr.pack(P))))) / pr.scale
            if res <= tol or not done.converged:
                parts.append((chains, SolveInfo(done.converged, 0, res, done.message, 0)))
                continue
        info = SolveInfo(False, 0, math.inf, "no guess")
        if guess is not None:
            x, info = newton(pr, pr.pack(guess), tol=tol, max_iter=GUESS_ITERATIONS)
            tell(
                f"from a guess, Newton iteration {info.iterations} "
                f"({info.factorisations} factorisations), residual {info.residual:.1e}"
            )
        if not info.converged:
            tried = info
            Pn, zn, info = _continue(problem_at, star, m, P_top, P_bot, depth, mesh, tol, tell)
            x = pr.pack(Pn if info.converged else _remap(zn, Pn, z))
            info = replace(
                info,
                iterations=info.iterations + tried.iterations,
                factorisations=info.factorisations + tried.factorisations,
            )
        flat[:, chains] = x.reshape(z.size, -1)
        parts.append((chains, info))
    return P, parts


def _too_big(star: Star, nodes: int, specular: bool) -> Callable[[np.ndarray], str]:
    """``too_big(m)``: why the slab on the window ``m`` is too big to solve, or ``""``."""

    def too_big(m: np.ndarray) -> str:
        if specular:
            unknowns = star.n_dirs * m.size
        else:
            unknowns = max(c.size for c in _components(star, m.size))
        window = f", levels {m[0]}..{m[-1]}" if star.level_shift else ""
        return size_problem(nodes, unknowns, f"the {star.n_dirs}-fold slab{window}")

    return too_big


def _coarse_solution(
    star: Star,
    m: np.ndarray,
    plates: tuple,
    depth: float,
    mesh: dict[str, float],
    tol: float,
    z: np.ndarray,
    P: np.ndarray,
    tell: Callable[[str], None],
    solved: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, bool]:
    """Newton's solution on the mesh with twice the spacing, on the window ``m``.

    From ``solved`` when given (densities already solved for on that mesh and
    window, the strong end's first solve: Newton stops at once), else from ``P``
    (on the mesh ``z``) interpolated onto it. Returns the densities, that mesh
    and whether Newton converged. The mesh check (:func:`_mesh_errors`) and the
    relaxation's comparison both use it.
    """
    coarse = {k: 2 * v for k, v in mesh.items()}
    z_coarse = slab_mesh(depth, **coarse)
    guess = _remap(z, P, z_coarse) if solved is None else solved
    other, parts = _newton(star, m, plates, depth, coarse, tol, guess, tell)
    return other, z_coarse, all(info.converged for _, info in parts)


def _mesh_errors(
    star: Star,
    m: np.ndarray,
    P: np.ndarray,
    bulk: dict[str, Any],
    coarse: tuple[np.ndarray, np.ndarray, bool],
) -> dict[str, Any]:
    """Changes of ``sigma_zz`` and the bulk from ``P`` to ``coarse``, Newton's solution on
    the mesh with twice the spacing (:func:`_coarse_solution`)."""
    other, z_coarse, converged = coarse
    if not converged:
        return {"mesh_error_sigma_zz": math.inf}
    s_zz = float(star.stress(m, P[:1])[0][0])
    other_zz = float(star.stress(m, other[:1])[0][0])
    other_bulk, _ = bulk_and_layers(fit_fixed_points(star, m, other), z_coarse)
    keys = [k for k in BULK_KEYS if k in bulk]
    return {
        "mesh_error_sigma_zz": abs(other_zz - s_zz) / abs(s_zz),
        "mesh_error_bulk": {k: float(abs(other_bulk.get(k, np.nan) - bulk[k])) for k in keys},
    }


def nonlinear_slab(
    model: Star,
    depth: float,
    top: Mapping | np.ndarray,
    bottom: Mapping | np.ndarray | str | None = None,
    *,
    levels: tuple[int, int] | None = None,
    window_tol: float = 1e-4,
    h_min: float = 0.05,
    h_max: float = 0.5,
    tol: float = 1e-12,
    check: bool = True,
    relax_check: bool = True,
    progress: Callable[[str], None] | None = None,
) -> NonlinearSlab:
    """Solve the ``x``-independent nonlinear slab and find the fixed point its bulk selects.

    Parameters
    ----------
    model : Star
        :func:`fixedpoints.sixfold_star` or :func:`fixedpoints.fourfold_star`.
    depth : float
        Slab thickness ``d > 0`` (units of ``lambda``).
    top : mapping or ndarray
        Ingoing (downward) densities at ``z = 0``: ``{(n, m): value}``
        (6-fold: ``{n: value}``) in the paper's indexing, ``theta_n = (n -
        1/2) pi/(2N)`` with ``n`` modulo ``4N``, so ``n = 0, 1`` are the two
        downward directions next to the vertical (array index
        ``(n - 1) mod n_dirs``; :mod:`fixedpoints.nonlinear.plates`), or an array of
        shape ``(n_dirs, len(levels))``. Densities not given are zero; each
        at most ``MAX_DENSITY = 1e6``.
    bottom : mapping, ndarray, "mirror", "reflecting" or None
        Ingoing (upward) densities at ``z = d`` as for ``top``; ``None``: an
        absorbing bottom (all zero); ``"mirror"``: the reflection of ``top``
        through the horizontal (the paper's BC1/BC2 bottoms); ``"reflecting"``:
        a specular plate, each upward chain leaves with the density of the
        downward chain with the same angle that arrives there.
    levels : (int, int), optional
        The window ``(m_lo, m_hi)`` (4N-fold only), solved on as given.
        Default (:mod:`fixedpoints.nonlinear.window`): from the strongest
        loaded level ``m*``, ``m_lo`` the level where
        ``xi^(m_lo - m*) < window_tol``; ``m_hi`` from ``m* + 3`` up, until the
        converged slab's top level carries less than ``window_tol`` of the
        largest level stress ``f_m sum_n P[n, m]`` (searched on the mesh with
        twice the spacing, then checked on the slab's own).
    window_tol : float
        Stress tolerance of the window at both ends: where the default window
        ends, and how much the window check may change ``sigma_zz`` (relative)
        and the bulk parameters (relative to ``max(1, |value|)``).
    h_min, h_max : float
        Mesh spacing at the plates and in the bulk
        (:func:`fixedpoints.nonlinear.mesh.slab_mesh`).
    tol : float
        Residual tolerance of both solvers, relative to the largest prescribed density.
    relax_check : bool
        Also solve by pseudo-transient relaxation from rest and compare
        (default), on the mesh with twice the spacing against Newton's solution
        there (``methods_difference``; Notes). With ``False`` only Newton runs,
        and the methods are not compared.
    check : bool
        Also solve (Newton, from the solution) on the mesh with twice the
        spacing and (4N-fold) on the window extended by two weak levels and
        by one strong level, and report the changes of ``sigma_zz`` and of the
        bulk parameters in ``convergence`` (``mesh_error_*``,
        ``window_error_weak_*``, ``window_error_strong_*``,
        ``window_converged``).

    progress : callable, optional
        Called with a status line as the solve goes on (the depth the
        continuation tries, its Newton iterations so far and residual; the
        relaxation, at its start and its end; the Newton matrix's smallest
        singular value; the same for the strong end's growth and the ``check``
        re-solves, prefixed by what they are). Each line follows the work it
        reports, so the times between lines are the phases' times
        (``benchmarks/nonlinear_slab.py``). Changes nothing else.
    Returns
    -------
    NonlinearSlab

    Raises
    ------
    TypeError
        For a ``model`` that is not a :class:`~fixedpoints.Star`, ``check`` or
        ``relax_check`` not a bool, ``levels`` not a pair of integers, ``top``
        or ``bottom`` of another kind than documented.
    ValueError
        For a value out of range: ``depth``, the tolerances, the spacings,
        a density (negative, non-finite, above ``MAX_DENSITY``), or a slab
        too big to solve (more than ``MAX_NODES`` mesh nodes, or a Newton step
        of more than ``MAX_WORK`` operations; :mod:`fixedpoints.nonlinear.mesh`),
        refused before anything is solved.

    Warns
    -----
    SelectionWarning
        When the answer is not unique, the Newton matrix is near-singular, a
        method did not converge, the methods disagree, the window has not
        converged at an end, or no fixed point is approached.

    Notes
    -----
    Both solvers use the box scheme of :mod:`fixedpoints.nonlinear.boxscheme` on each
    closed sub-network of chains separately, with the conservative weak-end
    closure of :func:`fixedpoints.boltzmann.rhs`, so ``sigma_zz`` and
    ``sigma_xz`` are constant in ``z`` to the residual. Non-uniqueness is
    looked for three ways: Newton (continuation) and relaxation (from rest)
    reaching different solutions (:data:`AGREE_TOL`); a problem symmetric under the reflection
    ``z -> d - z`` (``bottom`` the mirror of ``top``) whose solution is not
    symmetric, so that its reflection is a second solution; and a Newton
    matrix whose smallest singular value is below :data:`SINGULAR_TOL`.

    The relaxation checks which solution the pseudo-time dynamics select, not
    its accuracy, so it runs on the mesh with twice the spacing (half the cost of
    a factorisation) and is compared there with Newton's solution, which the
    strong end's first solve has already found (the mesh check's, solved once).
    Measured, 8-fold BC1 at ``d = 100``: relaxation and Newton 6e-13 apart there,
    8.6e-13 on the slab's own mesh. A difference above :data:`AGREE_TOL` makes
    the answer ``"non-unique"``, and Newton from the relaxed state on the slab's
    own mesh gives the second solution (``alternatives``) when it ends elsewhere
    than Newton's. Where Newton's continuation fails, the relaxation is the solver
    instead: it runs on the slab's own mesh, Newton restarts from its state, and the
    two are compared there.

    A sub-network whose problem is the mirror image (``x -> -x``) of another's
    (the two 8-fold sub-networks under plates symmetric in ``x``, as the
    presets are) is not solved again: it takes the other's solutions, relaxed
    and Newton's, reflected, and the same ``sigma_min``.
    """
    if not isinstance(model, Star):
        raise TypeError(
            f"model must be a Star (sixfold_star() or fourfold_star(N)), got {type(model).__name__}"
        )
    star = model
    depth = positive(depth, "depth")
    tol = tolerance(tol, "tol")
    window_tol = tolerance(window_tol, "window_tol")
    check = boolean(check, "check")
    relax_check = boolean(relax_check, "relax_check")
    if progress is not None and not callable(progress):
        raise TypeError(f"progress must be callable or None, got {type(progress).__name__}")
    tell = progress if progress is not None else (lambda text: None)

    def checking(what: str) -> Callable[[str], None]:
        return lambda text: tell(f"{what}: {text}")

    plate_kind(top, "top", none=False)
    plate_kind(bottom, "bottom", BOTTOM_KINDS)
    mesh = {"h_min": h_min, "h_max": h_max}
    z_final = slab_mesh(depth, **mesh)  # refuses more than MAX_NODES nodes before building
    m0 = m = initial_window(star, top, levels, window_tol)
    plates0 = plates = _plates(star, top, bottom, m)
    too_big = _too_big(star, z_final.size, plates[2] is not None)
    if why := too_big(m):
        raise ValueError(why)
    label = _label(star, depth, top, bottom)
    newton_iterations = [0, 0]  # Newton steps and factorisations, every solve included

    def count(parts: list[tuple[np.ndarray, SolveInfo]]) -> None:
        newton_iterations[0] += sum(info.iterations for _, info in parts)
        newton_iterations[1] += sum(info.factorisations for _, info in parts)

    def solver(on: dict[str, float], what: str) -> Solve:
        def solve(m_new: np.ndarray, guess: np.ndarray | None) -> tuple[np.ndarray, bool]:
            plates_new = _widen_plates(plates0, m0, m_new)
            told = checking(f"{what}, levels {m_new[0]}..{m_new[-1]}")
            P, parts = _newton(star, m_new, plates_new, depth, on, tol, guess, told)
            count(parts)
            return P, all(info.converged for _, info in parts)

        return solve

    solve = solver(mesh, "strong end")
    messages: list[str] = []
    grow = levels is None and star.level_shift
    guess, window_solves, P_coarse = None, 0, None
    if grow:
        # The strong end is first found on the mesh with twice the spacing (half the
        # nodes, half the cost of a solve), then the slab solved from there.
        coarse = {k: 2 * v for k, v in mesh.items()}
        on_coarse = solver(coarse, "strong end, twice the spacing")
        P_first, ok = on_coarse(m, None)
        if ok:
            strong = grow_strong_end(star, m, P_first, on_coarse, window_tol, too_big)
            m, window_solves, P_coarse = strong.m, strong.solves, strong.P
            plates = _widen_plates(plates0, m0, m)
            guess = _remap(slab_mesh(depth, **coarse), strong.P, z_final)
    P_newton, parts = _newton(star, m, plates, depth, mesh, tol, guess, tell)
    count(parts)
    strong_end = ""
    if grow and all(info.converged for _, info in parts):
        strong = grow_strong_end(star, m, P_newton, solve, window_tol, too_big)
        window_solves, strong_end = window_solves + strong.solves, strong.message
        if strong_end:
            messages.append(strong_end)
        if strong.m.size != m.size:
            m, plates, P_coarse = strong.m, _widen_plates(plates0, m0, strong.m), None
            # converged on this window already: Newton stops at once, giving the parts
            P_newton, parts = _newton(star, m, plates, depth, mesh, tol, strong.P, tell)
    M = m.size
    coarse = {k: 2 * v for k, v in mesh.items()}
    z_coarse = slab_mesh(depth, **coarse)
    P_relax = np.zeros((z_coarse.size,) + P_newton.shape[1:])  # the check's, coarse
    P_rescue = np.zeros_like(P_newton)  # where Newton's continuation failed: fine
    infos: dict[str, list] = {"newton": [], "relax": []}
    sigma_min = np.inf
    q, done, relaxed, rescued = _x_mirror(star, M), [], [], []
    newton_flat, relax_flat = P_newton.reshape(z_final.size, -1), P_relax.reshape(z_coarse.size, -1)
    rescue_flat = P_rescue.reshape(z_final.size, -1)
    for chains, info_n in parts:
        src = _mirror_source(q, chains, done, plates)
        if src is not None:
            # the mirror image of a sub-network done before: its solutions reflected,
            # the same singular values (its Newton matrix is a permutation of that one's)
            for flat in (newton_flat, relax_flat, rescue_flat):
                flat[:, chains] = flat[:, src]
            k = next(i for i, c in enumerate(done) if np.array_equal(c, np.sort(src)))
            for key in ("newton", "relax"):
                infos[key].append(replace(infos[key][k], iterations=0, factorisations=0))
            for kind in (relaxed, rescued):
                if any(np.array_equal(c, np.sort(src)) for c in kind):
                    kind.append(chains)
            done.append(chains)
            continue
        done.append(chains)
        pr = BoxProblem(star, z_final, M, chains, plates[0], plates[1], plates[2])
        info_r = SolveInfo(True, 0, info_n.residual, "not run")
        xn = pr.pack(P_newton)
        if not info_n.converged:
            # Continuation failed: the relaxation is the solver, on the slab's own mesh,
            # and Newton from the relaxed state, so that the Newton matrix at a solution
            # can still be examined.
            tell(f"relaxation of the slab of depth {depth:g} from rest")
            xr, info_r = _relax_from_rest(pr, _start(star, m, plates[0]), tol, tell)
            rescue_flat[:, chains] = xr.reshape(z_final.size, -1)
            rescued.append(chains)
            if info_r.converged:
                messages.append(
                    f"Newton continuation failed ({info_n.message}); "
                    "Newton restarted from the relaxed solution"
                )
                xn, info_n = newton(pr, xr, tol=tol)
        elif relax_check:
            # Which solution the pseudo-time dynamics select, not its accuracy: on the
            # mesh with twice the spacing (half the cost), against Newton's solution there.
            tell(f"relaxation of the slab of depth {depth:g} from rest (twice the spacing)")
            pc = BoxProblem(star, z_coarse, M, chains, plates[0], plates[1], plates[2])
            xr, info_r = _relax_from_rest(pc, _start(star, m, plates[0]), tol, tell)
            relax_flat[:, chains] = xr.reshape(z_coarse.size, -1)
            relaxed.append(chains)
        if info_n.converged:
            sigma_min = min(sigma_min, smallest_singular_value(pr, xn))
            tell(f"smallest singular value of the Newton matrix: {sigma_min:.2g} of max|J|")
        newton_flat[:, chains] = xn.reshape(z_final.size, -1)
        infos["newton"].append(info_n)
        infos["relax"].append(info_r)

    converged_n = all(i.converged for i in infos["newton"])
    converged_r = all(i.converged for i in infos["relax"])
    scale = float(P_newton.max())
    first_ok = all(info.converged for _, info in parts)
    solved = P_coarse if P_coarse is not None and P_coarse.shape[2] == M and first_ok else None
    coarse_newton: list[tuple[np.ndarray, np.ndarray, bool]] = []

    def on_coarse() -> tuple[np.ndarray, np.ndarray, bool]:
        """Newton's solution on the mesh with twice the spacing (solved once)."""
        if not coarse_newton:
            told = checking("mesh check")
            args = (star, m, plates, depth, mesh, tol, z_final, P_newton, told, solved)
            coarse_newton.append(_coarse_solution(*args))
        return coarse_newton[0]

    fine = np.concatenate(rescued) if rescued else np.zeros(0, int)
    difference = 0.0  # nothing relaxed: nothing to compare
    if fine.size:
        difference = float(np.max(np.abs(newton_flat[:, fine] - rescue_flat[:, fine])) / scale)
    alternatives: list[np.ndarray] = []
    status = "unique"
    if not converged_n:
        status = "not converged"
        messages.append(
            "Newton: " + "; ".join(i.message for i in infos["newton"] if not i.converged)
        )
    if not converged_r:
        messages.append(
            "relaxation: " + "; ".join(i.message for i in infos["relax"] if not i.converged)
        )
    where = "on the slab's own mesh"
    if relaxed and converged_n and converged_r:
        P_nc, _, converged_nc = on_coarse()
        if converged_nc:
            flat_nc = P_nc.reshape(z_coarse.size, -1)
            rest = np.setdiff1d(np.arange(flat_nc.shape[1]), np.concatenate(relaxed))
            relax_flat[:, rest] = flat_nc[:, rest]  # not relaxed there: compared with itself
            coarse_difference = float(np.max(np.abs(P_nc - P_relax)) / scale)
            if coarse_difference > difference:
                difference, where = coarse_difference, "on the mesh with twice the spacing"
        else:
            difference, converged_r = math.inf, False
            messages.append(
                "Newton did not converge on the mesh with twice the spacing: "
                "the relaxation is not compared"
            )
    if converged_n and converged_r and difference > AGREE_TOL:
        status = "non-unique"
        # the relaxed states on the slab's own mesh, Newton's where nothing was relaxed
        guess = P_newton.copy()
        guess_flat = guess.reshape(z_final.size, -1)
        if relaxed:
            coarse_idx = np.concatenate(relaxed)
            onto = _remap(z_coarse, P_relax, z_final).reshape(z_final.size, -1)
            guess_flat[:, coarse_idx] = onto[:, coarse_idx]
        guess_flat[:, fine] = rescue_flat[:, fine]
        other, other_parts = _newton(star, m, plates, depth, mesh, tol, guess)
        apart = float(np.max(np.abs(other - P_newton)) / scale)
        if not all(info.converged for _, info in other_parts):
            there = "; Newton from it on the slab's own mesh does not converge"
        elif apart <= AGREE_TOL:
            there = "; Newton from it on the slab's own mesh ends on Newton's solution"
        else:
            alternatives.append(other)
            there = f"; {apart:.3g} on the slab's own mesh" if relaxed else ""
        messages.append(
            "Newton and relaxation reached different solutions "
            f"(max difference {difference:.3g} of the largest density {where}{there})"
        )
    if isinstance(bottom, str) and bottom == "mirror" and converged_n:
        flipped = mirror_plate(star, np.moveaxis(P_newton[::-1], 0, 1))
        flipped = np.moveaxis(flipped, 0, 1)
        z_mirror = depth - z_final[::-1]
        flipped = _remap(z_mirror, flipped, z_final)
        asym = float(np.max(np.abs(flipped - P_newton)) / scale)
        if asym > 1e3 * AGREE_TOL:
            status = "non-unique"
            alternatives.append(flipped)
            messages.append(
                f"the plate conditions are mirror images but the solution is not symmetric under "
                f"z -> d - z (difference {asym:.3g}): its reflection is a second solution"
            )
    nearest = fit_fixed_points(star, m, P_newton)
    passes = transition(star, m, P_newton, nearest, z_final)
    if converged_n and passes and status == "unique":
        # Free to move (near-singular Newton matrix): a family. Otherwise the
        # layer is pinned (by symmetry, say) but the bulk is still not one point.
        free = sigma_min < TRANSITION_SINGULAR_TOL
        status = "non-unique" if free else "transition"
        messages.append(
            passes
            + (
                ": the transition layer between them can sit anywhere but for an "
                "exponentially weak pull of the plates"
                if free
                else ": the layer is pinned (the Newton matrix is not near-singular), "
                "but no single fixed point is selected"
            )
            + f" (sigma_min / max|J| = {sigma_min:.2g})"
        )
    if converged_n and sigma_min < SINGULAR_TOL and status == "unique":
        status = "singular"
        messages.append(
            f"near-singular Newton matrix (sigma_min / max|J| = {sigma_min:.3g}): a family of "
            "solutions (a transition layer free to move) or a branch point"
        )
    if converged_n and not converged_r and status == "unique":
        status = "methods disagree"
    sigma_zz, sigma_xz, sigma_xx = star.stress(m, P_newton)
    s_ref = float(np.max(np.abs(sigma_zz)))
    drift = {
        "zz": float(np.max(np.abs(sigma_zz - sigma_zz[0])) / s_ref),
        "xz": float(np.max(np.abs(sigma_xz - sigma_xz[0])) / s_ref),
    }
    bulk, layers = bulk_and_layers(nearest, z_final)
    convergence: dict[str, Any] = {
        "newton_iterations": newton_iterations[0],
        "newton_factorisations": newton_iterations[1],
        "newton_residual": max((i.residual for i in infos["newton"]), default=0.0),
        "relax_steps": sum(i.iterations for i in infos["relax"]),
        "relax_factorisations": sum(i.factorisations for i in infos["relax"]),
        "relax_residual": max((i.residual for i in infos["relax"]), default=0.0),
        "methods_difference": difference,
        "sigma_min": float(sigma_min),
        "nodes": int(z_final.size),
    }
    if star.level_shift:
        convergence |= {"window": (int(m[0]), int(m[-1])), "window_solves": window_solves}
        convergence["strong_end_share"] = float(level_share(star, m, P_newton)[-1])
    window_ok = not strong_end
    if check and converged_n and np.isfinite(bulk["distance"]):
        node = int(np.argmin(np.abs(z_final - bulk["z"])))
        if star.level_shift:
            convergence |= check_ends(
                star, m, P_newton, solver(mesh, "window check"), node, bulk, window_tol
            )
            if not convergence["window_converged"]:
                window_ok = False
                messages.append(window_message(m, convergence, window_tol))
        convergence |= _mesh_errors(star, m, P_newton, bulk, on_coarse())
    if not window_ok:
        convergence["window_converged"] = False
        if status == "unique":
            status = "window not converged"
    far = drifting(star, m, P_newton, z_final, bulk) if converged_n else ""
    if far:
        messages.append(far)
        if status == "unique":
            status = "drifting"
    if status != "unique":
        warnings.warn(f"{label}: {status}: " + " ".join(messages), SelectionWarning, stacklevel=2)
    return NonlinearSlab(
        label=label,
        star=star,
        depth=depth,
        m=m,
        z=z_final,
        P=P_newton,
        sigma_zz=sigma_zz,
        sigma_xz=sigma_xz,
        sigma_xx=sigma_xx,
        drift=drift,
        nearest=nearest,
        bulk=bulk,
        layers=layers,
        status=status,
        messages=tuple(messages),
        convergence=convergence,
        alternatives=tuple(alternatives),
        bottom=_bottom_kind(bottom),
    )


def _bottom_kind(bottom) -> str:
    """The bottom plate's kind for the record: a name, "absorbing" (None) or "prescribed"."""
    if isinstance(bottom, str):
        return bottom
    return "absorbing" if bottom is None else "prescribed"


def _label(star: Star, depth: float, top, bottom) -> str:
    def text(spec) -> str:
        if spec is None:
            return "absorbing"
        if isinstance(spec, str):
            return spec
        if isinstance(spec, Mapping):
            return "{" + ", ".join(f"{k}: {v:g}" for k, v in spec.items()) + "}"
        return "array"

    return f"{star.n_dirs}-fold slab d={depth:g}, top {text(top)}, bottom {text(bottom)}"
