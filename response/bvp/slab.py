"""Stable mode-matching solver for ``du/dz = A u`` on a slab ``0 <= z <= d``.

The solution is written in invariant subspaces ``A W_g = W_g T_g`` of ``A``,
``u(z) = sum_g W_g exp(T_g (z - a_g)) c_g``, each anchored where its exponential
is largest (DISORT-style scaling: ``a_g = 0`` for ``Re lambda <= 0``, ``a_g = d``
for ``Re lambda > 0``), so no scalar exponential exceeds one at any depth. The
coefficients solve the matching system ``M c = g`` of the boundary conditions.
Normal path ("eig"): one eigen-decomposition. Defective or nearly defective
``A`` (``cond(V) > max_basis_condition``, e.g. a Jordan block at 0): "schur"
path, an ordered Schur form split into decaying / central / growing groups,
block-diagonalised by Sylvester equations; the central group is propagated
by ``expm``, and so is the cluster of ill-conditioned eigenvalues of the
decaying and the growing group, split off again by a Schur reordering and a
Sylvester equation, while the rest of each is diagonalised (Bavely and
Stewart's block diagonalisation, SIAM J. Numer. Anal. 16, 1979, in its simplest
form).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy.linalg import expm, lapack, schur

from fixedpoints.reprs import ShortRepr
from fixedpoints.validate import choice, depths, positive

__all__ = ["SlabSolution", "SlabWarning", "solve_slab"]

_EPS = np.finfo(float).eps
_TINY = np.finfo(float).tiny


class SlabWarning(RuntimeWarning):
    """A slab solution failed a residual or conditioning check."""


@dataclass(frozen=True, eq=False, repr=False)
class SlabSolution(ShortRepr):
    """Solution of ``du/dz = A u`` at the requested depths.

    Attributes
    ----------
    z : ndarray, shape (nz,)
        Depths.
    u, dudz : ndarray, shape (nz, n) or (nz, n, n_rhs), complex
        Solution and its derivative ``sum_g W_g T_g exp(T_g (z - a_g)) c_g``.
    eigenvalues : ndarray, shape (n,)
        Eigenvalues of ``A`` (Schur diagonal on the "schur" path).
    method : {"eig", "schur"}
        Decomposition used.
    residual_bc : float
        ``||B u_b - g|| / (||B|| ||u_b|| + ||g||)`` over both boundaries.
    residual_ode : float
        ``||u' - A u|| / (||A|| ||u|| + tiny)`` over all ``z`` (modal form).
    condition : float
        2-norm condition number of the matching matrix ``M``.
    basis_condition : float
        Condition number of the modal basis ``W = [W_g]``.
    """

    z: np.ndarray
    u: np.ndarray
    dudz: np.ndarray
    eigenvalues: np.ndarray
    method: str
    residual_bc: float
    residual_ode: float
    condition: float
    basis_condition: float


@dataclass(frozen=True)
class _Group:
    """Invariant subspace ``A W = W T`` anchored at ``z = anchor`` (1-D ``T``: diagonal)."""

    W: np.ndarray
    T: np.ndarray
    anchor: float


def _propagate(group: _Group, z: np.ndarray, c: np.ndarray) -> np.ndarray:
    """``X(z) = exp(T (z - a)) c`` for all ``z`` at once, shape (nz, m, n_rhs)."""
    s = np.asarray(z, dtype=float) - group.anchor
    with np.errstate(under="ignore"):
        if group.T.ndim == 1:
            return np.exp(np.outer(s, group.T))[:, :, None] * c[None]
        return expm(s[:, None, None] * group.T[None]) @ c


def _eig_groups(lam: np.ndarray, V: np.ndarray, depth: float, scale: float) -> list[_Group]:
    """Diagonal groups: ``Re lambda <= 0`` anchored at 0, ``Re lambda > 0`` at ``d``.

    For ``d = inf`` the growing modes are dropped; ``Re lambda <= sqrt(eps) ||A||``
    counts as non-growing (rounding of a semisimple zero eigenvalue).
    """
    if np.isinf(depth):
        keep = lam.real <= np.sqrt(_EPS) * scale
        return [_Group(V[:, keep], lam[keep], 0.0)]
    grow = lam.real > 0
    return [_Group(V[:, ~grow], lam[~grow], 0.0), _Group(V[:, grow], lam[grow], depth)]


#: Eigenvalue conditions ``||y|| ||x|| / |y^H x|`` tried in turn by the Schur path:
#: eigenvalues of a decaying or growing group above the threshold form the cluster
#: propagated by ``expm``, the rest are diagonalised; a smaller threshold (a larger
#: cluster) is tried while the decoupling is too ill-conditioned.
_CLUSTER_CONDITIONS = (1e3, 1e2, 1e1)

#: Largest ``||Y||_F`` of the Sylvester solution that splits a cluster off: the basis
#: ``[W_B, W_R + W_B Y]`` then keeps the condition of the group's own basis within
#: about this factor.
_MAX_COUPLING = 1e3


def _decouple(T: np.ndarray, k: int) -> np.ndarray:
    """``Y`` with ``T_a Y - Y T_c = -T_b`` for ``T = [[T_a, T_b], [0, T_c]]`` upper triangular.

    LAPACK's triangular Sylvester solver (``ztrsyl``): the blocks are already
    in Schur form, so no further decomposition is needed.
    """
    Y, sc, info = lapack.ztrsyl(T[:k, :k], T[k:, k:], -T[:k, k:], isgn=-1)
    if info < 0:
        raise ValueError(f"ztrsyl: argument {-info} is invalid")
    return Y / sc


def _reorder(T: np.ndarray, select: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    """Reorder an upper triangular ``T`` so the selected diagonal entries come first
    (``ztrsen``): ``T = Q T' Q^H``; returns ``T'``, ``Q`` and the number selected."""
    Ts, Q, _, b, _, _, info = lapack.ztrsen(
        select.astype(np.int32), T, np.eye(T.shape[0], dtype=complex), job="N"
    )
    if info != 0:
        raise np.linalg.LinAlgError(f"ztrsen failed (info = {info})")
    return Ts, Q, int(b)


def _eigen_conditions(T: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Eigenvalues, unit eigenvectors and eigenvalue conditions of ``T`` (inf if singular)."""
    lam, X = np.linalg.eig(T)
    X = X / np.linalg.norm(X, axis=0)
    try:
        left = np.linalg.norm(np.linalg.inv(X), axis=1)  # ||y_i|| with y_i^H x_i = 1
    except np.linalg.LinAlgError:
        left = np.full(lam.size, np.inf)
    return lam, X, left


