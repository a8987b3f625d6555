"""Slow modes of the transport operator: small-``k`` spectrum, peak directions, diffusion.

Perturbations ``u ~ exp(i k x + lambda z)`` of a fixed point obey
``M(k) v = lambda v`` (:mod:`fixedpoints.linear`). Force balance makes ``M(0)``
singular; the eigenvalues that vanish at ``k = 0`` (as many as the zero
eigenvalues of ``M(0)``, counted with algebraic multiplicity) are the *slow
modes*. Because ``M(-k) = conj M(k)``, each slow branch behaves as::

    lambda(k) = -i c k - D k^2 + O(k^3)      (hyperbolic: Re lambda ~ k^2)
    lambda(k) = -i c k - b |k| + O(k^2)      (elliptic:   Re lambda ~ |k|)

A hyperbolic mode fed from the top carries a peak along ``x = c z`` whose
variance grows as ``2 D z``; an elliptic one gives a single peak whose width
grows linearly with depth. ``D`` and ``b`` are defined with the same sign
convention, ``Re lambda = -D k^2`` or ``-b |k|``: positive means the mode
decays with depth ``z``.

**Which boundary controls a slow mode.** ``z`` plays the role of time and every
characteristic ``x = c z`` is traversed downward whatever the sign of ``c``,
so ``c`` says left or right, never top or bottom. The side follows from
counting: the top prescribes the ``n_down`` downward components of a
sub-network, so its half-space problem (``u`` bounded as ``z -> inf``) is
well posed with exactly ``n_down`` modes. The fast modes (``Re lambda`` of
order one at ``k = 0``) have an unambiguous sign; if ``n_fast`` of them
decay, the top controls ``n_top = n_down - n_fast`` slow modes, taken among
the decaying ones (``D > 0`` or ``b > 0``) first, then by ``Re lambda`` at
``k_max``; the others are controlled from the bottom. A top-controlled mode
with ``D > 0`` (``b > 0``) or a bottom-controlled one with ``D < 0``
(``b < 0``) is well posed. A mismatch, which happens exactly when the number
of decaying slow modes differs from ``n_top``, is *ill-posed*
(anti-diffusive from the side that controls it). For the 6-fold ``a < 1``
both fast modes decay, ``n_top = 0`` and both slow modes (``D < 0``) are
controlled from the bottom.

**Fitting.** Eigenvalues are computed on a geometric ladder of ``k`` and every
slow branch is tracked from the smallest ``k`` upward by eigenvalue proximity
and eigenvector overlap. A point enters a branch's fit only if it is
*resolved*, ``|Re lambda| >= 10 e0`` with ``e0`` the size the zero eigenvalues
of ``M(0)`` actually have in floating point (strong-end truncation, Jordan
rounding), and *asymptotic*, ``|lambda| <= 0.1 min |lambda_fast|``. The power
``Re lambda ~ k^p`` is the slope of ``log |Re lambda|`` against ``log k``
(``p < 3/2``: elliptic, else hyperbolic); then, by least squares over the
``n`` fitted points, with ``min(4, n - 1)`` terms of the series

    Re lambda = e_r - D k^2 + a_4 k^4 + a_6 k^6,   Im lambda = e_i - c k + a_3 k^3 + a_5 k^5
    Re lambda = e_r - b k + a_2 k^2 + a_3 k^3,     Im lambda = e_i - c k + a_2 k^2 + a_3 k^3

(hyperbolic, then elliptic), whose constants absorb the floating-point offset
``e0`` of the zero eigenvalues.

**Perturbation theory.** Where the zero eigenvalue of a sub-network is
semisimple, ``M(k) = M0 + k M1 + k^2 M2 + ...`` is expanded on the kernel of
``M0`` (right basis ``R``, left basis ``L``, ``L^H R = I``): the eigenvalues
``mu_j`` of ``L^H M1 R`` give ``c_j = i mu_j``, and with the eigenvectors
``r_j = R y_j``, ``l_j = L w_j`` of that matrix and the group inverse ``M0^#``,

    -D_j = l_j^H M2 r_j - l_j^H M1 M0^# M1 r_j.

**Convergence in the window.** Each mode is recomputed on windows extended at
the weak end; ``c``, ``D``/``b`` and the kind must agree between windows to a
relative ``rtol`` (absolute ``rtol`` for ``c``), otherwise the mode is reported
as not converged.
"""

from __future__ import annotations

import warnings
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy.optimize import linear_sum_assignment
from scipy.sparse.linalg import LinearOperator, eigs, splu
from threadpoolctl import threadpool_limits

from fixedpoints.fixedpoint import FixedPoint
from fixedpoints.linear import Transport, transport
from fixedpoints.neutral import DEFAULT_RTOL, zero_modes
from fixedpoints.reprs import ShortRepr
from fixedpoints.validate import choice, instance, integer, positive, real, real_array, tolerance
from response.bvp.loads import make_load

__all__ = [
    "K_VALID_RTOL",
    "MAX_SLOW_LEVELS",
    "SPARSE_MIN_SIZE",
    "SlowMode",
    "SlowModeWarning",
    "SlowModes",
    "slow_modes",
    "spectrum",
    "validity_range",
]

_EPS = np.finfo(float).eps

#: A point is resolved when ``|Re lambda|`` exceeds this many times the zero-eigenvalue floor.
_RESOLVED = 10.0
#: A point is asymptotic when ``|lambda|`` is below this fraction of the nearest fast modulus.
_ASYMPTOTIC = 0.1
#: Fewest ladder points a branch needs for a trusted fit.
_MIN_POINTS = 4

#: Starting window of ``slow_modes(window="converge")``: the one this stress tolerance picks.
_START_TOL = 1e-4

#: Most levels of a reference window of ``slow_modes(window="converge")``.
MAX_SLOW_LEVELS = 64

#: Relative agreement of a branch with its small-``k`` expansion that defines ``SlowMode.k_valid``.
K_VALID_RTOL = 0.1

