"""Closed-form homogeneous fixed points of the 6-fold and 4N-fold models.

* 6-fold (Socolar, Schaeffer & Claudin 2002): ``P_n = exp(A cos(theta_n - theta0))``;
  the mirror-symmetric member is labelled by ``a = P_down = exp(A cos 30deg)``.
* 4N-fold isotropic (Socolar 2003, Eq. 3.5): ``P_m = p^(-2^m)``.
* 4N-fold anisotropic ``j``-families (Socolar 2003, Eq. 3.12)::

      P[n, m] = p^(-q0 2^m + x0 e_n zeta_j^m),   zeta_j = 2 cos(j s pi / 2N),

  with ``e`` an eigenvector of ``e_{n-s} + e_{n+s} = zeta_j e_n``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .fixedpoint import FixedPoint
from .star import Star, fourfold_star, sixfold_star
from .validate import boolean, instance, integer, real, tolerance
from .window import LOG_DIVERGED, MAX_LEVELS, choose_window

__all__ = ["sixfold", "isotropic", "anisotropic", "eigenvector", "zeta", "normal_form"]

#: Default relative tolerance for the window of strength levels.
DEFAULT_TOL = 1e-13

_ZETA_EPS = 1e-12

#: log of the largest float.
_LOG_FLOAT_MAX = math.log(np.finfo(float).max)

#: Largest spread ``max_n P_n / min_n P_n`` of a 6-fold fixed point. The
#: operator mixes every density in one matrix, so the smallest is resolved
#: only to ``eps * spread`` of itself: at a spread of 1e12 (``a = 1e6`` for
#: ``theta0 = 0``) the slow-mode ``D`` from perturbation theory is still
#: within 3e-5 of its closed form, at 1e14 (``a = 1e7``) it is off by 6e-3, at
#: 1e16 by 50 %, and ``a = 1e200`` overflows (measured: docs/tolerances.rst).
SIXFOLD_MAX_SPREAD = 1e12

#: Largest angle accepted for ``theta0`` and ``phase`` (radians). Angles are reduced
#: to ``(-pi, pi]`` exactly (``atan2(sin t, cos t)``: measured within 1e-16 of the
#: exact reduction up to ``t = 1e300``); what limits them is the float itself, whose
#: neighbours are ``ulp(t) = 2.2e-16 |t|`` apart, so an angle the caller computed
#: (``theta + 2 pi k``, a conversion from degrees) stands for its direction only to
#: that: 1e-10 rad at ``1e6``, 1e-4 at ``1e12``, 0.1 at ``1e15``. Unreduced, the
#: densities carried exactly that error (residuals 7.6e-11, 9.4e-5 and 0.12 at
#: ``theta0 = 1e6, 1e12, 1e15``; docs/tolerances.rst).
MAX_ANGLE = 1e6


def _angle(value: object, name: str) -> float:
    """``value`` as an angle in ``(-pi, pi]``, reduced exactly; ``|value| <= MAX_ANGLE``.

    Raises
    ------
    TypeError
        If ``value`` is not a real number.
    ValueError
        If it is not finite or ``|value| > MAX_ANGLE``.
    """
    t = real(value, name)
    if abs(t) > MAX_ANGLE:
        raise ValueError(
            f"{name} must lie in [-{MAX_ANGLE:g}, {MAX_ANGLE:g}] (radians; reduce it modulo "
            f"2 pi first: a float this large resolves its direction only to "
            f"{math.ulp(t) / 2:.2g} rad), got {name} = {t:g}"
        )
    if -math.pi < t <= math.pi:
        return t
    return math.atan2(math.sin(t), math.cos(t))


def sixfold(a: float, theta0: float = 0.0) -> FixedPoint:
    """A fixed point of the 6-fold model, ``P_n = exp(A cos(theta_n - theta0))``.

    Parameters
    ----------
    a : float
        ``a > 0``. Fixes ``A = log(a) / cos(pi/6)``, so for ``theta0 = 0`` the
        two downward chains have ``P = a``, the horizontal ones ``P = 1`` and
        the upward ones ``P = 1/a``. ``a = 1`` is the isotropic point.
    theta0 : float
        Direction of the anisotropy from ``+z`` (radians); 0 is mirror-symmetric.
        Reduced to ``(-pi, pi]``; ``|theta0| <= MAX_ANGLE = 1e6``.

    Returns
    -------
    FixedPoint
        On the single level ``m = 0`` (``xi = 1``).

    Raises
    ------
    TypeError
        If ``a`` or ``theta0`` is not a real number.
    ValueError
        If ``|theta0| > MAX_ANGLE``, ``a <= 0``, or the densities would spread over more than
        ``SIXFOLD_MAX_SPREAD = 1e12`` (``1e-6 <= a <= 1e6`` for ``theta0 = 0``):
        beyond it the smallest density is resolved to no better than
        ``eps * spread`` in the linear operator, so the slow modes and then
        the kernel lose their accuracy (and ``a = 1e200`` overflows).

    Notes
    -----
    ``cos(t + 60deg) + cos(t - 60deg) = cos t`` makes every fusion gain equal
    the splitting loss it pairs with, so ``F = 0`` term by term.
    """
    a = real(a, "a")
    theta0 = _angle(theta0, "theta0")
    if a <= 0:
        raise ValueError(f"a must be > 0 (P_down = a), got {a}")
    star = sixfold_star()
    A = math.log(a) / math.cos(math.pi / 6)
    logP = A * np.cos(star.theta - theta0)
    spread = float(np.ptp(logP))
    if spread > math.log(SIXFOLD_MAX_SPREAD):
        lim = math.exp(
            math.log(SIXFOLD_MAX_SPREAD)
            * math.cos(math.pi / 6)
            / np.ptp(np.cos(star.theta - theta0))
        )
        raise ValueError(
            f"a must lie in [{1 / lim:.4g}, {lim:.4g}] at theta0 = {theta0:g} (densities "
            f"spread max P / min P <= {SIXFOLD_MAX_SPREAD:g}; beyond it the smallest density "
            f"is lost to rounding in the operator), got a = {a:g} (spread exp({spread:.4g}))"
        )

    def log_density(m: np.ndarray) -> np.ndarray:
        return np.repeat(logP[:, None], np.size(m), axis=1)

    m = np.array([0])
    return FixedPoint(
        star=star,
        family="sixfold",
        label=f"6-fold a={a:g}" + (f" theta0={theta0:g}" if theta0 else ""),
        params={"a": a, "theta0": theta0, "A": A},
        m=m,
        P=np.exp(log_density(m)),
        log_density=log_density,
    )


def zeta(N: int, j: int, s: int = 1) -> float:
    """``zeta_j = 2 cos(j s pi / 2N)``, the eigenvalue of ``e_{n-s} + e_{n+s} = zeta e_n``."""
    N, j, s = integer(N, "N", lo=2), integer(j, "j"), integer(s, "s", lo=1)
    z = 2.0 * math.cos(j * s * math.pi / (2 * N))
    for exact in (0.0, 1.0, -1.0, 2.0, -2.0):
        if abs(z - exact) < _ZETA_EPS:
            return exact
    return z


def eigenvector(star: Star, j: int, phase: float) -> np.ndarray:
    """The normalised eigenvector ``e^(j)`` with ``sum_n e_n^2 = 4N``.

    ``sqrt(2) cos(j theta_n - phase)`` for ``0 < j < 2N`` (phase 0: mirror
    symmetric, ``pi/2``: antisymmetric); ``(-1)^n`` for ``j = 2N``;
    ``sqrt(2) sin(j theta_n)`` for ``2N < j < 4N`` (Socolar 2003, Eqs. 3.14-15).
    Components that vanish up to rounding (``|e_n| < 1e-12``) are exact zeros.
    ``phase`` is reduced to ``(-pi, pi]``; ``|phase| <= MAX_ANGLE = 1e6``.
    """
    instance(star, "star", Star)
    nd = star.n_dirs
    j = integer(j, "j", lo=0, hi=nd - 1)
    phase = _angle(phase, "phase")
    n = np.arange(1, nd + 1)
    if j == nd // 2:
        return (-1.0) ** n
    if j > nd // 2:
        e = math.sqrt(2.0) * np.sin(j * star.theta)
    else:
        e = math.sqrt(2.0) * np.cos(j * star.theta - phase)
    e[np.abs(e) < _ZETA_EPS] = 0.0
    return e


def _log_power(z: float, m: np.ndarray) -> np.ndarray:
    """``zeta^m`` for integer (or, when ``zeta > 0``, real) ``m``; NaN where undefined."""
    m = np.asarray(m, dtype=float)
    if z > 0:
        return z**m
    if z == 0:
        return np.where(m > 0, 0.0, np.where(m == 0, 1.0, np.nan))
    parity = np.where(np.mod(m, 2) == 0, 1.0, -1.0)
    return parity * abs(z) ** m


def _fourfold(N: int, p: float, s: int, tol: float) -> tuple[Star, float, float]:
    star = fourfold_star(N, s)
    p = real(p, "p")
    if p <= 1:
        raise ValueError(f"p must be > 1 (densities p^(-2^m) must decay at large m), got {p}")
    return star, p, tolerance(tol)


def _density_issues(P: np.ndarray) -> list[str]:
    """What is wrong with the densities ``P`` on a window (empty when nothing is)."""
    if not np.all(np.isfinite(P)):
        return ["some densities on the window are not finite"]
    if np.any(P < 0):
        return ["some densities on the window are negative"]
    return []


def _assemble(
    star: Star,
    family: str,
    label: str,
    params: dict,
    log_density,
    tol: float,
    issues: list[str],
    remarks: list[str],
) -> FixedPoint:
    if star.xi <= 1 + _ZETA_EPS:
        issues.append(
            f"xi = 2 cos(s pi/2N) = {star.xi:.4g} <= 1: strengths f_m do not fall towards "
            "weak levels, so the stress diverges as m -> -inf"
        )
    if issues:
        # An undefined or unphysical member: show it on the window of its q0 term
        # (where zeta^m is undefined, on the levels m >= 0 only), with the
        # 8-fold xi where its own xi gives no weak end.
        q0 = params.get("q0", 1.0)
        log_p = math.log(params["p"])
        log_xi = max(math.log(star.xi), 0.5 * math.log(2.0))
        m_lo, m_hi = choose_window(
            lambda m: np.broadcast_to(-q0 * log_p * np.exp2(m), (star.n_dirs, m.size)),
            log_xi,
            tol,
        )
        if params.get("zeta") == 0:
            m_lo = max(m_lo, 0)
    else:
        m_lo, m_hi = choose_window(log_density, math.log(star.xi), tol)
        with np.errstate(over="ignore", invalid="ignore"):
            log_max = np.max(log_density(np.arange(-MAX_LEVELS, MAX_LEVELS + 1)))
        if not log_max < LOG_DIVERGED:
            issues.append(
                f"densities reach exp({log_max:.4g}) > exp({LOG_DIVERGED:g}) at some level: "
                "too large to represent, so no window holds the member"
            )
    fp = FixedPoint(
        star=star,
        family=family,
        label=label,
        params=params,
        m=np.arange(m_lo, m_hi + 1),
        P=np.zeros((star.n_dirs, m_hi - m_lo + 1)),
        log_density=log_density,
    )
    P = fp.density(fp.m)
    issues.extend(_density_issues(P))
    return FixedPoint(
        star=star,
        family=family,
        label=label,
        params=params,
        m=fp.m,
        P=P,
        issues=tuple(issues),
        remarks=tuple(remarks),
        log_density=log_density,
    )


def isotropic(N: int, p: float, *, s: int = 1, tol: float = DEFAULT_TOL) -> FixedPoint:
    """The isotropic fixed point ``P[n, m] = p^(-2^m)`` of the 4N-fold model.

    Parameters
    ----------
    N : int
        ``N >= 2`` (a ``4N``-fold star).
    p : float
        ``p > 1``; ``P -> 1`` as ``m -> -inf`` and ``P -> 0`` as ``m -> inf``.
    s : int, keyword-only
        Splitting step, ``1 <= s < N``.
    tol : float, keyword-only
        Relative tolerance that fixes the window of levels (see
        :func:`fixedpoints.window.choose_window`).
    """
    star, p, tol = _fourfold(N, p, s, tol)
    log_p = math.log(p)

    def log_density(m: np.ndarray) -> np.ndarray:
        row = -log_p * np.exp2(np.asarray(m, dtype=float))
        return np.repeat(row[None, :], star.n_dirs, axis=0)

    return _assemble(
        star,
        "isotropic",
        f"{star.n_dirs}-fold isotropic p={p:g}",
        {"N": N, "p": p, "s": s, "j": 0, "q0": 1.0, "x0": 0.0},
        log_density,
        tol,
        [],
        [],
    )


def anisotropic(
    N: int,
    j: int,
    p: float,
    symmetric: bool | None = None,
    *,
    phase: float | None = None,
    q0: float = 1.0,
    x0: float = 1.0,
    s: int = 1,
    tol: float = DEFAULT_TOL,
) -> FixedPoint:
    """An anisotropic ``j``-family member ``P = p^(-q0 2^m + x0 e_n zeta_j^m)``.

    Parameters
    ----------
    N : int
        ``N >= 2`` (a ``4N``-fold star).
    j : int
        ``1 <= j <= 4N - 1``, labelled as in Socolar (2003): ``j < 2N`` are
        the mirror-symmetric vectors ``sqrt2 cos(j theta_n)``, ``j = 2N`` is
        ``(-1)^n`` and ``j > 2N`` the antisymmetric ``sqrt2 sin(j theta_n)``.
        ``j`` and ``4N - j`` share ``zeta_j``.
    p : float
        ``p > 1``.
    symmetric : bool or None
        ``None`` follows the paper's labels. For ``j < 2N``, ``False`` takes the
        antisymmetric partner of the degenerate pair (``sqrt2 sin(j theta_n)``,
        the paper's ``4N - j``). ``True`` is refused for ``j >= 2N``.
    phase : float, keyword-only
        For ``j < 2N``: any mix of the degenerate pair,
        ``e_n = sqrt2 cos(j theta_n - phase)`` (overrides ``symmetric``),
        reduced to ``(-pi, pi]``; ``|phase| <= MAX_ANGLE = 1e6``.
    q0, x0 : float, keyword-only
        ``q0 > 0``, ``x0`` real. ``q0 = x0 = 1`` is the normal form.
    s : int, keyword-only
        Splitting step, ``1 <= s < N``; then ``zeta_j = 2 cos(j s pi / 2N)``.
    tol : float, keyword-only
        Relative tolerance that fixes the window of levels.

    Returns
    -------
    FixedPoint
        Never fails for valid parameters: an undefined or unphysical member
        lists why in ``.issues`` (``zeta_j = 0``, ``|zeta_j| < 1``, no decay at
        large ``m``, non-finite or negative densities); ``zeta_j < 0``
        (oscillation in ``m``) is listed in ``.remarks``.
    """
    star, p, tol = _fourfold(N, p, s, tol)
    nd = star.n_dirs
    j = integer(j, "j")
    if not 1 <= j <= nd - 1:
        raise ValueError(
            f"j must satisfy 1 <= j <= 4N - 1 = {nd - 1} (j = 0 is isotropic()), got {j}"
        )
    q0 = real(q0, "q0")
    x0 = real(x0, "x0")
    if q0 <= 0:
        raise ValueError(f"q0 must be > 0 (q0 = 0 makes the stress diverge), got {q0}")
    if symmetric is not None:
        symmetric = boolean(symmetric, "symmetric")
    if j >= nd // 2:
        if symmetric:
            raise ValueError(
                f"j = {j} >= 2N = {nd // 2} labels an antisymmetric member; its symmetric "
                f"partner is j = {nd - j}"
                if j > nd // 2
                else f"j = 2N = {j} has no symmetric member"
            )
        if phase is not None:
            raise ValueError(f"phase mixes a pair only for 1 <= j < 2N = {nd // 2}, got j = {j}")
        phase_used = math.pi / 2
    elif phase is not None:
        phase_used = _angle(phase, "phase")
    else:
        phase_used = 0.0 if symmetric in (None, True) else math.pi / 2
    e = eigenvector(star, j, phase_used)
    z = zeta(N, j, s)
    log_p = math.log(p)

    def log_density(m: np.ndarray) -> np.ndarray:
        m = np.asarray(m, dtype=float)
        return log_p * (-q0 * np.exp2(m)[None, :] + x0 * e[:, None] * _log_power(z, m)[None, :])

    issues: list[str] = []
    remarks: list[str] = []
    if z == 0:
        issues.append(f"zeta_j = 0 (j s = {j * s} = N mod 2N): zeta_j^m is undefined for m < 0")
    elif abs(z) < 1:
        issues.append(f"|zeta_j| = {abs(z):.4g} < 1: weak-chain densities diverge as m -> -inf")
    if z < 0:
        remarks.append(f"zeta_j = {z:.4g} < 0: densities oscillate in m")
    if abs(z) == 1:
        remarks.append("|zeta_j| = 1: weak-chain densities tend to p^(+-x0 e_n), not to 1")
    if abs(z) == 2:
        sign = np.sign(z)
        worst = max(np.max(x0 * e), np.max(x0 * e * sign))
        if q0 <= worst + 1e-12:
            issues.append(
                f"|zeta_j| = 2 and q0 = {q0:g} <= max(x0 e_n) = {worst:g}: densities do not "
                "decay at large m on part of the star (the stress diverges)"
            )
    kind = (
        "symmetric"
        if phase_used == 0
        else ("antisymmetric" if phase_used == math.pi / 2 else f"phase={phase_used:g}")
    )
    return _assemble(
        star,
        "anisotropic",
        f"{nd}-fold j={j} ({kind}) p={p:g}",
        {"N": N, "j": j, "p": p, "s": s, "q0": q0, "x0": x0, "phase": phase_used, "zeta": z},
        log_density,
        tol,
        issues,
        remarks,
    )


@dataclass(frozen=True)
class NormalForm:
    """A member rewritten with ``q0 = x0 = 1``: ``P(m) = normal.density(m - nu)``."""

    fixed_point: FixedPoint
    nu: float


def normal_form(fp: FixedPoint, *, tol: float = DEFAULT_TOL) -> NormalForm:
    """Map an anisotropic member to its normal form ``q0 = x0 = 1``.

    Uses the two rescalings of Socolar (2003, Eqs. 3.13):
    ``(q0, x0) -> (2^nu q0, zeta^nu x0)`` (a shift ``m -> m + nu`` of the force
    scale) with ``nu = log(x0/q0) / log(2/zeta)``, then
    ``(p, q0, x0) -> (p^q0, 1, x0/q0)``.

    Raises
    ------
    ValueError
        If ``fp`` is not anisotropic, the rescaling is undefined
        (``zeta <= 0``, ``zeta = 2``, or ``x0 <= 0``), or the normal form's
        ``p`` overflows.
    """
    instance(fp, "fp", FixedPoint)
    tol = tolerance(tol)
    if fp.family != "anisotropic":
        raise ValueError(f"normal_form needs an anisotropic member, got {fp.family}")
    prm = fp.params
    z, q0, x0 = prm["zeta"], prm["q0"], prm["x0"]
    if not (0 < z < 2 - _ZETA_EPS) or x0 <= 0:
        raise ValueError(
            "the rescaling to q0 = x0 = 1 needs 0 < zeta < 2 and x0 > 0, "
            f"got zeta = {z:g}, x0 = {x0:g}"
        )
    nu = math.log(x0 / q0) / math.log(2.0 / z)
    log_p = 2.0**nu * q0 * math.log(prm["p"])
    if log_p > _LOG_FLOAT_MAX:
        raise ValueError(
            f"the normal form has p = exp({log_p:.4g}), beyond the float range "
            f"(x0/q0 = {x0 / q0:g} is too large for p = {prm['p']:g})"
        )
    normal = anisotropic(
        prm["N"],
        prm["j"],
        math.exp(log_p),
        phase=prm["phase"] if prm["j"] < 2 * prm["N"] else None,
        symmetric=None if prm["j"] < 2 * prm["N"] else False,
        q0=1.0,
        x0=1.0,
        s=prm["s"],
        tol=tol,
    )
    return NormalForm(fixed_point=normal, nu=nu)