def _split_off(g: _Group) -> list[_Group]:
    """Diagonalise a triangular group, keeping its ill-conditioned eigenvalues in one block.

    With ``T = X diag(lambda) X^-1``: if every eigenvalue condition is at
    most ``_CLUSTER_CONDITIONS[0]`` the group is diagonal. Otherwise the
    eigenvalues above a threshold are moved to the front of a reordered Schur
    form, ``T = Q [[T_B, T_BR], [0, T_R]] Q^H``, and decoupled by the
    Sylvester equation ``T_B Y - Y T_R = -T_BR`` as long as
    ``||Y||_F <= _MAX_COUPLING`` (else the next, smaller threshold is tried);
    ``T_R`` is diagonalised when its eigenvalues are well-conditioned (else it
    stays triangular too). The group is returned whole when no threshold works.
    """
    T = g.T
    m = T.shape[0]
    if T.ndim == 1 or m == 0:
        return [g]
    lam, X, left = _eigen_conditions(T)
    if np.all(left <= _CLUSTER_CONDITIONS[0]):
        return [_Group(g.W @ X, lam, g.anchor)]
    from scipy.optimize import linear_sum_assignment  # scipy.optimize: slow to import

    # T is triangular: its eigenvalues are its diagonal; find which entry each one is.
    _, on_diag = linear_sum_assignment(np.abs(lam[:, None] - np.diag(T)[None, :]))
    for threshold in _CLUSTER_CONDITIONS:
        select = np.zeros(m, dtype=bool)
        select[on_diag[~(left <= threshold)]] = True
        if select.all():
            break
        Ts, Q, b = _reorder(T, select)
        Y = _decouple(Ts, b)
        if not np.linalg.norm(Y) <= _MAX_COUPLING:
            continue
        W = g.W @ Q
        W_B, W_R = W[:, :b], W[:, b:] + W[:, :b] @ Y
        T_R = Ts[b:, b:]
        lam_R, X_R, left_R = _eigen_conditions(T_R)
        rest = (
            _Group(W_R @ X_R, lam_R, g.anchor)
            if np.all(left_R <= _CLUSTER_CONDITIONS[0])
            else _Group(W_R, T_R, g.anchor)
        )
        return [_Group(W_B, Ts[:b, :b], g.anchor), rest]
    return [g]