#: ``solver="auto"`` uses the sparse shift-invert path on sub-networks of at least this
#: order: below about 80 the dense decomposition is faster, from about 100 the sparse
#: path (dense/sparse 0.46 at order 44, 0.9 at 72-76, 1.1-1.8 at 104-108, 2.9 at 144;
#: ``python benchmarks/directions.py --crossover``).
SPARSE_MIN_SIZE = 100

#: Eigenvalues beyond the slow ones that the sparse path computes at each ``k``: the
#: nearest fast ones give ``fast_min`` and room for the branch assignment.
_SPARSE_EXTRA = 6

#: Further eigenpairs computed and dropped: the outermost Ritz pairs of the subspace
#: converge slowest, so they only guard the ``nev`` that are used.
_SPARSE_GUARD = 4

#: Largest relative residual ``||M v - lambda v|| / ||M||_1`` accepted from the sparse
#: solver for the slow pairs and the nearest fast one (which sets ``fast_min``).
_SPARSE_RESIDUAL = 1e-9

#: Largest residual relative to ``|lambda|`` accepted for the further fast pairs, which
#: only serve as candidates of the branch assignment.
_SPARSE_EXTRA_RESIDUAL = 1e-4


class SlowModeWarning(RuntimeWarning):
    """The slow modes did not converge in the window of strength levels."""


@dataclass(frozen=True, repr=False)
class SlowMode(ShortRepr):
    """One slow branch ``lambda(k) -> 0`` of a sub-network.

    Attributes
    ----------
    subnetwork : int
        Index into ``Transport.subnetworks`` of the fixed point's own window.
    side : {"top", "bottom"}
        Boundary that controls the mode (see the module notes).
    kind : {"hyperbolic", "elliptic", "ill-posed"}
        ``"ill-posed"``: anti-diffusive (``D`` or ``b`` of the wrong sign) for
        its controlling side; ``power`` tells whether it is ``k^2`` or ``|k|``.
    power : float
        Fitted exponent ``p`` of ``|Re lambda| ~ k^p``.
    c : float
        Peak direction ``x/z``: ``Im lambda = -c k + ...``.
    D : float
        ``Re lambda = -D k^2 + ...``; NaN when ``power < 3/2``.
    b : float
        ``Re lambda = -b |k| + ...``; NaN when ``power >= 3/2``.
    c_pt, D_pt : float
        The same from degenerate perturbation theory on ``ker M(0)``; NaN
        where the zero eigenvalue is not semisimple or the first order is
        degenerate.
    sigma_zz : complex
        Contribution ``a_j sum f cos^2 theta v_j`` of this mode to
        ``sigma_hat_zz`` as ``k -> 0``, for the load of :func:`slow_modes`
        (0 for bottom-controlled modes); ``Im`` is ``O(k)``.
    sigma_k : float
        The ladder ``k`` at which ``sigma_zz`` was evaluated.
    k : tuple of float
        The ladder of wavenumbers.
    eigenvalues : tuple of complex
        ``lambda(k)`` along the ladder (own window).
    n_fit : int
        Ladder points both resolved and asymptotic.
    resolved : bool
        ``n_fit >= 4``; otherwise the fit used the best 4 points and its
        values are not to be trusted. Where perturbation theory applies
        (``D_pt`` finite), an unresolved mode takes ``kind``, ``power = 2``,
        ``c`` and ``D`` from it instead (with a :class:`SlowModeWarning`): for
        the 6-fold ``a >= 3e4`` the slow ``Re lambda = -D k^2`` stays below the
        rounding floor ``10 e0`` of ``M(0)`` wherever the branch is asymptotic
        (``D ~ 2.3 / a^2``, ``e0 ~ eps a``), so no ladder resolves it.
    windows : tuple of (int, int)
        ``(m_lo, m_hi)`` of every window used, the fixed point's own first.
    c_windows, D_windows, b_windows : tuple of float
        The fitted values on every window (NaN where the mode was not found).
    kind_windows : tuple of str
        The kind on every window (``""`` where not found).
    converged : bool
        All windows agree on the kind, on ``c`` (absolute ``rtol``) and on
        ``D`` or ``b`` (relative ``rtol``), and every fit is resolved.
    k_valid : float
        Range of validity of the expansion: the largest ``k`` up to which the
        tracked branch matches ``-i c k - D k^2`` (``-i c k - b |k|`` when
        ``power < 3/2``) to :data:`K_VALID_RTOL` (:func:`validity_range`);
        ``k[0]`` (the ladder's largest ``k``) when it holds on the whole ladder,
        0 when it fails already at the smallest ``k``.
    """

    subnetwork: int
    side: str
    kind: str
    power: float
    c: float
    D: float
    b: float
    c_pt: float
    D_pt: float
    sigma_zz: complex
    sigma_k: float
    k: tuple[float, ...]
    eigenvalues: tuple[complex, ...]
    n_fit: int
    resolved: bool
    windows: tuple[tuple[int, int], ...]
    c_windows: tuple[float, ...]
    D_windows: tuple[float, ...]
    b_windows: tuple[float, ...]
    kind_windows: tuple[str, ...]
    converged: bool
    k_valid: float


