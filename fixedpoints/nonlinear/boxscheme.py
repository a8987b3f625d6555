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
    """What a solve did: ``converged``, iterations, final scaled residual, and a message."""

    converged: bool
    iterations: int
    residual: float
    message: str


@lru_cache(maxsize=32)
def _affine(star: Star, M: int, chains: tuple[int, ...]) -> tuple[np.ndarray, ...]:
    """``J(P) = J(0) + sum_k P_k G_k`` on a fixed sparsity pattern (``F`` is quadratic).

    Returns the pattern's rows and columns, ``J(0)`` on it and ``G``
    (pattern entries by chains), from :func:`fixedpoints.boltzmann.jacobian`.
    """
    nd, idx = star.n_dirs, np.array(chains)
    closure = "conservative" if star.level_shift else "truncate"

    def local(P_flat: np.ndarray) -> np.ndarray:
        P = np.zeros(nd * M)
        P[idx] = P_flat
        return jacobian(star, P.reshape(nd, M), closure)[idx][:, idx].toarray()

    generic = local(np.random.default_rng(2).uniform(1.0, 2.0, idx.size))
    rows, cols = np.nonzero(generic)
    J0 = local(np.zeros(idx.size))[rows, cols]
    G = np.empty((rows.size, idx.size))
    for k in range(idx.size):
        e = np.zeros(idx.size)
        e[k] = 1.0
        G[:, k] = local(e)[rows, cols] - J0
    return rows, cols, J0, G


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

    def _J(self, x: np.ndarray) -> sp.csr_matrix:
        """Block-diagonal Jacobian of ``F`` at every node."""
        rows, cols, J0, G = self._affine
        X = x.reshape(self.z.size, self.K)
        V = J0[None, :] + X @ G.T
        V[np.abs(V) < _TINY] = 0.0
        offset = (np.arange(self.z.size) * self.K)[:, None]
        return sp.csr_matrix(
            (V.ravel(), ((rows[None, :] + offset).ravel(), (cols[None, :] + offset).ravel())),
            shape=(self.size, self.size),
        )

    def _F(self, x: np.ndarray) -> np.ndarray:
        """``F`` at every node: ``F(P) = (J(0) + J(P)) P / 2`` for the quadratic ``F``."""
        rows, cols, J0, G = self._affine
        X = x.reshape(self.z.size, self.K)
        V = J0[None, :] + 0.5 * (X @ G.T)
        F = np.zeros_like(X)
        np.add.at(F, (slice(None), rows), V * X[:, cols])
        return F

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

    def jacobian(self, x: np.ndarray) -> sp.csc_matrix:
        """Sparse Jacobian of :meth:`residual`."""
        D, A, H, B = self._linear
        JF = self._J(x)
        return sp.vstack([D - A @ JF, -(H @ JF), B], format="csr")[self._order].tocsc()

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


def _norm(r: np.ndarray, scale: float) -> float:
    return float(np.max(np.abs(r)) / scale) if r.size else 0.0


def _lu(A: sp.csc_matrix):
    """Sparse LU of a banded matrix (the rows are ordered by node): natural column order."""
    import scipy.sparse.linalg as spla

    return spla.splu(A, permc_spec="NATURAL")


def _merit(r: np.ndarray) -> float:
    return float(np.dot(r, r))


def newton(
    problem: BoxProblem, x0: np.ndarray, *, tol: float = 1e-12, max_iter: int = 60
) -> tuple[np.ndarray, SolveInfo]:
    """Damped Newton iteration on :meth:`BoxProblem.residual` from ``x0``.

    Each step solves ``J dx = -R`` by sparse LU; the step length halves until
    the residual falls (at most 30 halvings), and densities are projected on
    ``P >= 0``. Stops when ``max |R| <= tol * scale``.
    """
    x = np.maximum(np.asarray(x0, dtype=float), 0.0)
    r = problem.residual(x)
    res = _norm(r, problem.scale)
    for it in range(1, max_iter + 1):
        if res <= tol:
            return x, SolveInfo(True, it - 1, res, "converged")
        try:
            dx = _lu(problem.jacobian(x)).solve(-r)
        except RuntimeError as err:  # exactly singular factor
            return x, SolveInfo(False, it, res, f"singular Newton matrix: {err}")
        t, merit = 1.0, _merit(r)
        for _ in range(30):
            x_new = np.maximum(x + t * dx, 0.0)
            r_new = problem.residual(x_new)
            res_new = _norm(r_new, problem.scale)
            if np.isfinite(res_new) and _merit(r_new) < (1 - 1e-4 * t) * merit:
                break
            t *= 0.5
        else:
            return x, SolveInfo(False, it, res, "no descent along the Newton direction")
        x, r, res = x_new, r_new, res_new
    ok = res <= tol
    return x, SolveInfo(ok, max_iter, res, "converged" if ok else "iteration limit reached")


def relax(
    problem: BoxProblem,
    x0: np.ndarray,
    *,
    tol: float = 1e-12,
    dt0: float = 0.1,
    max_steps: int = 400,
) -> tuple[np.ndarray, SolveInfo]:
    """Pseudo-transient relaxation of ``dP/dt + C dP/dz = F(P)`` to its steady state.

    Linearised backward-Euler steps ``(M / dt + J) dx = -R(x)`` (one Newton
    correction per pseudo-time step), with ``dt`` multiplied by ``R_old / R_new`` (at most
    4 per step, halved after a failed step). Densities are kept ``>= 0``.
    Stops when ``max |R| <= tol * scale``.
    """
    M = problem.mass
    x = np.maximum(np.asarray(x0, dtype=float), 0.0)
    r = problem.residual(x)
    res = _norm(r, problem.scale)
    dt = dt0
    for step in range(1, max_steps + 1):
        if res <= tol:
            return x, SolveInfo(True, step - 1, res, "converged")
        try:
            dy = _lu((M / dt + problem.jacobian(x)).tocsc()).solve(-r)
        except RuntimeError:
            dt *= 0.25
            continue
        y = np.maximum(x + dy, 0.0)
        r_new = problem.residual(y)
        res_new = _norm(r_new, problem.scale)
        if not np.isfinite(res_new):
            dt *= 0.25
            continue
        if res_new < 1.5 * res or dt < dt0:
            dt *= min(4.0, max(0.5, res / max(res_new, 1e-300)))
            x, r, res = y, r_new, res_new
        else:
            dt *= 0.5
    ok = res <= tol
    return x, SolveInfo(ok, max_steps, res, "converged" if ok else "step limit reached")


def smallest_singular_value(problem: BoxProblem, x: np.ndarray, iterations: int = 30) -> float:
    """Estimate of ``sigma_min(J) / max|J|`` of the Newton matrix at ``x`` (inverse iteration).

    Iterates ``v <- (J^T J)^-1 v`` with the sparse LU of ``J``; returns the
    estimate relative to the largest entry of ``J`` (0 for an exactly
    singular factor).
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
        growth = np.linalg.norm(w)
        if not np.isfinite(growth) or growth == 0:
            return 0.0
        v = w / growth
    return float(1.0 / np.sqrt(growth) / abs(Jm).max())