def _schur_groups(
    A: np.ndarray, depth: float, scale: float, width: float, zero_tol: float, limit: float
) -> tuple[list[_Group], np.ndarray, float]:
    """Decaying / central / growing groups from an ordered complex Schur form.

    ``A = Q T Q^H`` with ``T = [[T0, *, *], [0, T1, *], [0, 0, T2]]``; each split
    ``[[Ta, Tb], [0, Tc]]`` is removed by ``X = [[I, Y], [0, I]]`` with
    ``Ta Y - Y Tc = -Tb``, so ``A (Q X) = (Q X) diag(T0, T1, T2)``. Finite ``d``:
    central means ``|Re lambda| d <= width``. ``d = inf``: central means
    ``|lambda| <= zero_tol ||A||``, and only its null space (constants) is bounded.
    The decaying and the growing group are then split further by
    :func:`_split_off` where that leaves the basis no worse conditioned than
    ``limit`` or ``cond(Q X)``. Returns the groups, the eigenvalues and the
    condition of the basis used.
    """
    n = A.shape[0]
    finite = np.isfinite(depth)

    def label(x: complex) -> int:
        if finite:
            return 0 if x.real * depth < -width else (2 if x.real * depth > width else 1)
        if abs(x) <= zero_tol * scale:
            return 1
        return 0 if x.real <= np.sqrt(_EPS) * scale else 2

    T, Q, k0 = schur(A, output="complex", sort=lambda x: label(x) == 0)
    k1 = 0
    if k0 < n:
        T2, Q2, k1 = _reorder(T[k0:, k0:], np.array([label(x) == 1 for x in np.diag(T)[k0:]]))
        Q[:, k0:] = Q[:, k0:] @ Q2
        T[:k0, k0:] = T[:k0, k0:] @ Q2
        T[k0:, k0:] = T2
    X = np.eye(n, dtype=complex)
    for k in (k0, k0 + k1):
        if 0 < k < n:
            Y = _decouple(T, k)
            T[:k, k:] = 0.0
            X[:, k:] += X[:, :k] @ Y
    W = Q @ X
    i, j, h = slice(0, k0), slice(k0, k0 + k1), slice(k0 + k1, n)
    decaying = _Group(W[:, i], T[i, i], 0.0)
    central = _Group(W[:, j], T[j, j], 0.0)
    growing = _Group(W[:, h], T[h, h], depth)
    dec = _split_off(decaying)
    gro = _split_off(growing) if finite else [growing]
    basis_cond = float(np.linalg.cond(np.hstack([g.W for g in dec + [central] + gro])))
    if basis_cond > limit:
        # The split groups, unless their basis is worse conditioned than the blocks' own.
        cond_W = float(np.linalg.cond(W))
        if cond_W < basis_cond:
            dec, gro, basis_cond = [decaying], [growing], cond_W
    decaying, growing = dec, gro
    if not finite:  # only the null space of the zero cluster (constants) is bounded
        _, s, Vh = np.linalg.svd(T[j, j])
        N = Vh[s <= zero_tol * scale].conj().T
        central, growing = _Group(W[:, j] @ N, N.conj().T @ T[j, j] @ N, 0.0), []
    groups = [g for g in decaying + [central] + growing if g.W.shape[1] > 0]
    return groups, np.diag(T).copy(), basis_cond


def _matching_matrix(groups: list[_Group], Bs: list[np.ndarray], ends: np.ndarray) -> np.ndarray:
    """``M = [[B_top W_g exp(T_g (0 - a_g))], [B_bot W_g exp(T_g (d - a_g))]]``."""
    cols = []
    for g in groups:
        E = _propagate(g, ends, np.eye(g.W.shape[1]))
        cols.append(np.vstack([B @ g.W @ e for B, e in zip(Bs, E, strict=True)]))
    return np.hstack(cols)


def _solve_matching(M: np.ndarray, G: np.ndarray) -> tuple[np.ndarray, float]:
    """``c = M^+ G`` by SVD (singular values below ``eps s_max`` dropped); ``cond(M)``."""
    U, s, Vh = np.linalg.svd(M)
    keep = s > _EPS * s[0] * max(M.shape)
    c = Vh[keep].conj().T @ ((U[:, keep].conj().T @ G) / s[keep, None])
    cond = s[0] / s[-1] if s[-1] > 0 else np.inf
    return c, float(cond)