@dataclass(frozen=True, repr=False)
class SlowModes(ShortRepr):
    """All slow modes of a fixed point, with a family-level summary.

    Attributes
    ----------
    fixed_point : FixedPoint
        The fixed point on its own window.
    modes : tuple of SlowMode
        Sorted by sub-network, then side (top first), then ``c``.
    zero_modes : tuple of int
        Per sub-network, ``dim ker M(0)^r`` where it stops growing (the
        algebraic multiplicity of the zero eigenvalue).
    semisimple : tuple of bool
        Per sub-network, ``dim ker M(0) == dim ker M(0)^r``.
    zero_floor : tuple of float
        Per sub-network, the size ``e0`` the zero eigenvalues have in
        floating point.
    windows : tuple of (int, int)
        Windows used for the convergence check, own first.
    injected_force : float
        ``t_z = sum_down f cos^2 theta g`` of the load.
    solvers : tuple of str
        Per sub-network of the reference window, ``"dense"`` or ``"sparse"``:
        how the eigenvalues on the ladder were computed.
    """

    fixed_point: FixedPoint
    modes: tuple[SlowMode, ...]
    zero_modes: tuple[int, ...]
    semisimple: tuple[bool, ...]
    zero_floor: tuple[float, ...]
    windows: tuple[tuple[int, int], ...]
    injected_force: float
    solvers: tuple[str, ...]

    def __len__(self) -> int:
        return len(self.modes)

    def __iter__(self) -> Iterator[SlowMode]:
        return iter(self.modes)

    def __getitem__(self, i: int) -> SlowMode:
        return self.modes[i]

    @property
    def top(self) -> tuple[SlowMode, ...]:
        """The top-controlled slow modes (those a surface load excites)."""
        return tuple(m for m in self.modes if m.side == "top")

    @property
    def classification(self) -> str:
        """``"ill-posed"`` if any mode is; ``"bottom-controlled"`` if no slow mode is
        controlled from the top; otherwise ``"hyperbolic"``, ``"elliptic"`` or
        ``"mixed"`` after the kinds of the top-controlled modes."""
        if any(m.kind == "ill-posed" for m in self.modes):
            return "ill-posed"
        kinds = {m.kind for m in self.top}
        if not kinds:
            return "bottom-controlled"
        return kinds.pop() if len(kinds) == 1 else "mixed"

    @property
    def directions(self) -> tuple[float, ...]:
        """Peak directions ``x/z = c`` of the top-controlled hyperbolic modes, sorted."""
        return tuple(sorted(m.c for m in self.top if m.kind == "hyperbolic"))

    @property
    def converged(self) -> bool:
        """Every mode converged in the window."""
        return all(m.converged for m in self.modes)

    @property
    def transmitted(self) -> complex:
        """``sum_j sigma_zz_j``: the vertical force the slow modes carry to depth."""
        return complex(sum(m.sigma_zz for m in self.modes))


def spectrum(fixed_point: FixedPoint, k: float | Sequence[float] | np.ndarray) -> np.ndarray:
    """Eigenvalues of ``M(k)``, sorted by real then imaginary part.

    Parameters
    ----------
    fixed_point : FixedPoint
        An admissible fixed point.
    k : float or array_like
        Wavenumber(s).

    Returns
    -------
    ndarray, complex
        Shape ``(n,)`` for a scalar ``k``, ``(len(k), n)`` otherwise.
    """
    instance(fixed_point, "fixed_point", FixedPoint)
    ks = real_array(k, "k", ndim=None).ravel()
    T = transport(fixed_point)
    out = np.empty((ks.size, T.size), dtype=complex)
    for i, kk in enumerate(ks):
        lam = np.concatenate([np.linalg.eigvals(_block(T, kk, s)) for s in T.subnetworks])
        out[i] = lam[np.lexsort((lam.imag, lam.real))]
    return out[0] if np.ndim(k) == 0 else out


def _block(T: Transport, k: float, sub: np.ndarray) -> np.ndarray:
    return T.matrix(k)[np.ix_(sub, sub)]


def _null(A: np.ndarray, dim: int) -> np.ndarray:
    """Orthonormal basis of the ``dim`` smallest right singular vectors of ``A``."""
    _, _, Vh = np.linalg.svd(A)
    return Vh[A.shape[0] - dim :].conj().T


def _perturbative(
    M0: np.ndarray, M1: np.ndarray, M2: np.ndarray, dim: int
) -> tuple[np.ndarray, np.ndarray]:
    """``(c, D)`` of the ``dim`` slow modes by degenerate perturbation theory (semisimple case).

    Returns NaN for ``D`` when the first order is degenerate.
    """
    R = _null(M0, dim)
    L = _null(M0.conj().T, dim)
    L = L @ np.linalg.inv(R.conj().T @ L)  # L^H R = I
    mu, Y = np.linalg.eig(L.conj().T @ M1 @ R)
    W = np.linalg.inv(Y).conj().T
    c = (1j * mu).real
    D = np.full(dim, np.nan)
    scale = np.max(np.abs(mu)) if dim else 0.0
    gaps = np.abs(mu[:, None] - mu[None, :])
    np.fill_diagonal(gaps, np.inf)
    P0 = R @ L.conj().T
    for j in range(dim):
        if not np.all(gaps[j] > 1e-6 * max(scale, _EPS)):
            continue
        right, left = R @ Y[:, j], L @ W[:, j]
        x = M1 @ right
        x = np.linalg.solve(M0 + P0, x) - P0 @ x  # M0^# M1 r
        D[j] = -(left.conj() @ M2 @ right - left.conj() @ M1 @ x).real
    return c, D


@dataclass(frozen=True)
class _Branches:
    """Tracked slow branches of one sub-network on the ladder."""

    lam: np.ndarray  # (n_k, n0)
    fast_min: np.ndarray  # (n_k,) smallest fast modulus (inf if none)
    n_fast_decaying: int
    decompositions: tuple[tuple[np.ndarray, np.ndarray, np.ndarray], ...]
    # per k: the eigenvalues computed (all: dense, those nearest 0: sparse), their unit
    # eigenvectors, positions of the slow branches among them
    solver: str


