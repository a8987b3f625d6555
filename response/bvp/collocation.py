"""Multi-domain Chebyshev collocation for linear two-point problems on a slab.

An independent check on the modal solver (`response.bvp.slab`): it uses no
eigenvectors, no matrix exponentials and no modal scaling. It solves

.. math::

    \\frac{du}{dz} = M u, \\quad 0 \\le z \\le d, \\qquad
    u_i(0) = g^{top}_i \\ (i \\in \\text{top}), \\qquad
    u_i(d) = g^{bot}_i \\ (i \\in \\text{bottom}),

by representing each component of ``u`` on every subinterval
``[z_e, z_{e+1}]`` of ``[0, d]`` (width ``h_e``) by the polynomial of degree
``N`` through its values at the Chebyshev-Gauss-Lobatto points
``t_j = -cos(j pi / N)``, ``j = 0..N``, with ``z = z_e + (1 + t) h_e / 2``.
Neighbouring subintervals share their end node, so ``u`` is continuous by
construction. With the Chebyshev differentiation matrix ``D`` (Trefethen,
*Spectral Methods in MATLAB*, ch. 6) the residual of component ``i`` at node
``j`` of subinterval ``e``, scaled by ``h_e / 2``, is

.. math::

    r_{e,j,i} = (D U_e)_{j,i} - \\frac{h_e}{2} (M U_{e,j})_i .

Every (global node ``p``, component ``i``) carries exactly one equation:

- ``u_i = g`` where it is prescribed (``p`` at ``z = 0`` and ``i`` in
  ``top``, or ``p`` at ``z = d`` and ``i`` in ``bottom``);
- otherwise ``r = 0`` in the subinterval upstream of ``p`` for that
  component: the one above ``p`` (nodes ``j = 1..N``) for components fed from
  the top, the one below (``j = 0..N-1``) for the others, and the last
  subinterval at ``z = d``.

Each row thus involves the nodes of one subinterval only, which keeps the
fill of the sparse LU factors local to each subinterval (residuals averaged
across an interface couple two subintervals per row and made the
factorisation 50 to 90 times slower for a 104-component operator), and the
scheme is symmetric under ``z -> d - z`` with top and bottom exchanged.
That is one sparse square system of ``(n_domains N + 1) n`` equations,
solved by `scipy.sparse.linalg.spsolve`; barycentric interpolation gives
``u`` at the requested depths. The subintervals widen from both ends towards
the middle (at most doubling), so the boundary layers at ``z = 0`` and
``z = d`` are resolved while the interior, where only slowly varying modes
survive, is covered by a few wide subintervals. Solving again with
``COARSENING`` fewer points per subinterval gives an error estimate.

Cost (default mesh, both solves, 2-core test machine): the 6-fold operator
(n = 4) at d = 200 in about 0.1 s per k (30 subintervals); the 8-fold j = 1
operator on the window -8..4 (n = 104) at d = 50 in about 3.5 s (15).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from fixedpoints.reprs import ShortRepr

__all__ = ["CollocationSolution", "cheb", "solve_collocation"]

#: Points per subinterval removed for the coarse solve of the error estimate.
COARSENING = 4


@dataclass(frozen=True, eq=False, repr=False)
class CollocationSolution(ShortRepr):
    """Collocation solution of ``du/dz = M u`` at the requested depths.

    Attributes
    ----------
    z : ndarray, shape (nz,)
        Depths.
    u : ndarray, shape (nz, n) or (nz, n, n_rhs)
        Solution (complex when ``M`` or the boundary values are).
    breakpoints : ndarray, shape (n_domains + 1,)
        Subinterval ends ``0 = z_0 < ... < z_D = d``.
    n_points : int
        Chebyshev-Gauss-Lobatto points per subinterval (``N + 1``).
    error : float
        ``max |u_N - u_coarse| / max |u_N|`` over all nodes, ``u_coarse`` the
        solution on the same subintervals with ``n_points - COARSENING``
        points, interpolated to the nodes. Under geometric convergence this
        overestimates the error of ``u``.
    """

    z: np.ndarray
    u: np.ndarray
    breakpoints: np.ndarray
    n_points: int
    error: float

    @property
    def n_domains(self) -> int:
        """Number of subintervals."""
        return self.breakpoints.size - 1


def _varying(M: Callable[[np.ndarray], np.ndarray], depth: float) -> Callable:
    """``M(z)`` as a checked stack ``(len(z), n, n)`` of finite numbers (``z`` in ``[0, d]``)."""

    def checked(z: np.ndarray) -> np.ndarray:
        out = np.asarray(M(np.clip(z, 0.0, depth)))
        if not (out.ndim == 3 and out.shape[0] == len(z) and np.all(np.isfinite(out))):
            raise ValueError(f"M(z) must return a finite stack (len(z), n, n), got {out.shape}")
        return out

    return checked


def _positive(value: object, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise ValueError(f"{name} must be a real number, got {value!r}")
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be finite and > 0, got {value}")
    return float(value)


def _count(value: object, name: str, least: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < least:
        raise ValueError(f"{name} must be an integer >= {least}, got {value!r}")
    return int(value)


def cheb(N: int) -> tuple[np.ndarray, np.ndarray]:
    """Chebyshev-Gauss-Lobatto points and differentiation matrix (Trefethen's ``cheb``).

    ``x_j = cos(j pi / N)``, ``j = 0..N`` (decreasing from 1 to -1), and

    .. math::

        D_{ij} = \\frac{c_i}{c_j} \\frac{(-1)^{i+j}}{x_i - x_j} \\ (i \\ne j), \\qquad
        D_{ii} = -\\sum_{j \\ne i} D_{ij},

    with ``c_0 = c_N = 2``, ``c_j = 1`` otherwise. The diagonal is taken from
    the row sums (derivative of a constant is zero), which is more accurate
    in floating point than the closed form.

    Parameters
    ----------
    N : int
        Polynomial degree, ``N >= 1``.

    Returns
    -------
    x : ndarray, shape (N + 1,)
    D : ndarray, shape (N + 1, N + 1)
        ``(D p(x))_i = p'(x_i)`` for every polynomial ``p`` of degree ``<= N``.
    """
    N = _count(N, "N", 1)
    j = np.arange(N + 1)
    x = np.cos(np.pi * j / N)
    c = np.where((j == 0) | (j == N), 2.0, 1.0) * (-1.0) ** j
    dx = x[:, None] - x[None, :] + np.eye(N + 1)
    D = np.outer(c, 1.0 / c) / dx
    D -= np.diag(D.sum(axis=1))
    return x, D


def _widths(depth: float, n_domains: int, first: float) -> np.ndarray:
    """Symmetric geometric widths: ``first, first q, first q^2, ...`` from each end.

    ``q >= 1`` is fixed by the widths adding up to ``depth``; ``q = 1`` (equal
    widths ``depth / n_domains``) when ``n_domains * first >= depth``.
    """
    half = np.arange(n_domains // 2)
    exponents = np.concatenate(
        [half, [n_domains // 2] if n_domains % 2 else [], half[::-1]]
    ).astype(float)
    if n_domains <= 2 or n_domains * first >= depth:
        return np.full(n_domains, depth / n_domains)

    from scipy.optimize import brentq  # scipy.optimize: slow to import

    def excess(log_q: float) -> float:
        return first * np.exp(log_q * exponents).sum() - depth

    log_q = brentq(excess, 0.0, np.log(depth / first) + 1.0, xtol=1e-14)
    return first * np.exp(log_q * exponents)


def _mesh(depth: float, n_domains: int | None, first: float, widest: float) -> np.ndarray:
    """Breakpoints of the subintervals.

    With ``n_domains`` given, the geometric mesh of :func:`_widths`. Otherwise
    widths ``first, 2 first, 4 first, ...`` from both ends while they stay
    below ``widest``, and equal widths of at most ``widest`` in between.
    """
    if n_domains is not None:
        w = _widths(depth, n_domains, first)
    else:
        graded = first * 2.0 ** np.arange(max(0, math.ceil(math.log2(widest / first))))
        graded = graded[2 * np.cumsum(graded) <= depth]
        rest = depth - 2 * graded.sum()
        n_inner = math.ceil(rest / widest * (1 - 1e-12)) if rest > 1e-12 * depth else 0
        w = np.concatenate([graded, np.full(n_inner, rest / max(n_inner, 1)), graded[::-1]])
    z = np.concatenate([[0.0], np.cumsum(w)])
    z[-1] = depth
    return z


def _indices(value: object, n: int, name: str) -> np.ndarray:
    idx = np.asarray(value)
    if idx.ndim != 1 or (idx.size and not np.issubdtype(idx.dtype, np.integer)):
        raise ValueError(f"{name} must be a 1-D array of integer indices, got {value!r}")
    idx = idx.astype(int)
    if idx.size and (idx.min() < 0 or idx.max() >= n):
        raise ValueError(f"{name} has indices outside 0..{n - 1}: {idx}")
    if np.unique(idx).size != idx.size:
        raise ValueError(f"{name} has repeated indices: {idx}")
    return idx


def _values(value: object, rows: int, name: str, like: tuple[int, ...] | None) -> np.ndarray:
    g = np.asarray(value)
    if not (np.issubdtype(g.dtype, np.number) and g.ndim in (1, 2) and g.shape[0] == rows):
        raise ValueError(f"{name} must have shape ({rows},) or ({rows}, n_rhs), got {g.shape}")
    if like is not None and g.shape[1:] != like:
        raise ValueError(f"{name} must have trailing shape {like} like g_top, got {g.shape[1:]}")
    if not np.all(np.isfinite(g)):
        raise ValueError(f"{name} must be finite")
    return g


def _coefficients(M: sp.csr_matrix | Callable, nodes: np.ndarray, scale: float) -> sp.spmatrix:
    """``scale`` times the block-diagonal ``diag(M(z_j))`` over one subinterval's ``nodes``."""
    if not callable(M):
        return sp.kron(sp.identity(nodes.size) * scale, M)
    return sp.block_diag([scale * Mj for Mj in M(nodes)])


def _assemble(
    M: sp.csr_matrix | Callable,
    breakpoints: np.ndarray,
    N: int,
    top: np.ndarray,
    bottom: np.ndarray,
    n: int,
) -> sp.csc_matrix:
    """The collocation matrix, unknowns and equations ordered node-major (``p * n + i``).

    Row ``(p, i)`` is the residual of component ``i`` at global node ``p``
    taken in the subinterval upstream of ``p`` for that component (the one
    above it for components in ``top``, below it otherwise), or the boundary
    value where ``(p, i)`` is prescribed. ``M`` is a constant sparse matrix
    or ``M(z)``, the stack ``(len(z), n, n)`` at the depths ``z``.
    """
    _, D = cheb(N)
    D = -D  # nodes t_j = -x_j increase from -1 to 1
    h = np.diff(breakpoints)
    n_domains = h.size
    from_top = np.zeros(n, dtype=bool)
    from_top[top] = True
    base = sp.kron(D, sp.identity(n)).tocoo()
    t = np.sort(-cheb(N)[0])
    rows, cols, vals = [], [], []
    for e in range(n_domains):
        nodes = breakpoints[e] + (1 + t) * h[e] / 2
        block = (base - _coefficients(M, nodes, h[e] / 2)).tocoo()
        j, i = np.divmod(block.row, n)
        keep = np.where(from_top[i], j > 0, j < N)
        if e == n_domains - 1:
            keep |= j == N
        rows.append(block.row[keep] + e * N * n)
        cols.append(block.col[keep] + e * N * n)
        vals.append(block.data[keep])
    rows, cols, vals = (np.concatenate(a) for a in (rows, cols, vals))
    size = (n_domains * N + 1) * n
    prescribed = np.concatenate([top, (n_domains * N) * n + bottom])
    keep = ~np.isin(rows, prescribed)
    rows = np.concatenate([rows[keep], prescribed])
    cols = np.concatenate([cols[keep], prescribed])
    vals = np.concatenate([vals[keep], np.ones(prescribed.size)])
    return sp.csc_matrix((vals, (rows, cols)), shape=(size, size))


def _barycentric(breakpoints: np.ndarray, N: int, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Interpolation from the nodes: ``u(z_k) = sum_j C[k, j] U[node[k, j]]``.

    Barycentric formula of the second kind on each subinterval, with weights
    ``w_j = (-1)^j`` halved at both ends (Chebyshev-Gauss-Lobatto points).
    """
    x, _ = cheb(N)
    t_nodes = -x
    w = (-1.0) ** np.arange(N + 1)
    w[[0, -1]] *= 0.5
    e = np.clip(np.searchsorted(breakpoints, z, side="right") - 1, 0, breakpoints.size - 2)
    a, b = breakpoints[e], breakpoints[e + 1]
    t = np.clip(2.0 * (z - a) / (b - a) - 1.0, -1.0, 1.0)
    diff = t[:, None] - t_nodes[None, :]
    exact = diff == 0
    with np.errstate(divide="ignore"):
        C = np.where(exact, 0.0, w / np.where(exact, 1.0, diff))
    C /= C.sum(axis=1, keepdims=True)
    hit = exact.any(axis=1)
    C[hit] = exact[hit]
    node = e[:, None] * N + np.arange(N + 1)
    return C, node


def _nodes(breakpoints: np.ndarray, N: int) -> np.ndarray:
    """Depths of all collocation nodes, shape (n_domains N + 1,)."""
    x, _ = cheb(N)
    a, h = breakpoints[:-1, None], np.diff(breakpoints)[:, None]
    z = (a + (1.0 - x[None, :]) * h / 2)[:, :-1].ravel()
    return np.append(z, breakpoints[-1])


def _solve(
    M: sp.csr_matrix | Callable,
    breakpoints: np.ndarray,
    N: int,
    top: np.ndarray,
    bottom: np.ndarray,
    g_top: np.ndarray,
    g_bottom: np.ndarray,
) -> np.ndarray:
    """Node values, shape (n_domains N + 1, n) + g_top.shape[1:]."""
    n = top.size + bottom.size
    A = _assemble(M, breakpoints, N, top, bottom, n)
    n_nodes = (breakpoints.size - 1) * N + 1
    dtype = np.result_type(A.dtype, g_top.dtype, g_bottom.dtype, float)
    rhs = np.zeros((n_nodes * n,) + g_top.shape[1:], dtype=dtype)
    rhs[top] = g_top
    rhs[(n_nodes - 1) * n + bottom] = g_bottom
    from scipy.sparse.linalg import spsolve

    U = np.asarray(spsolve(A, rhs))
    if not np.all(np.isfinite(U)):
        raise np.linalg.LinAlgError(f"the collocation matrix with N = {N} is singular")
    return U.reshape((n_nodes, n) + g_top.shape[1:])


def solve_collocation(
    M: np.ndarray | Callable[[np.ndarray], np.ndarray],
    depth: float,
    z: np.ndarray,
    *,
    top: np.ndarray,
    g_top: np.ndarray,
    bottom: np.ndarray,
    g_bottom: np.ndarray | None = None,
    n_points: int = 24,
    n_domains: int | None = None,
    boundary_width: float | None = None,
    max_width: float | None = None,
    breakpoints: np.ndarray | None = None,
) -> CollocationSolution:
    """Solve ``du/dz = M u``, ``u[top](0) = g_top``, ``u[bottom](d) = g_bottom``.

    Parameters
    ----------
    M : array_like, shape (n, n), or callable
        Real or complex, finite; or ``z``-dependent coefficients, ``M(z)``
        returning the stack ``(len(z), n, n)`` at an array of depths (evaluated
        at every collocation node; ``du/dz = M(z) u``).
    depth : float
        Slab thickness ``d > 0`` (finite).
    z : array_like, shape (nz,)
        Depths in ``[0, d]`` at which ``u`` is returned.
    top, bottom : array_like of int
        Components prescribed at ``z = 0`` and at ``z = d`` (rows of the
        identity), each without repeats, ``len(top) + len(bottom) = n``.
    g_top, g_bottom : array_like, shape (rows,) or (rows, n_rhs)
        Prescribed values; ``g_bottom`` defaults to zero. Several columns
        share one factorisation.
    n_points : int
        Chebyshev-Gauss-Lobatto points per subinterval, ``N + 1 >= 8``.
    n_domains : int, optional
        Number of subintervals; their widths then grow geometrically, with
        one ratio, from ``boundary_width`` at both ends towards the middle.
        Default: widths doubling from ``boundary_width`` up to
        ``max_width``, and equal widths of at most ``max_width`` in between.
    boundary_width : float, optional
        Width of the first and the last subinterval. Default
        ``min(1, N / (2 ||M||_2))``: a boundary layer decays at most like
        ``exp(-||M||_2 s)`` at a distance ``s`` from its boundary, and the
        doubling widths keep it resolved for as long as it exceeds rounding.
    max_width : float, optional
        Widest subinterval of the default mesh; default ``8 boundary_width``.
        It must resolve what survives in the interior of the slab (the
        slowly varying modes); :attr:`CollocationSolution.error` tells when
        it does not.
    breakpoints : array_like, optional
        The subintervals' ends ``0 = z_0 < ... < z_D = depth`` as given (then
        ``n_domains``, ``boundary_width`` and ``max_width`` are not used):
        for coefficients smooth on each of them but not across (a state
        interpolated piecewise between mesh nodes).

    Returns
    -------
    CollocationSolution

    Raises
    ------
    ValueError
        On malformed input, naming the parameter.
    numpy.linalg.LinAlgError
        If the collocation matrix is singular.
    """
    depth = _positive(depth, "depth")
    varying = callable(M)
    if varying:
        M = _varying(M, depth)
        sample = M(np.linspace(0.0, depth, 5))
    else:
        sample = np.asarray(M)[None]
    if not (sample.ndim == 3 and sample.shape[1] == sample.shape[2] and sample.shape[1] > 0):
        raise ValueError(f"M must be a non-empty square matrix, got shape {sample.shape[1:]}")
    if not (np.issubdtype(sample.dtype, np.number) and np.all(np.isfinite(sample))):
        raise ValueError("M must be finite and numeric")
    n = sample.shape[1]
    try:
        z = np.asarray(z, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"z must be an array of depths: {exc}") from None
    if z.ndim != 1 or not np.all((z >= 0) & (z <= depth)):
        raise ValueError(f"z must be a 1-D array of depths in [0, {depth}]")
    top = _indices(top, n, "top")
    bottom = _indices(bottom, n, "bottom")
    if top.size + bottom.size != n:
        raise ValueError(
            f"top and bottom must prescribe n = {n} values together, got {top.size} + {bottom.size}"
        )
    g_top = _values(g_top, top.size, "g_top", None)
    if g_bottom is None:
        g_bottom = np.zeros((bottom.size,) + g_top.shape[1:])
    g_bottom = _values(g_bottom, bottom.size, "g_bottom", g_top.shape[1:])
    N = _count(n_points, "n_points", 8) - 1
    if n_domains is not None:
        n_domains = _count(n_domains, "n_domains", 1)
    if breakpoints is not None:
        breakpoints = np.asarray(breakpoints, dtype=float)
        if not (
            breakpoints.ndim == 1
            and breakpoints.size >= 2
            and breakpoints[0] == 0
            and breakpoints[-1] == depth
            and np.all(np.diff(breakpoints) > 0)
        ):
            raise ValueError(f"breakpoints must increase strictly from 0 to depth = {depth}")
    else:
        if boundary_width is None:
            rate = max(np.linalg.norm(Mj, 2) for Mj in sample)
            boundary_width = min(1.0, N / (2 * rate)) if rate > 0 else 1.0
        boundary_width = min(_positive(boundary_width, "boundary_width"), depth)
        max_width = _positive(8 * boundary_width if max_width is None else max_width, "max_width")
        breakpoints = _mesh(depth, n_domains, boundary_width, max_width)
    Ms = M if varying else sp.csr_matrix(sample[0])
    U = _solve(Ms, breakpoints, N, top, bottom, g_top, g_bottom)
    U_coarse = _solve(Ms, breakpoints, N - COARSENING, top, bottom, g_top, g_bottom)

    C, node = _barycentric(breakpoints, N - COARSENING, _nodes(breakpoints, N))
    scale = np.abs(U).max()
    diff = np.abs(U - np.einsum("kj,kj...->k...", C, U_coarse[node])).max()
    error = float(diff / scale) if scale > 0 else 0.0

    C, node = _barycentric(breakpoints, N, z)
    u = np.einsum("kj,kj...->k...", C, U[node])
    return CollocationSolution(z=z, u=u, breakpoints=breakpoints, n_points=N + 1, error=error)