def _evaluate(
    groups: list[_Group], A: np.ndarray, z: np.ndarray, c: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``u = sum W X``, ``u' = sum W T X`` and ``u' - A u = sum (W T - A W) X``."""
    shape = (len(z), A.shape[0], c.shape[1])
    u, du, r = (np.zeros(shape, dtype=complex) for _ in range(3))
    start = 0
    for g in groups:
        m = g.W.shape[1]
        X = _propagate(g, z, c[start : start + m])
        start += m
        WT = g.W * g.T if g.T.ndim == 1 else g.W @ g.T
        u += g.W @ X
        du += WT @ X
        r += (WT - A @ g.W) @ X
    return u, du, r


def _boundary_matrix(spec: np.ndarray, n: int, name: str) -> np.ndarray:
    """Rows of the identity for an index array, else a validated (rows, n) matrix."""
    arr = np.asarray(spec)
    if arr.ndim == 1:
        if arr.size and not np.issubdtype(arr.dtype, np.integer):
            raise ValueError(f"{name} as a 1-D array must hold integer indices")
        idx = arr.astype(int)
        if np.any((idx < 0) | (idx >= n)) or len(np.unique(idx)) != len(idx):
            raise ValueError(f"{name} indices must be distinct and in [0, {n - 1}]")
        return np.eye(n, dtype=complex)[idx]
    if arr.ndim != 2 or arr.shape[1] != n or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be an index array or a finite (rows, {n}) matrix")
    return arr.astype(complex)


def _rhs(g: np.ndarray, rows: int, name: str) -> np.ndarray:
    """Validated right-hand side as a (rows, n_rhs) complex array."""
    arr = np.asarray(g, dtype=complex)
    if arr.ndim not in (1, 2) or arr.shape[0] != rows:
        raise ValueError(f"{name} must have shape ({rows},) or ({rows}, n_rhs), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite (no NaN or inf)")
    return arr[:, None] if arr.ndim == 1 else arr


def solve_slab(
    A: np.ndarray,
    depth: float,
    z: np.ndarray,
    *,
    top: np.ndarray,
    g_top: np.ndarray,
    bottom: np.ndarray | None = None,
    g_bottom: np.ndarray | None = None,
    rtol: float = 1e-8,
    method: Literal["auto", "eig", "schur"] = "auto",
    max_basis_condition: float = 1e6,
    max_condition: float = 1e10,
    central_width: float = 1.0,
    zero_tol: float = 1e-4,
) -> SlabSolution:
    """Solve ``du/dz = A u``, ``B_top u(0) = g_top``, ``B_bot u(d) = g_bot``.

    Parameters
    ----------
    A : array_like, shape (n, n)
        Real or complex, finite.
    depth : float
        ``d > 0`` or ``np.inf`` (then ``u`` must stay bounded and ``bottom`` is None).
    z : array_like, shape (nz,)
        Depths in ``[0, depth]``.
    top, bottom : array_like
        Integer indices of prescribed components (``B`` = identity rows) or a
        ``(rows, n)`` matrix ``B``. For finite ``d`` the rows must add to ``n``;
        ``bottom=None`` means no bottom rows.
    g_top, g_bottom : array_like, shape (rows,) or (rows, n_rhs)
        Prescribed values; several columns share one decomposition.
        ``g_bottom`` defaults to zero.
    rtol : float
        Residual level above which a `SlabWarning` is issued.
    method : {"auto", "eig", "schur"}
        "auto" uses "eig" unless ``cond(V) > max_basis_condition``.
    max_basis_condition, max_condition : float
        Warning (and fallback) thresholds for ``cond(W)`` and ``cond(M)``.
    central_width : float
        ``w``: the Schur path propagates ``|Re lambda| d <= w`` by ``expm``.
    zero_tol : float
        ``d = inf``, Schur path: ``|lambda| <= zero_tol ||A||`` is the zero cluster.

    Returns
    -------
    SlabSolution

    Notes
    -----
    A singular or ill-conditioned matching system (boundary rows that do not
    determine the solution, or ``d = inf`` rows that cannot control the decaying
    modes) does not raise: it gives a `SlabWarning` and the least-squares
    (pseudo-inverse) coefficients; ``residual_bc`` shows whether ``g`` was met.
    For ``d = inf`` the number of bounded modes must equal the top row count.
    """
    A = np.asarray(A, dtype=complex)
    if A.ndim != 2 or A.shape[0] != A.shape[1] or A.shape[0] == 0:
        raise ValueError(f"A must be a square (n, n) array with n >= 1, got shape {A.shape}")
    if not np.all(np.isfinite(A)):
        raise ValueError("A must be finite (no NaN or inf)")
    n = A.shape[0]
    if not (isinstance(depth, float | np.floating) and depth == np.inf):
        depth = positive(depth, "depth")  # finite, or np.inf for a half-space
    depth = float(depth)
    z = depths(z, depth, nonempty=False)
    rtol = positive(rtol, "rtol")
    choice(method, "method", ("auto", "eig", "schur"))
    max_basis_condition = positive(max_basis_condition, "max_basis_condition")
    max_condition = positive(max_condition, "max_condition")
    central_width = positive(central_width, "central_width")
    zero_tol = positive(zero_tol, "zero_tol")
    finite = np.isfinite(depth)
    if not finite and (bottom is not None or g_bottom is not None):
        raise ValueError("bottom and g_bottom must be None for depth=inf")
    B_top = _boundary_matrix(top, n, "top")
    B_bot = np.zeros((0, n), complex) if bottom is None else _boundary_matrix(bottom, n, "bottom")
    p, q = B_top.shape[0], B_bot.shape[0]
    if finite and p + q != n:
        raise ValueError(f"top and bottom must prescribe n = {n} rows in total, got {p} + {q}")
    if not finite and p == 0:
        raise ValueError("top must prescribe at least one row for depth=inf")
    G_top = _rhs(g_top, p, "g_top")
    multi = np.ndim(g_top) == 2
    G_bot = np.zeros((q, G_top.shape[1]), complex)
    if g_bottom is not None:
        G_bot = _rhs(g_bottom, q, "g_bottom")
        if np.ndim(g_bottom) != np.ndim(g_top) or G_bot.shape[1] != G_top.shape[1]:
            raise ValueError("g_bottom must have the same number of columns (n_rhs) as g_top")

    scale = float(np.linalg.norm(A, 2))
    used = "schur"
    if method != "schur":
        lam, V = np.linalg.eig(A)
        basis_cond = float(np.linalg.cond(V))
        if method == "eig" or basis_cond <= max_basis_condition:
            groups, used = _eig_groups(lam, V, depth, scale), "eig"
    if used == "schur":
        groups, lam, basis_cond = _schur_groups(
            A, depth, scale, central_width, zero_tol, max_basis_condition
        )
    kept = sum(g.W.shape[1] for g in groups)
    if not finite and kept != p:
        raise ValueError(
            f"depth=inf: top prescribes {p} rows but {kept} modes stay bounded "
            "(Re lambda <= 0); a bounded solution needs the two counts to be equal"
        )

    Bs, Gs = ([B_top, B_bot], [G_top, G_bot]) if finite else ([B_top], [G_top])
    ends = np.array([0.0, depth][: len(Bs)])
    G = np.vstack(Gs)
    c, cond = _solve_matching(_matching_matrix(groups, Bs, ends), G)
    u, du, r = _evaluate(groups, A, z, c)
    ub = _evaluate(groups, A, ends, c)[0]
    r_bc = np.sqrt(sum(np.linalg.norm(B @ v - g) ** 2 for B, v, g in zip(Bs, ub, Gs, strict=True)))
    norm_bc = sum(np.linalg.norm(B) * np.linalg.norm(v) for B, v in zip(Bs, ub, strict=True))
    res_bc = float(r_bc / (norm_bc + np.linalg.norm(G) + _TINY))
    res_ode = float(np.linalg.norm(r) / (scale * np.linalg.norm(u) + _TINY))

    problems = []
    if not cond <= max_condition:
        problems.append(
            f"boundary matching system ill-conditioned (cond {cond:.3e} > {max_condition:.1e}): "
            "the boundary rows barely determine u (a singular M gets least-squares coefficients)"
        )
    if not basis_cond <= max_basis_condition:
        problems.append(f"modal basis ill-conditioned on the {used} path (cond {basis_cond:.3e})")
    if not (res_bc <= rtol and res_ode <= rtol and np.all(np.isfinite(u))):
        problems.append(
            f"residuals exceed rtol={rtol:.1e}: boundary {res_bc:.3e}, ODE {res_ode:.3e}"
        )
    for message in problems:
        warnings.warn(message, SlabWarning, stacklevel=2)
    if not multi:
        u, du = u[..., 0], du[..., 0]
    return SlabSolution(z, u, du, lam, used, res_bc, res_ode, cond, basis_cond)