def _eig_nearest_zero(T: Transport, k: float, sub: np.ndarray, nev: int, n0: int):
    """The ``nev`` eigenpairs of ``M(k)`` on ``sub`` nearest 0 (shift-invert Arnoldi).

    ``scipy.sparse.linalg.eigs`` with ``sigma = 0`` iterates with ``M(k)^-1``
    (one sparse LU of ``M(k)``, nonsingular for ``k != 0``), whose largest
    eigenvalues ``1/lambda`` are the slow ones. Its Ritz vectors are refined
    by two steps of subspace inverse iteration with the same LU followed by
    a Rayleigh-Ritz projection on ``M(k)`` itself (ARPACK's tolerance is
    relative to ``1/lambda``, which leaves residuals of ``1e-9 ||M||`` at
    ``k = 1e-6``; after the refinement they are about ``1e-11``). The ``n0``
    slow pairs and the nearest fast one are checked by their residual
    ``||M v - lambda v|| <= 1e-9 ||M||_1``; the further fast pairs, outermost
    in the subspace and so slowest to converge, serve only as candidates of
    the branch assignment and are checked by ``||M v - lambda v|| <= 1e-4
    |lambda|`` (the 40-fold ``j = 1`` member at ``K = 0.5`` and ``k = 5e-11``
    leaves ``3e-9 ||M||_1``, ``4e-6 |lambda|``, on the outermost one and
    ``1e-16 ||M||_1`` on the slow ones). None when a check fails (near a
    Jordan block ``M(k)^-1`` is too large for the LU solves to resolve the
    subspace: the 8-fold isotropic point at ``k = 1e-6`` gives ``1e-6``), and
    the caller decomposes that ``M(k)`` densely.
    """
    M = T.sparse_matrix(k, sub)
    lu = splu(M)
    op = LinearOperator(M.shape, matvec=lu.solve, dtype=complex)
    v0 = np.ones(sub.size, dtype=complex)
    guard = min(nev + _SPARSE_GUARD, sub.size - 2)
    _, V = eigs(M, k=guard, sigma=0.0, which="LM", v0=v0, tol=0.0, OPinv=op)
    for _ in range(2):
        Q = np.linalg.qr(lu.solve(V))[0]
        w, Y = np.linalg.eig(Q.conj().T @ (M @ Q))
        V = Q @ Y
    keep = np.argsort(np.abs(w))[:nev]
    w, V = w[keep], V[:, keep]
    V = V / np.linalg.norm(V, axis=0)
    norm = float(abs(M).sum(axis=0).max())
    res = np.linalg.norm(M @ V - V * w, axis=0)
    first = min(n0 + 1, nev)
    if not (
        np.all(res[:first] <= _SPARSE_RESIDUAL * norm)
        and np.all(res[first:] <= _SPARSE_EXTRA_RESIDUAL * np.abs(w[first:]))
    ):
        return None
    return w, V


def _track(
    T: Transport, sub: np.ndarray, ks: np.ndarray, n0: int, solver: str, w_A0: np.ndarray
) -> _Branches:
    """Eigen-decompose on the ladder and follow the ``n0`` slow branches from the smallest ``k``.

    ``solver="dense"`` decomposes ``M(k)`` fully at every ``k``;
    ``solver="sparse"`` computes only the ``n0 + 6`` eigenpairs nearest 0
    (:func:`_eig_nearest_zero`; a dense decomposition at any ``k`` where
    their residuals are too large), and counts the decaying fast modes from
    ``w_A0``, every eigenvalue of the real ``M(0)`` on ``sub`` (the fast
    spectrum moves by ``O(k_min)`` between ``k = 0`` and ``k_min``).

    At the smallest ``k`` the slow branches are the ``n0`` eigenvalues of
    smallest modulus; at each larger ``k`` every branch is matched (Hungarian
    assignment) to the eigenvalue minimising
    ``|lambda - r lambda_prev| / (r |lambda_prev|) + 1 - |v_prev^H v|``,
    ``r = k / k_prev``.

    Raises
    ------
    ValueError
        If at the smallest ``k`` the slow eigenvalues are not separated from
        the fast ones (``max |slow| >= 0.5 min |fast|``).
    """
    nk, n = ks.size, sub.size
    lam = np.empty((nk, n0), dtype=complex)
    fast_min = np.full(nk, np.inf)
    n_fast_decaying = 0
    decompositions: list = [None] * nk
    sparse = solver == "sparse"
    nev = min(n0 + _SPARSE_EXTRA, n - 2)
    for i in range(nk - 1, -1, -1):
        pairs = _eig_nearest_zero(T, float(ks[i]), sub, nev, n0) if sparse else None
        if pairs is not None:
            w, V = pairs
        else:
            w, V = np.linalg.eig(_block(T, ks[i], sub))
            V = V / np.linalg.norm(V, axis=0)
        if i == nk - 1:
            order = np.argsort(np.abs(w))
            slow, fast = order[:n0], order[n0:]
            if fast.size and np.max(np.abs(w[slow]), initial=0) >= 0.5 * np.min(np.abs(w[fast])):
                raise ValueError(
                    f"at k = {ks[i]:.3g} the {n0} slow eigenvalues are not separated from the "
                    "fast ones; lower k_min"
                )
            if sparse:
                fast_all = np.argsort(np.abs(w_A0))[n0:]
                n_fast_decaying = int(np.sum(w_A0[fast_all].real < 0))
            else:
                n_fast_decaying = int(np.sum(w[fast].real < 0))
        else:
            r = ks[i] / ks[i + 1]
            pred = r * lam[i + 1]
            dist = np.abs(w[None, :] - pred[:, None]) / (np.abs(pred)[:, None] + _EPS)
            _, V_prev, slow_prev = decompositions[i + 1]
            overlap = np.abs(V_prev[:, slow_prev].conj().T @ V)
            _, slow = linear_sum_assignment(dist + 1.0 - overlap)
            fast = np.setdiff1d(np.arange(w.size), slow)
        lam[i] = w[slow]
        decompositions[i] = (w, V, slow)
        if fast.size:
            fast_min[i] = np.min(np.abs(w[fast]))
    return _Branches(lam, fast_min, n_fast_decaying, tuple(decompositions), solver)


def _coefficient(k: np.ndarray, y: np.ndarray, lead: int, step: int) -> float:
    """``a_lead`` in ``y = a_0 + a_lead k^lead + a_(lead+step) k^(lead+step) + ...``.

    Ordinary least squares (rounding errors of eigenvalues are absolute),
    keeping ``n - 1`` terms, at most 4, for ``n`` points.
    """
    n_terms = min(4, k.size - 1)
    x = k / np.max(k)
    A = np.column_stack([x**p for p in [0] + [lead + step * i for i in range(n_terms - 1)]])
    coef = np.linalg.lstsq(A, y, rcond=None)[0]
    return float(coef[1] / np.max(k) ** lead)


@dataclass(frozen=True)
class _Fit:
    """Fitted small-``k`` coefficients of one branch on one window."""

    power: float
    c: float
    D: float
    b: float
    n_fit: int

    @property
    def rate(self) -> float:
        """``b`` (elliptic) or ``D`` (hyperbolic): positive when the mode decays with ``z``."""
        return self.b if self.power < 1.5 else self.D


