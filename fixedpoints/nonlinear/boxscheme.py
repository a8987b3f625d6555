"""The box-scheme discretisation of the ``x``-independent nonlinear slab and its two solvers.

The slab equation ``cos(theta_n) dP[n,m]/dz = F[n,m](P)`` (Socolar 2003,
Eq. 2.6 without ``x`` gradients) is discretised on nodes ``z_0 = 0 < ... <
z_J = d`` by the trapezoidal box scheme

    C (P_{j+1} - P_j) / h_j - (F(P_j) + F(P_{j+1})) / 2 = 0     (non-horizontal rows)
    F_h(P_j) = 0                                                (horizontal rows, every node)

with the ingoing densities fixed at the plates: the downward chains at
``z = 0``, the upward chains at ``z = d``. ``F`` is
:func:`fixedpoints.boltzmann.rhs` with the conservative closure, so
``sum f_m n_n F[n,m] = 0`` for every ``P``; summing the rows with weights
``f_m cos(theta_n)`` and ``f_m sin(theta_n)`` then gives
``sigma_zz(z_{j+1}) = sigma_zz(z_j)`` and the same for ``sigma_xz`` on any
mesh, to the residual of the solve.

Two globalisations of the same discrete equations:

* :func:`newton` -- damped Newton on the sparse Jacobian (from
  :func:`fixedpoints.boltzmann.jacobian`), densities projected onto ``P >= 0``;
* :func:`relax` -- pseudo-transient continuation: implicit (backward Euler)
  steps of ``dP/dt + C dP/dz = F(P)`` in the same box form, from rest, with a
  time step that grows as the residual falls (switched evolution relaxation).

The sparse LU factorisations are nearly all of the cost (82 % of the 8-fold
BC1 slab at ``d = 100`` before they were spared, ``docs/performance.rst``), so
both keep a factorisation while its steps still lower the residual enough
(:data:`REUSE_RATE`, :data:`REUSE_GROWTH`); the Jacobian is assembled on a
fixed pattern from per-node values, linear in ``P`` because ``F`` is quadratic.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property, lru_cache

import numpy as np
import scipy.sparse as sp

from fixedpoints.boltzmann import jacobian
from fixedpoints.star import Star

_TINY = np.finfo(float).tiny

__all__ = ["BoxProblem", "SolveInfo", "newton", "relax", "smallest_singular_value"]


@dataclass(frozen=True)
class SolveInfo:
    """What a solve did: ``converged``, iterations, final scaled residual, a message, and
    the sparse LU factorisations it took."""

    converged: bool
    iterations: int
    residual: float
    message: str
    factorisations: int = 0


@lru_cache(maxsize=32)
def _affine(star: Star, M: int, chains: tuple[int, ...]) -> tuple[np.ndarray, ...]:
    """``J(P) = J(0) + sum_k P_k G_k`` on a fixed sparsity pattern (``F`` is quadratic).

    Returns the pattern's rows and columns, ``J(0)`` on it and ``G``
    (pattern entries by chains), from :func:`fixedpoints.boltzmann.jacobian`.
    ``G[(r, c), k] = d^2 F_r / dP_c dP_k`` vanishes unless ``(r, k)`` is in the
    pattern too, so chains ``k`` that share no row of the pattern are
    perturbed together (a greedy colouring of the pattern's columns, Curtis,
    Powell & Reid 1974): ``J(sum_{k in group} e_k) - J(0)`` holds each entry's
    ``G`` for the one chain of the group in its row. ``J`` is linear in ``P``,
    so this is exact; about ten groups instead of one call a chain.
    """
    nd, idx = star.n_dirs, np.array(chains)
    closure = "conservative" if star.level_shift else "truncate"

    def local(P_flat: np.ndarray) -> np.ndarray:
        P = np.zeros(nd * M)
        P[idx] = P_flat
        return jacobian(star, P.reshape(nd, M), closure)[idx][:, idx].toarray()

    generic = local(np.random.default_rng(2).uniform(1.0, 2.0, idx.size)) != 0
    rows, cols = np.nonzero(generic)
    J0 = local(np.zeros(idx.size))[rows, cols]
    colour = np.full(idx.size, -1)
    for k in range(idx.size):
        taken = colour[generic[generic[:, k]].any(axis=0)]
        colour[k] = min(set(range(idx.size)) - set(taken.tolist()))
    G = np.zeros((rows.size, idx.size))
    for c in range(colour.max() + 1):
        group = colour == c
        response = local(group.astype(float))[rows, cols] - J0
        owner = np.full(idx.size, -1)  # the chain of the group in each row of the pattern
        hit_rows, hit_cols = np.nonzero(generic[:, group])
        owner[hit_rows] = np.flatnonzero(group)[hit_cols]
        mine = owner[rows] >= 0
        G[np.flatnonzero(mine), owner[rows[mine]]] = response[mine]
    return rows, cols, J0, G


#: Jacobian patterns kept for reuse (:attr:`BoxProblem._pattern`): the slab's mesh and
#: the mesh with twice its spacing.
PATTERNS_KEPT = 2

_PATTERNS: dict[tuple, tuple[np.ndarray, ...]] = {}


@dataclass(frozen=True)
class BoxProblem:
    """The discrete slab problem on one mesh, one window and one set of chains.

    Attributes
    ----------
    star : Star
        The model.
    z : ndarray
        Nodes ``0 = z_0 < ... < z_J = d``.
    n_levels : int
        Levels in the window (1 for the 6-fold model).
    chains : ndarray of int
        Flat indices ``n * n_levels + m`` of the chains solved for (a closed
        sub-network, or all chains); the others are identically zero.
    top, bottom : ndarray, shape (n_dirs, n_levels)
        Ingoing densities at ``z = 0`` (downward rows used) and ``z = d``
        (upward rows used).
    reflect : ndarray or None
        For a specular bottom, ``reflect[i]`` is the downward chain whose
        density the upward chain ``i`` takes at ``z = d`` (``bottom`` is then
        added to it); None for prescribed bottom densities.
    """

    star: Star
    z: np.ndarray
    n_levels: int
    chains: np.ndarray
    top: np.ndarray
    bottom: np.ndarray
    reflect: np.ndarray | None = None

    @property
    def K(self) -> int:
        """Unknowns per node."""
        return self.chains.size

    @property
    def size(self) -> int:
        """Number of unknowns ``K (J + 1)``."""
        return self.K * self.z.size

    @cached_property
    def _cos(self) -> np.ndarray:
        return np.repeat(self.star.cos, self.n_levels)[self.chains]

    @cached_property
    def _rows(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Local indices of horizontal, non-horizontal, downward and upward chains."""
        c = self._cos
        return (
            np.flatnonzero(c == 0),
            np.flatnonzero(c != 0),
            np.flatnonzero(c > 0),
            np.flatnonzero(c < 0),
        )

    def full(self, x: np.ndarray) -> np.ndarray:
        """Densities on every chain, shape ``(J + 1, n_dirs, n_levels)``, from the unknowns."""
        out = np.zeros((self.z.size, self.star.n_dirs * self.n_levels))
        out[:, self.chains] = x.reshape(self.z.size, self.K)
        return out.reshape(self.z.size, self.star.n_dirs, self.n_levels)

    def pack(self, P: np.ndarray) -> np.ndarray:
        """Unknowns from densities of shape ``(J + 1, n_dirs, n_levels)``."""
        return P.reshape(self.z.size, -1)[:, self.chains].ravel()

    @property
    def _affine(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        return _affine(self.star, self.n_levels, tuple(int(c) for c in self.chains))

    def _values(self, x: np.ndarray, half: float) -> tuple[np.ndarray, np.ndarray]:
        """Per-node values ``J(0) + half * X G^T`` on the pattern of :func:`_affine`, and ``X``.

        ``half = 1`` gives the Jacobian of ``F`` at each node, ``half = 1/2`` the
        matrix whose product with ``P`` is ``F(P)`` (``F`` is quadratic).
        """
        _, _, J0, G = self._affine
        X = x.reshape(self.z.size, self.K)
        return J0[None, :] + half * (X @ G.T), X

    @cached_property
    def _scatter(self) -> sp.csr_matrix:
        """``S[i, e] = 1`` for each pattern entry ``e`` in row ``i``: sums entries by row."""
        rows = self._affine[0]
        return sp.csr_matrix(
            (np.ones(rows.size), (rows, np.arange(rows.size))), shape=(self.K, rows.size)
        )

    def _F(self, x: np.ndarray) -> np.ndarray:
        """``F`` at every node: ``F(P) = (J(0) + J(P)) P / 2`` for the quadratic ``F``."""
        cols = self._affine[1]
        V, X = self._values(x, 0.5)
        return np.asarray((self._scatter @ (V * X[:, cols]).T).T)

    @cached_property
    def _plates(self) -> tuple[np.ndarray, np.ndarray]:
        """Values of the top (downward) and bottom (upward) rows of the chains solved for."""
        _, _, down, up = self._rows
        top = self.top.ravel()[self.chains][down]
        bottom = self.bottom.ravel()[self.chains][up]
        return top, bottom

    @cached_property
    def _reflect_local(self) -> np.ndarray | None:
        """For a specular bottom: local index of the downward partner of each upward row."""
        if self.reflect is None:
            return None
        _, _, _, up = self._rows
        M = self.n_levels
        local = {int(c): k for k, c in enumerate(self.chains)}
        partners = []
        for k in up:
            n, m = divmod(int(self.chains[k]), M)
            partner = int(self.reflect[n]) * M + m
            if partner not in local:
                raise ValueError("a specular bottom must map the chains solved for onto themselves")
            partners.append(local[partner])
        return np.array(partners, dtype=int)

    @cached_property
    def _linear(self) -> tuple[sp.csr_matrix, sp.csr_matrix, sp.csr_matrix, sp.csr_matrix]:
        """Constant matrices: difference ``D``, averaging ``A``, horizontal ``H``, plates ``B``."""
        J1, K = self.z.size, self.K
        hor, non, down, up = self._rows
        h = np.diff(self.z)
        eye = sp.identity(K, format="csr")
        Sn = eye[non]
        left = sp.hstack([sp.identity(J1 - 1), sp.csr_matrix((J1 - 1, 1))], format="csr")
        right = sp.hstack([sp.csr_matrix((J1 - 1, 1)), sp.identity(J1 - 1)], format="csr")
        Cn = sp.diags(self._cos[non])
        D = sp.kron(sp.diags(1 / h) @ (right - left), Cn @ Sn, format="csr")
        A = sp.kron(0.5 * (right + left), Sn, format="csr")
        H = sp.kron(sp.identity(J1), eye[hor], format="csr")
        e0 = sp.csr_matrix(([1.0], ([0], [0])), shape=(1, J1))
        eJ = sp.csr_matrix(([1.0], ([0], [J1 - 1])), shape=(1, J1))
        B_top = sp.kron(e0, eye[down])
        B_bot = sp.kron(eJ, eye[up])
        if self._reflect_local is not None:
            B_bot = B_bot - sp.kron(eJ, eye[self._reflect_local])
        B = sp.vstack([B_top, B_bot], format="csr")
        return D, A, H, B

    @cached_property
    def _order(self) -> np.ndarray:
        """Row permutation that makes the matrices banded: plate rows at their node,
        horizontal rows at theirs, box rows between their two nodes."""
        J1 = self.z.size
        hor, non, down, up = self._rows
        key = np.concatenate(
            [
                np.repeat(np.arange(J1 - 1) + 0.5, non.size),
                np.repeat(np.arange(J1, dtype=float), hor.size),
                np.full(down.size, -1.0),
                np.full(up.size, J1 + 0.0),
            ]
        )
        return np.argsort(key, kind="stable")

    def residual(self, x: np.ndarray) -> np.ndarray:
        """The discrete equations: box rows, horizontal rows, plate rows (in that order)."""
        D, A, H, B = self._linear
        F = self._F(x).ravel()
        top, bottom = self._plates
        r = np.concatenate([D @ x - A @ F, -(H @ F), B @ x - np.concatenate([top, bottom])])
        return r[self._order]

    @cached_property
    def _pattern(self) -> tuple[np.ndarray, ...]:
        """:meth:`_build_pattern`, shared by the problems with the same mesh, window,
        chains and specular map (it does not depend on the plate densities): the last
        :data:`PATTERNS_KEPT` are kept, since the slab's checks solve again on the meshes
        solved on before (0.18 s a build for the 8-fold slab at ``d = 100``, 0.46 s at 400)."""
        key = (
            self.star,
            self.z.tobytes(),
            self.n_levels,
            self.chains.tobytes(),
            None if self.reflect is None else np.asarray(self.reflect).tobytes(),
        )
        if key not in _PATTERNS:
            _PATTERNS[key] = self._build_pattern()
            while len(_PATTERNS) > PATTERNS_KEPT:
                del _PATTERNS[next(iter(_PATTERNS))]
        return _PATTERNS[key]

    def _build_pattern(self) -> tuple[np.ndarray, ...]:
        """The Jacobian's fixed sparsity pattern and how its entries follow from ``J_F``.

        The Jacobian of :meth:`residual` is ``L + Q J_F`` with the constant
        ``L = [D; 0; B]`` and ``Q = [-A; -H; 0]`` (rows in the order of
        :attr:`_order`), and ``J_F`` block diagonal with the per-node values of
        :meth:`_values` on the pattern of :func:`_affine`. Each entry of ``Q J_F``
        is a sum of terms ``Q[i, c] J_F[c, c']``. Returns the CSC ``indices`` and
        ``indptr`` of the pattern, ``L`` on it, and for each product term its slot
        in the pattern, its ``Q`` factor and the flat (node-major) index of its
        ``J_F`` value.
        """
        D, A, H, B = self._linear
        rows, cols = self._affine[:2]
        n, K, nodes = self.size, self.K, self.z.size
        none = sp.csr_matrix((H.shape[0], n))
        L = sp.vstack([D, none, B], format="csr")[self._order].tocoo()
        Q = sp.vstack([-A, -H, sp.csr_matrix((B.shape[0], n))], format="csr")
        Q = Q[self._order].tocsc()
        offset = (np.arange(nodes) * K)[:, None]
        c_from = (rows[None, :] + offset).ravel()  # J_F's row: the column of Q it meets
        c_to = (cols[None, :] + offset).ravel()  # J_F's column: the product's column
        counts = np.diff(Q.indptr)[c_from]
        source = np.repeat(np.arange(c_from.size), counts)
        first = np.cumsum(counts) - counts
        q = np.repeat(Q.indptr[c_from], counts) + np.arange(source.size) - np.repeat(first, counts)
        key_L = L.col.astype(np.int64) * n + L.row
        key_Q = c_to[source].astype(np.int64) * n + Q.indices[q]
        keys, slot = np.unique(np.concatenate([key_L, key_Q]), return_inverse=True)
        const = np.bincount(slot[: key_L.size], weights=L.data, minlength=keys.size)
        indices = (keys % n).astype(np.int32)
        indptr = np.searchsorted(keys // n, np.arange(n + 1)).astype(np.int32)
        return indices, indptr, const, slot[key_L.size :], Q.data[q], source

    def jacobian(self, x: np.ndarray) -> sp.csc_matrix:
        """Sparse Jacobian of :meth:`residual`, assembled on its fixed :attr:`_pattern`."""
        indices, indptr, const, slot, weight, source = self._pattern
        V, _ = self._values(x, 1.0)
        V[np.abs(V) < _TINY] = 0.0
        data = const + np.bincount(slot, weights=weight * V.ravel()[source], minlength=const.size)
        return sp.csc_matrix((data, indices, indptr), shape=(self.size, self.size))

    @cached_property
    def mass(self) -> sp.csc_matrix:
        """``M`` of the time-dependent box scheme ``M dx/dt = -residual(x)``."""
        D, A, H, B = self._linear
        M = sp.vstack([A, H, sp.csr_matrix((B.shape[0], self.size))], format="csr")
        return M[self._order].tocsc()

    @cached_property
    def scale(self) -> float:
        """Residual scale: the largest prescribed density (1 if none)."""
        top, bottom = self._plates
        s = max(np.max(top, initial=0.0), np.max(bottom, initial=0.0))
        return float(s) if s > 0 else 1.0


#: A step with a kept Newton factorisation (a chord step) is taken when it lowers
#: ``max |R|`` by this factor or more; otherwise ``J`` is factorised afresh.
REUSE_RATE = 0.25

#: The relaxation keeps a factorisation of ``M / dt + J`` until ``dt`` has grown by this
#: factor (then its steps lag the time step too far to keep its pace).
REUSE_GROWTH = 8.0

#: A relaxation step is accepted when it raises ``max |R|`` by less than this factor (a
#: transient need not lower the residual at every step); one with a kept factorisation
#: must also stay below the residual where that matrix was factorised.
RELAX_RISE = 1.5


def _norm(r: np.ndarray, scale: float) -> float:
    return float(np.max(np.abs(r)) / scale) if r.size else 0.0


def _lu(A: sp.csc_matrix):
    """Sparse LU with the COLAMD column order (SuperLU's default).

    The rows are ordered by node, so the matrix is banded; COLAMD still leaves
    less fill than the natural order (8-fold BC1 slab at ``d = 100`` on the mesh
    with twice the default spacing, 133 nodes, 124 unknowns a node: 2.8e6 against
    4.0e6 entries of ``L + U``, and 2.4 s against 4.2 s a factorisation, medians of
    three in one run at load 12 on the 2-core machine; ``benchmarks/nonlinear_slab.py
    --lu``).
    """
    import scipy.sparse.linalg as spla

    return spla.splu(A, permc_spec="COLAMD")


def _merit(r: np.ndarray) -> float:
    return float(np.dot(r, r))


def newton(
    problem: BoxProblem,
    x0: np.ndarray,
    *,
    tol: float = 1e-12,
    max_iter: int = 60,
    reuse: bool = True,
) -> tuple[np.ndarray, SolveInfo]:
    """Damped Newton iteration on :meth:`BoxProblem.residual` from ``x0``.

    Each Newton step solves ``J dx = -R`` by sparse LU; the step length halves
    until the residual falls (at most 30 halvings), and densities are projected
    on ``P >= 0``. With ``reuse`` (the default) the last factorisation is kept
    and its full step ``dx = -J(x_old)^-1 R(x)`` (a chord step) taken while it
    reduces ``max |R|`` by the factor :data:`REUSE_RATE` or more; a chord step
    that does not is discarded and ``J`` factorised afresh at ``x``. Both
    variants stop at the same test, ``max |R| <= tol * scale``, so from the same
    neighbourhood they reach the same root to the solve's residual. ``iterations``
    counts steps of either kind, ``factorisations`` the LUs.
    """
    x = np.maximum(np.asarray(x0, dtype=float), 0.0)
    r = problem.residual(x)
    res = _norm(r, problem.scale)
    lu, factorisations = None, 0
    for it in range(1, max_iter + 1):
        if res <= tol:
            return x, SolveInfo(True, it - 1, res, "converged", factorisations)
        if lu is not None:
            x_new = np.maximum(x + lu.solve(-r), 0.0)
            r_new = problem.residual(x_new)
            res_new = _norm(r_new, problem.scale)
            if np.isfinite(res_new) and res_new <= REUSE_RATE * res:
                x, r, res = x_new, r_new, res_new
                continue
        try:
            lu = _lu(problem.jacobian(x))
        except RuntimeError as err:  # exactly singular factor
            return x, SolveInfo(False, it, res, f"singular Newton matrix: {err}", factorisations)
        factorisations += 1
        dx = lu.solve(-r)
        t, merit = 1.0, _merit(r)
        for _ in range(30):
            x_new = np.maximum(x + t * dx, 0.0)
            r_new = problem.residual(x_new)
            res_new = _norm(r_new, problem.scale)
            if np.isfinite(res_new) and _merit(r_new) < (1 - 1e-4 * t) * merit:
                break
            t *= 0.5
        else:
            message = "no descent along the Newton direction"
            return x, SolveInfo(False, it, res, message, factorisations)
        x, r, res = x_new, r_new, res_new
        if not reuse:
            lu = None
    ok = res <= tol
    message = "converged" if ok else "iteration limit reached"
    return x, SolveInfo(ok, max_iter, res, message, factorisations)


def relax(
    problem: BoxProblem,
    x0: np.ndarray,
    *,
    tol: float = 1e-12,
    dt0: float = 10.0,
    max_steps: int = 400,
    reuse: bool = True,
) -> tuple[np.ndarray, SolveInfo]:
    """Pseudo-transient relaxation of ``dP/dt + C dP/dz = F(P)`` to its steady state.

    Linearised backward-Euler steps ``(M / dt + J) dx = -R(x)`` (one Newton
    correction per pseudo-time step), with ``dt`` multiplied by ``R_old / R_new`` (at most
    4 per step, halved after a failed step). Densities are kept ``>= 0``.
    Stops when ``max |R| <= tol * scale``.

    The first step ``dt0 = 10`` (units of ``lambda``: a chain crosses a few boundary
    layers in it) replaced 0.1, which spent its first 30 steps on residuals above
    0.1 (8-fold BC1 slab at ``d = 100``). Measured from rest with ``dt0 = 0.1, 1, 10``:
    the same solutions and statuses (6-fold mirror and absorbing plates, 8-fold BC1, BC2
    and BC1 over an absorbing bottom at ``d = 20``; Newton and relaxation agree to
    1e-12 or better), with 14, 10 and 6 factorisations for BC1 (16, 14, 6 for BC2).

    With ``reuse`` (the default) the factorisation of ``M / dt_f + J(x_f)`` is
    kept for the following steps, each of pseudo-time ``dt_f`` with the
    Jacobian lagged (a linearly implicit step with an approximate Jacobian: its
    steady state is still ``R = 0``), while each step raises ``max |R|`` by less
    than :data:`RELAX_RISE` (as a fresh step may) and stays below the residual
    where the matrix was factorised, and ``dt`` has grown by less than
    :data:`REUSE_GROWTH` since ``dt_f`` or the last step lowered ``max |R|`` by
    :data:`REUSE_RATE` or more (near the steady state, where ``M / dt`` no longer
    matters, this is a chord step); a kept step that fails this is discarded and
    the matrix factorised at the current state and ``dt``. The path from rest is
    the relaxation's, taken with the time step lagging, and the stopping test is
    the same. Kept steps that only had to lower the residual (before the rise was
    allowed) took 5 and 12 factorisations for the 8-fold BC1 slab at ``d = 100``
    and 400 on the mesh with twice the default spacing; now 4 and 5, ending
    3e-12 and 5e-12 (of the largest density) from those solutions.
    """
    M = problem.mass
    x = np.maximum(np.asarray(x0, dtype=float), 0.0)
    r = problem.residual(x)
    res = _norm(r, problem.scale)
    dt, dt_lu, res_lu, lu, factorisations = dt0, dt0, res, None, 0
    for step in range(1, max_steps + 1):
        if res <= tol:
            return x, SolveInfo(True, step - 1, res, "converged", factorisations)
        fresh = lu is None
        if fresh:
            try:
                lu = _lu((M / dt + problem.jacobian(x)).tocsc())
            except RuntimeError:
                dt *= 0.25
                continue
            dt_lu, res_lu, factorisations = dt, res, factorisations + 1
        y = np.maximum(x + lu.solve(-r), 0.0)
        r_new = problem.residual(y)
        res_new = _norm(r_new, problem.scale)
        if not fresh and not (np.isfinite(res_new) and res_new < min(RELAX_RISE * res, res_lu)):
            lu = None  # the lagged matrix no longer keeps the pace: refactorise here
            continue
        if not np.isfinite(res_new):
            dt *= 0.25
            lu = None
            continue
        contracting = res_new <= REUSE_RATE * res
        if res_new < RELAX_RISE * res or dt < dt0:
            dt *= min(4.0, max(0.5, res / max(res_new, 1e-300)))
            x, r, res = y, r_new, res_new
        else:
            dt *= 0.5
            lu = None
        if not reuse or (dt > REUSE_GROWTH * dt_lu and not contracting):
            lu = None
    ok = res <= tol
    message = "converged" if ok else "step limit reached"
    return x, SolveInfo(ok, max_steps, res, message, factorisations)


def smallest_singular_value(
    problem: BoxProblem, x: np.ndarray, iterations: int = 30, rtol: float = 1e-6
) -> float:
    """Estimate of ``sigma_min(J) / max|J|`` of the Newton matrix at ``x`` (inverse iteration).

    Iterates ``v <- (J^T J)^-1 v`` with the sparse LU of ``J``, at most
    ``iterations`` times and until the growth ``|(J^T J)^-1 v|`` changes by less
    than ``rtol`` relative (the estimate ``1 / sqrt(growth)`` then by about
    ``rtol / 2``); returns the estimate relative to the largest entry of ``J``
    (0 for an exactly singular factor).
    """
    Jm = problem.jacobian(x)
    try:
        lu = _lu(Jm)
    except RuntimeError:
        return 0.0
    v = np.random.default_rng(0).standard_normal(Jm.shape[0])
    v /= np.linalg.norm(v)
    growth = 0.0
    for _ in range(iterations):
        w = lu.solve(lu.solve(v, trans="T"))
        previous, growth = growth, np.linalg.norm(w)
        if not np.isfinite(growth) or growth == 0:
            return 0.0
        v = w / growth
        if abs(growth - previous) <= rtol * growth:
            break
    return float(1.0 / np.sqrt(growth) / abs(Jm).max())