def _fit(ks: np.ndarray, lam: np.ndarray, fast_min: np.ndarray, e0: float) -> _Fit:
    """Power, ``c`` and ``D`` or ``b`` of one branch (see the module notes)."""
    resolved = np.abs(lam.real) >= _RESOLVED * e0
    asymptotic = np.abs(lam) <= _ASYMPTOTIC * fast_min
    use = resolved & asymptotic
    n_fit = int(use.sum())
    if n_fit < _MIN_POINTS:
        score = np.minimum(
            np.abs(lam.real) / (_RESOLVED * e0), _ASYMPTOTIC * fast_min / np.abs(lam)
        )
        use = np.zeros(ks.size, dtype=bool)
        use[np.argsort(score)[-_MIN_POINTS:]] = True
    k, z = ks[use], lam[use]
    power = float(np.polyfit(np.log(k), np.log(np.maximum(np.abs(z.real), _EPS * e0)), 1)[0])
    if power < 1.5:
        b = -_coefficient(k, z.real, 1, 1)
        c = -_coefficient(k, z.imag, 1, 1)
        D = np.nan
    else:
        D = -_coefficient(k, z.real, 2, 2)
        c = -_coefficient(k, z.imag, 1, 2)
        b = np.nan
    return _Fit(power, c, D, b, n_fit)


def _kind(side: str, fit: _Fit) -> str:
    ok = fit.rate > 0 if side == "top" else fit.rate < 0
    if not ok:
        return "ill-posed"
    return "elliptic" if fit.power < 1.5 else "hyperbolic"


def validity_range(
    k: np.ndarray,
    lam: np.ndarray,
    c: float,
    rate: float,
    power: float,
    *,
    floor: float = 0.0,
    rtol: float = K_VALID_RTOL,
) -> float:
    """Largest ``k`` up to which a slow branch follows its small-``k`` expansion.

    The expansion is ``q(k) = -i c k - D k^2`` (``power >= 3/2``, ``rate = D``)
    or ``q(k) = -i c k - b k`` (``rate = b``). A ladder point agrees when::

        |Re lambda - Re q| <= rtol |Re lambda| + 10 e0   and
        |Im lambda - Im q| <= rtol |lambda|    + 10 e0,

    ``e0 = floor`` being the size the zero eigenvalues have in floating point
    (the fits absorb it as a constant). Going up from the smallest ``k``, the
    result is where the ratio of error to allowance first reaches one,
    interpolated linearly in ``log k`` between the bracketing ladder points.

    Parameters
    ----------
    k : ndarray
        The ladder (any order, positive).
    lam : ndarray, complex
        The branch ``lambda(k)`` on the ladder.
    c, rate, power : float
        The fitted coefficients (:class:`SlowMode` ``c``, ``D`` or ``b``, ``power``).
    floor : float, keyword-only
        Zero-eigenvalue floor ``e0 >= 0``.
    rtol : float, keyword-only
        Relative agreement in ``(0, 1)`` (default :data:`K_VALID_RTOL`).

    Returns
    -------
    float
        ``max(k)`` when every point agrees, 0 when the smallest does not, or
        NaN when ``c`` or ``rate`` is not finite (no expansion to compare with).

    Raises
    ------
    ValueError
        For ``rtol`` outside ``(0, 1)``, a negative ``floor``, or ``k`` and ``lam``
        of different lengths.
    """
    rtol = tolerance(rtol, "rtol")
    if not real(floor, "floor") >= 0:
        raise ValueError(f"floor must be >= 0, got {floor}")
    if np.shape(k) != np.shape(lam):
        raise ValueError(
            f"k and lam must have the same shape, got {np.shape(k)} and {np.shape(lam)}"
        )
    if not (np.isfinite(c) and np.isfinite(rate)):
        return float("nan")
    order = np.argsort(k)
    k, lam = np.asarray(k, dtype=float)[order], np.asarray(lam)[order]
    q = -1j * c * k - rate * k ** (1 if power < 1.5 else 2)
    slack = 10.0 * floor + _EPS * np.abs(lam)
    ratio = np.maximum(
        np.abs(lam.real - q.real) / (rtol * np.abs(lam.real) + slack),
        np.abs(lam.imag - q.imag) / (rtol * np.abs(lam) + slack),
    )
    bad = np.flatnonzero(ratio > 1.0)
    if not bad.size:
        return float(k[-1])
    i = int(bad[0])
    if i == 0:
        return 0.0
    lo, hi = np.log(ratio[i - 1]) if ratio[i - 1] > 0 else -np.inf, np.log(ratio[i])
    t = 0.0 if np.isinf(lo) else lo / (lo - hi)
    return float(np.exp(np.log(k[i - 1]) + t * (np.log(k[i]) - np.log(k[i - 1]))))


@dataclass(frozen=True)
class _Window:
    """Every slow branch of one window, per sub-network."""

    T: Transport
    counts: tuple[tuple[int, int], ...]
    floors: tuple[float, ...]
    branches: tuple[_Branches, ...]
    fits: tuple[tuple[_Fit, ...], ...]
    sides: tuple[tuple[str, ...], ...]


def _solver(T: Transport, sub: np.ndarray, solver: str) -> str:
    """``"dense"`` or ``"sparse"`` for one sub-network (``"auto"``: sparse from
    :data:`SPARSE_MIN_SIZE` on, where the model has no horizontal chains)."""
    if solver == "auto":
        return "sparse" if not T.horizontal.size and sub.size >= SPARSE_MIN_SIZE else "dense"
    if solver == "sparse" and T.horizontal.size:
        raise ValueError("solver='sparse' needs a model without horizontal chains (4N-fold)")
    return solver


def _analyse(fp: FixedPoint, ks: np.ndarray, rank_rtol: float, solver: str) -> _Window:
    T = transport(fp)
    zm = zero_modes(T, rtol=rank_rtol)
    counts, floors, branches, fits, sides = [], [], [], [], []
    for sub, nb, norm in zip(T.subnetworks, zm.kernel_dims, zm.norms, strict=True):
        geo, alg = nb[0], nb[-1]
        w_A0 = np.linalg.eigvals(zm.A0[np.ix_(sub, sub)])
        w0 = np.sort(np.abs(w_A0))
        e0 = max(float(w0[alg - 1]) if alg else 0.0, _EPS * norm)
        br = _track(T, sub, ks, alg, _solver(T, sub, solver), w_A0)
        fs = tuple(_fit(ks, br.lam[:, j], br.fast_min, e0) for j in range(alg))
        n_down = int(np.sum(T.cos[T.active][sub] > 0))
        n_top = min(max(n_down - br.n_fast_decaying, 0), alg)
        # Decaying modes first, then by Re lambda at k_max.
        order = sorted(range(alg), key=lambda j: (not fs[j].rate > 0, br.lam[0, j].real))
        side = np.full(alg, "bottom", dtype=object)
        side[order[:n_top]] = "top"
        counts.append((geo, alg))
        floors.append(e0)
        branches.append(br)
        fits.append(fs)
        sides.append(tuple(side))
    return _Window(T, tuple(counts), tuple(floors), tuple(branches), tuple(fits), tuple(sides))


def _matching_sub(own: Transport, other: Transport, sub: np.ndarray) -> int:
    """Index of the sub-network of ``other`` holding the chain ``sub[0]`` of ``own``."""
    fp, fq = own.fixed_point, other.fixed_point
    flat = own.active[sub[0]]
    n, level = divmod(int(flat), fp.n_levels)
    flat_other = n * fq.n_levels + int(fp.m[level] - fq.m[0])
    pos = int(np.flatnonzero(other.active == flat_other)[0])
    return next(i for i, s in enumerate(other.subnetworks) if pos in s)


def _match_branches(a: np.ndarray, b: np.ndarray) -> dict[int, int]:
    """Pair branches of two windows by their relative distance along the ladder."""
    cost = np.mean(
        np.abs(a[:, :, None] - b[:, None, :]) / (np.abs(a[:, :, None]) + np.abs(b[:, None, :])),
        axis=0,
    )
    rows, cols = linear_sum_assignment(cost)
    return dict(zip(rows.tolist(), cols.tolist(), strict=True))


def _agree(values: list[float], rtol: float, absolute: bool) -> bool:
    v = np.asarray(values, dtype=float)
    if np.all(np.isnan(v)):
        return True
    if np.any(np.isnan(v)):
        return False
    spread = np.max(v) - np.min(v)
    return bool(spread <= rtol * (1.0 if absolute else np.max(np.abs(v))))


def _amplitudes(win: _Window, g: np.ndarray, ks: np.ndarray) -> list[tuple[float, np.ndarray]]:
    """``sigma_zz`` contribution of every slow branch at small ``k`` (half-space problem).

    On each sub-network ``u(z) = sum_j a_j v_j e^{lambda_j z}`` over the
    top-controlled modes (slow ones on the top side and the decaying fast
    ones) with ``u_down(0) = g``; slow mode ``j`` contributes
    ``a_j sum_i f_i cos^2 theta_i rebuild(v_j)_i``. ``Re sigma`` is even in
    ``k`` and ``Im sigma`` odd, so the smallest ``k`` is best, as long as the
    slow eigenvalues are apart by ``10^3 e0`` (else their eigenvectors are
    mixed by the zero-eigenvalue floor): that smallest ``k`` is used, or
    ``k_max`` where none qualifies (then near-Jordan pairs may carry large,
    cancelling amplitudes; their sum is still meaningful).

    Returns
    -------
    list of (k, sigma) per sub-network
    """
    T = win.T
    weight = T.stress_weights[0]
    g_full = np.zeros(T.size)
    g_full[T.down] = g
    is_down = T.cos[T.active] > 0
    out = []
    for sub, br, side, e0 in zip(T.subnetworks, win.branches, win.sides, win.floors, strict=True):
        sep = np.abs(br.lam[:, :, None] - br.lam[:, None, :])
        sep[:, np.arange(sep.shape[1]), np.arange(sep.shape[1])] = np.inf
        ok = np.flatnonzero(np.min(sep, axis=(1, 2), initial=np.inf) >= 1e3 * e0)
        i = int(ok[-1]) if ok.size else 0
        w, V, slow = br.decompositions[i]
        if br.solver == "sparse":  # the half-space problem needs every decaying mode
            w, V = np.linalg.eig(_block(T, ks[i], sub))
            V = V / np.linalg.norm(V, axis=0)
            slow = linear_sum_assignment(np.abs(br.lam[i][:, None] - w[None, :]))[1]
        fast = np.setdiff1d(np.arange(sub.size), slow)
        top = np.concatenate([slow[np.asarray(side) == "top"], fast[w[fast].real < 0]])
        d = is_down[sub]
        a = np.linalg.lstsq(V[np.ix_(d, top)], g_full[sub][d].astype(complex), rcond=None)[0]
        sig = np.zeros(slow.size, dtype=complex)
        for j, s in enumerate(slow):
            hit = np.flatnonzero(top == s)
            if hit.size:
                u = np.zeros(T.size, dtype=complex)
                u[sub] = V[:, s]
                sig[j] = a[hit[0]] * np.sum(weight * T.rebuild(ks[i], u))
        out.append((float(ks[i]), sig))
    return out


def slow_modes(
    fixed_point: FixedPoint,
    *,
    window: Literal["converge", "given"] = "converge",
    load: str | np.ndarray = "needle",
    extend: int | Sequence[int] = 10,
    k_max: float = 1e-2,
    k_min: float = 1e-6,
    n_k: int = 14,
    rtol: float = 1e-3,
    rank_rtol: float = DEFAULT_RTOL,
    max_levels: int = MAX_SLOW_LEVELS,
    solver: Literal["auto", "dense", "sparse"] = "auto",
) -> SlowModes:
    """Every slow mode of a fixed point: ``c``, ``D`` or ``b``, kind, side and load amplitude.

    Parameters
    ----------
    fixed_point : FixedPoint
        An admissible fixed point.
    window : {"converge", "given"}, keyword-only
        ``"converge"`` (default): the window is chosen by the convergence of
        the slow modes themselves. It starts from the window that
        ``tol = 1e-4`` picks from the closed form
        (:meth:`fixedpoints.FixedPoint.windowed`) and is compared with the same
        window extended by ``extend`` weak levels; while some mode differs
        (kind, ``c``, ``D`` or ``b`` beyond ``rtol``) the extended window becomes
        the reference and is extended again, up to ``max_levels`` levels, with a
        :class:`SlowModeWarning` if the modes still do not agree. ``"given"``:
        the fixed point's own window is the reference, compared with
        ``fp.with_window(m_lo - e, m_hi)`` for each ``e`` of ``extend``.
        The 6-fold model (single level) is trivially converged either way.
    load : str or ndarray, keyword-only
        Top load ``u_down(0) = g`` passed to :func:`response.bvp.loads.make_load`
        (point footprint): ``"needle"`` (default; equal injection, 1/2 each,
        into the directions ``1`` and ``n_dirs`` at the level carrying most
        stress ``f_m sum_n P[n, m]``) or a vector over ``Transport.down``.
    extend : int or sequence of int, keyword-only
        Weak levels added for the comparison (an int for ``window="converge"``).
    k_max, k_min, n_k : keyword-only
        Geometric ladder of ``n_k`` wavenumbers from ``k_max`` down to ``k_min``.
    rtol : float, keyword-only
        Agreement between windows required for ``converged`` (relative for
        ``D`` and ``b``, absolute for ``c``).
    rank_rtol : float, keyword-only
        Rank tolerance of :func:`fixedpoints.neutral.neutral_manifold`, which
        counts the zero modes from the growth of ``dim ker M(0)^r``.
    max_levels : int, keyword-only
        Most levels of a reference window when ``window="converge"``.
    solver : {"auto", "dense", "sparse"}, keyword-only
        How the eigenvalues on the ``k`` ladder are computed: ``"dense"``, a
        full decomposition of ``M(k)`` per sub-network and ``k``;
        ``"sparse"``, shift-invert Arnoldi (``scipy.sparse.linalg.eigs``,
        ``sigma = 0``) on the sparse ``M(k)`` for the ``n0 + 6`` eigenvalues
        nearest 0 (4N-fold models only), with one dense decomposition per
        sub-network left for the fast-mode count and the load amplitudes;
        ``"auto"`` (default), sparse on sub-networks of order
        :data:`SPARSE_MIN_SIZE` or more. The two agree to the accuracy of the
        eigenvalues (``tests/test_spectrum.py``). The zero-mode count comes
        from the ranks of powers of ``M(0)`` either way.

    Returns
    -------
    SlowModes
        On the reference window (``SlowModes.fixed_point``), with every window
        compared in ``windows``.

    Raises
    ------
    ValueError
        For a non-admissible fixed point, a bad ladder, or slow eigenvalues
        not separated from the fast ones at ``k_min``.

    Examples
    --------
    >>> import fixedpoints as fx
    >>> from response import slow_modes
    >>> S = slow_modes(fx.sixfold(2.0))
    >>> S.classification, [round(m.c, 6) for m in S.top]
    ('hyperbolic', [-0.57735, 0.57735])
    """
    instance(fixed_point, "fixed_point", FixedPoint)
    solver = choice(solver, "solver", ("auto", "dense", "sparse"))
    if not fixed_point.admissible:
        raise ValueError(
            f"fixed_point {fixed_point.label} is not admissible: {'; '.join(fixed_point.issues)}"
        )
    choice(window, "window", ("converge", "given"))
    k_max, k_min = positive(k_max, "k_max"), positive(k_min, "k_min")
    if not k_min < k_max:
        raise ValueError(f"need k_min < k_max, got k_min = {k_min:g}, k_max = {k_max:g}")
    n_k = integer(n_k, "n_k", lo=_MIN_POINTS)
    rtol, rank_rtol = tolerance(rtol, "rtol"), tolerance(rank_rtol, "rank_rtol")
    max_levels = integer(max_levels, "max_levels", lo=2)
    if np.ndim(extend) == 0:
        extend = integer(extend, "extend", lo=1)
    else:
        extend = [integer(e, "extend", lo=1) for e in extend]
    ks = np.geomspace(k_max, k_min, n_k)
    # Small dense eigen-problems: one BLAS thread is faster (and far faster on a
    # loaded machine) than a threaded BLAS.
    with threadpool_limits(limits=1, user_api="blas"):
        if window == "given" or not fixed_point.star.level_shift:
            S = _given_windows(fixed_point, ks, load, extend, rtol, rank_rtol, solver)
        else:
            S = _converged_window(
                fixed_point, ks, load, extend, rtol, rank_rtol, max_levels, solver
            )
    _warn_unresolved(S)
    return S


def _warn_unresolved(S: SlowModes) -> None:
    """A :class:`SlowModeWarning` naming the modes no ladder point resolved."""
    bad = [m for m in S.modes if not m.resolved]
    if not bad:
        return
    pt = all(np.isfinite(m.D_pt) for m in bad)
    warnings.warn(
        f"{S.fixed_point.label}: {len(bad)} slow mode(s) (c = "
        f"{', '.join(f'{m.c:.4g}' for m in bad)}) not resolved on the ladder k = "
        f"{bad[0].k[-1]:.3g}..{bad[0].k[0]:.3g}: |Re lambda| stays below 10 times the "
        f"rounding floor of M(0) (e0 = {max(S.zero_floor):.3g}) wherever the branch is "
        "asymptotic; "
        + (
            "kind, c and D are taken from perturbation theory (D_pt)"
            if pt
            else "their kind and D or b are not reliable"
        ),
        SlowModeWarning,
        stacklevel=3,
    )


def _given_windows(fixed_point, ks, load, extend, rtol, rank_rtol, solver) -> SlowModes:
    """``slow_modes(window="given")``: the own window against each extension."""
    fps = [fixed_point]
    if fixed_point.star.level_shift:
        lo, hi = int(fixed_point.m[0]), int(fixed_point.m[-1])
        for e in np.atleast_1d(extend):  # each >= 1: checked by slow_modes
            fps.append(fixed_point.with_window(lo - int(e), hi))
    return _modes([_analyse(fp, ks, rank_rtol, solver) for fp in fps], ks, load, rtol)


def _converged_window(
    fixed_point, ks, load, extend, rtol, rank_rtol, max_levels, solver
) -> SlowModes:
    """``slow_modes(window="converge")``: extend the weak end until the modes agree."""
    step = int(extend) if np.ndim(extend) == 0 else -1
    if step < 1:
        raise ValueError(f"window='converge' needs one extension step extend >= 1, got {extend}")
    base = fixed_point.windowed(_START_TOL)
    wins = [
        _analyse(base, ks, rank_rtol, solver),
        _analyse(_extended(base, step), ks, rank_rtol, solver),
    ]
    while True:
        S = _modes(wins, ks, load, rtol, amplitudes=False)
        if S.converged:
            return _modes(wins, ks, load, rtol)
        nxt = _extended(wins[1].T.fixed_point, step)
        if nxt.n_levels > max_levels:
            S = _modes(wins, ks, load, rtol)
            warnings.warn(
                f"{fixed_point.label}: slow modes still differ between the windows "
                f"m_lo = {wins[0].T.fixed_point.m[0]} and {wins[1].T.fixed_point.m[0]} "
                f"(rtol {rtol:g}); a larger window would exceed max_levels = {max_levels}",
                SlowModeWarning,
                stacklevel=3,
            )
            return S
        wins = [wins[1], _analyse(nxt, ks, rank_rtol, solver)]


def _extended(fp: FixedPoint, step: int) -> FixedPoint:
    return fp.with_window(int(fp.m[0]) - step, int(fp.m[-1]))


def _modes(
    wins: list[_Window], ks: np.ndarray, load, rtol: float, amplitudes: bool = True
) -> SlowModes:
    """The slow modes of the reference window ``wins[0]``, compared with ``wins[1:]``.

    ``amplitudes=False`` leaves every ``sigma_zz`` 0 (a comparison that is not
    returned to the user does not need the half-space problem, which costs a
    full eigen-decomposition per sub-network).
    """
    fps = [w.T.fixed_point for w in wins]
    fixed_point = fps[0]
    own = wins[0]
    T = own.T
    ld = make_load(T, load, w0=0.0)
    if amplitudes:
        sigma = _amplitudes(own, ld.g, ks)
    else:
        sigma = [(float(ks[-1]), np.zeros(alg, dtype=complex)) for _, alg in own.counts]
    M0, M1, M2 = T.expansion()
    windows = tuple((int(fp.m[0]), int(fp.m[-1])) for fp in fps)

    modes = []
    for s, sub in enumerate(T.subnetworks):
        geo, alg = own.counts[s]
        c_pt = D_pt = np.full(alg, np.nan)
        if geo == alg and alg:
            ix = np.ix_(sub, sub)
            c_pt, D_pt = _perturbative(M0[ix], M1[ix], M2[ix], alg)
            _, pt_of = linear_sum_assignment(
                np.abs(np.array([f.c for f in own.fits[s]])[:, None] - c_pt[None, :])
            )
            c_pt, D_pt = c_pt[pt_of], D_pt[pt_of]
        per_window = []
        for win in wins[1:]:
            t = _matching_sub(T, win.T, sub)
            pairs = _match_branches(own.branches[s].lam, win.branches[t].lam)
            per_window.append((t, pairs))
        for j, fit in enumerate(own.fits[s]):
            if fit.n_fit < _MIN_POINTS and np.isfinite(D_pt[j]):
                # No point resolved: the fit is rounding noise, perturbation theory is not.
                fit = _Fit(2.0, float(c_pt[j]), float(D_pt[j]), np.nan, fit.n_fit)
            fits, kinds = [fit], [_kind(own.sides[s][j], fit)]
            for win, (t, pairs) in zip(wins[1:], per_window, strict=True):
                if j in pairs:
                    f = win.fits[t][pairs[j]]
                    fits.append(f)
                    kinds.append(_kind(win.sides[t][pairs[j]], f))
                else:
                    fits.append(_Fit(np.nan, np.nan, np.nan, np.nan, 0))
                    kinds.append("")
            converged = (
                len(set(kinds)) == 1
                and all(f.n_fit >= _MIN_POINTS for f in fits)
                and _agree([f.c for f in fits], rtol, absolute=True)
                and _agree([f.D for f in fits], rtol, absolute=False)
                and _agree([f.b for f in fits], rtol, absolute=False)
            )
            modes.append(
                SlowMode(
                    subnetwork=s,
                    side=own.sides[s][j],
                    kind=kinds[0],
                    power=fit.power,
                    c=fit.c,
                    D=fit.D,
                    b=fit.b,
                    c_pt=float(c_pt[j]),
                    D_pt=float(D_pt[j]),
                    sigma_zz=complex(sigma[s][1][j]),
                    sigma_k=sigma[s][0],
                    k=tuple(ks.tolist()),
                    eigenvalues=tuple(own.branches[s].lam[:, j].tolist()),
                    n_fit=fit.n_fit,
                    resolved=fit.n_fit >= _MIN_POINTS,
                    windows=windows,
                    c_windows=tuple(f.c for f in fits),
                    D_windows=tuple(f.D for f in fits),
                    b_windows=tuple(f.b for f in fits),
                    kind_windows=tuple(kinds),
                    converged=bool(converged),
                    k_valid=validity_range(
                        ks,
                        own.branches[s].lam[:, j],
                        fit.c,
                        fit.rate,
                        fit.power,
                        floor=own.floors[s],
                    ),
                )
            )
    modes.sort(key=lambda m: (m.subnetwork, m.side != "top", m.c))
    return SlowModes(
        fixed_point=fixed_point,
        modes=tuple(modes),
        zero_modes=tuple(a for _, a in own.counts),
        semisimple=tuple(g == a for g, a in own.counts),
        zero_floor=own.floors,
        windows=windows,
        injected_force=float(ld.injected_force[1]),
        solvers=tuple(b.solver for b in own.branches),
    )
