"""The linearised nonlinear slab on the box scheme's mesh: one sparse complex system per ``k``.

A state ``P(z)`` of the ``x``-independent slab (:func:`fixedpoints.nonlinear_slab`)
perturbed by ``u(z) e^{i k x}`` obeys (docs/physics.rst, "Linear response", with
``z``-dependent coefficients)::

    C du/dz + i k S u = J(P(z)) u,     C = diag(cos th),  S = diag(sin th),

``J`` the Jacobian of ``F`` under the window closure the slab was solved with.
The box scheme of :mod:`fixedpoints.nonlinear.boxscheme`, linearised, is::

    C (u_{j+1} - u_j) / h_j - (G_j u_j + G_{j+1} u_{j+1}) / 2 = 0   (non-horizontal rows)
    G_j u_j = 0                                                      (horizontal rows)
    G_j = J(P_j) - i k S,

with the plates' own conditions for the perturbation: the load ``g phi_hat(k)``
on the downward chains at ``z = 0``; at ``z = d`` zero on the upward chains
(absorbing or prescribed bottom), the mirror image of the load (a ``"mirror"``
bottom, tied to the top plate), or the specular reflection of the perturbation
itself (``"reflecting"``). Its matrix is the Newton matrix of the nonlinear
scheme plus ``i k`` times the scheme's mass matrix times ``S``::

    A(k) = R'(P) + i k M S      (BoxProblem.jacobian, BoxProblem.mass),

so at ``k = 0`` the solution is the exact derivative of the discrete nonlinear
solution with respect to the plate data, and the stresses
``sigma_hat_zz(0, z)``, ``sigma_hat_xz(0, z)`` are the same at every node (the
conservative closure, as for the nonlinear slab). Each ``k`` is one LU: the
unknowns are node-major and every row touches one node or two neighbouring
ones, so Gaussian elimination with partial pivoting goes node by node in dense
``K``-column blocks (:func:`staircase_solve`, LAPACK ``getrf``/``trsm`` and a
matrix product per node: the banded LU's arithmetic without a sparse LU's
symbolic work), or through SuperLU (COLAMD order) for few unknowns per node
(measured in ``benchmarks/realslab.py``). A mirror-symmetric state (``P`` the
same under ``x -> -x`` to ``MIRROR_RTOL``) whose sub-networks are each other's
mirror images (the 8-fold ones) needs one factorisation for both: the image's
matrix is ``conj(A(k))`` in the first one's order, so its solution is the
conjugate of a second right-hand side's.

The mesh is the slab's own (``refine = 1``) or each of its intervals cut into
``refine`` equal ones, the densities interpolated linearly between the slab's
nodes; the scheme is second order in the spacing, with an error expansion
in even powers of it (the trapezoidal rule), so :func:`box_spectrum` on the
mesh and on every other node of it extrapolates to fourth order
(:func:`response.kernels.realslab.richardson`); node values reach the
requested depths by cubic interpolation (fourth order too).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.linalg import blas, lapack

from fixedpoints.linear import MIRROR_RTOL
from fixedpoints.nonlinear.boxscheme import BoxProblem
from fixedpoints.star import Star
from fixedpoints.validate import choice

from .loads import FOOTPRINT_CUT

__all__ = [
    "SOLVERS",
    "LinearBox",
    "Staircase",
    "StaircaseLU",
    "box_spectrum",
    "linear_boxes",
    "refined_mesh",
    "staircase_factor",
    "staircase_solve",
]

#: The solvers of one wavenumber's system (:meth:`LinearBox.solve`); ``"auto"`` takes
#: the staircase from ``STAIRCASE_MIN_K`` unknowns per node on.
SOLVERS = ("auto", "staircase", "superlu")

#: Unknowns per node from which ``"auto"`` eliminates node by node in dense blocks.
#: Measured per wavenumber (one thread, a loaded 2-core machine): K = 6 (6-fold, 445
#: nodes) staircase 54 ms, SuperLU 12 ms; K = 36 (8-fold, 105 nodes) 43 against 71 ms;
#: K = 68: 111 against 206 ms; K = 124 (8-fold BC1, d = 100, 261 nodes) 0.9 to 1.1 s
#: against 1.2 to 1.6 s (COLAMD) and 2.4 s (natural order). Below ~20 the per-node
#: Python work of the staircase outweighs its dense arithmetic.
STAIRCASE_MIN_K = 24


@dataclass(frozen=True, eq=False)
class LinearBox:
    """The linearised box scheme of one closed sub-network on one mesh.

    Attributes
    ----------
    z : ndarray
        Mesh nodes ``0 = z_0 < ... < z_J = d``.
    chains : ndarray of int
        Flat chain indices ``n * n_levels + m`` solved for.
    jacobian, gradient : scipy.sparse.csc_matrix
        ``R'(P)`` and ``M S``: ``A(k) = jacobian + i k gradient``.
    rhs : ndarray, shape (size, r)
        Right-hand sides for a unit footprint (the plate rows), ``b(k) = phi_hat(k) rhs``.
    weights : ndarray, shape (3, K)
        Stress weights ``f_m n_a n_b`` (zz, xz, xx) of the chains.
    plates : tuple of (ndarray, ndarray, ndarray)
        The plate rows as ``u[idx] - u[partner] = value`` (values shape
        ``(rows, r)``) for a unit footprint (``partner = -1``: no partner; a
        specular bottom's upward chain takes its downward partner's value):
        the direct check of the plate conditions.
    mirrored : tuple of bool
        Per column of ``rhs``: False, the sub-network's own load; True, the
        load of its mirror image (``x -> -x``), whose solution is
        ``conj(A(k)^-1 rhs)`` in this sub-network's order (the state is
        mirror-symmetric, so ``A_image(k) = conj(A(k))`` there) and whose
        shear weights change sign.
    """

    z: np.ndarray
    chains: np.ndarray
    jacobian: sp.csc_matrix
    gradient: sp.csc_matrix
    rhs: np.ndarray
    weights: np.ndarray
    plates: tuple[np.ndarray, np.ndarray, np.ndarray]
    mirrored: tuple[bool, ...] = (False,)

    def matrix(self, k: float) -> sp.csc_matrix:
        """``A(k) = R'(P) + i k M S`` (real at ``k = 0``)."""
        if k == 0:
            return self.jacobian
        return (self.jacobian + (1j * k) * self.gradient).tocsc()

    @cached_property
    def staircase(self) -> Staircase:
        """The node-by-node block structure of ``A(k)`` (:func:`staircase_solve`)."""
        return Staircase.of(self.jacobian, self.gradient, self.chains.size)

    def solve(self, k: float, b: np.ndarray, solver: str = "auto") -> np.ndarray:
        """``A(k)^-1 b``: :func:`staircase_solve` or SuperLU (COLAMD order); see :data:`SOLVERS`."""
        if solver == "auto":
            solver = "staircase" if self.chains.size >= STAIRCASE_MIN_K else "superlu"
        if solver == "staircase":
            return staircase_solve(self.staircase, k, b)
        A = self.matrix(k)
        return spla.splu(A, permc_spec="COLAMD").solve(b if k == 0 else b.astype(complex))


@dataclass(frozen=True, eq=False)
class Staircase:
    """The block structure of ``A(k)`` that :func:`staircase_solve` eliminates.

    The unknowns are node-major (``K`` per node) and the box scheme's rows are
    ordered by node, each touching one node or two neighbouring ones; so the
    rows whose first nonzero column lies in node ``j``'s block (rows
    ``starts[j]:starts[j + 1]``) touch nodes ``j`` and ``j + 1`` only. ``jac``
    and ``grad`` are ``R'(P)`` and ``M S`` on their common pattern
    (``indptr``, ``indices``), so ``A(k)`` has the entries ``jac + i k grad``.
    """

    K: int
    starts: np.ndarray
    indptr: np.ndarray
    indices: np.ndarray
    jac: np.ndarray
    grad: np.ndarray

    @classmethod
    def of(cls, jacobian: sp.spmatrix, gradient: sp.spmatrix, K: int) -> Staircase:
        """The structure of ``jacobian + i k gradient`` with ``K`` unknowns per node.

        Raises
        ------
        ValueError
            If a row touches nodes more than one apart, the rows are not ordered
            by node, or the rows touching the first ``j + 1`` nodes outnumber
            their unknowns (the elimination would find no pivot).
        """
        pattern = (abs(jacobian) + abs(gradient)).tocsr()
        pattern.sort_indices()
        n = pattern.shape[0]
        indptr, indices = pattern.indptr, pattern.indices
        lengths = np.diff(indptr)
        if n % K or np.any(lengths == 0):
            raise ValueError("the box matrix has an empty row or a size not a multiple of K")
        first = indices[indptr[:-1]] // K
        last = indices[indptr[1:] - 1] // K
        if np.any(last - first > 1) or np.any(np.diff(first) < 0):
            raise ValueError("the box matrix's rows are not ordered by node, one or two nodes each")
        starts = np.searchsorted(first, np.arange(n // K + 1))
        if np.any(starts[1:-1] < K * np.arange(1, n // K)):
            raise ValueError("the box matrix has fewer rows than unknowns up to some node")
        rows = np.repeat(np.arange(n), lengths)
        keys = rows.astype(np.int64) * n + indices  # sorted: rows in order, columns sorted
        values = []
        for m in (jacobian, gradient):  # each matrix's entries on the common pattern
            coo = sp.coo_matrix(m)
            out = np.zeros(keys.size)
            np.add.at(out, np.searchsorted(keys, coo.row.astype(np.int64) * n + coo.col), coo.data)
            values.append(out)
        return cls(K, starts, indptr.copy(), indices.copy(), values[0], values[1])


@dataclass(frozen=True, eq=False)
class StaircaseLU:
    """The factors of ``A(k)`` from :func:`staircase_factor`, node by node.

    Attributes
    ----------
    k : float
        The wavenumber factorised.
    stair : Staircase
        The block structure.
    nodes : list of (ndarray, ndarray, ndarray or None)
        Per node the panel's ``getrf`` output (``L11``, ``U11`` and ``L21`` in
        one array), its row pivots and ``U12`` (None at the last node).
    """

    k: float
    stair: Staircase
    nodes: list

    def solve(self, b: np.ndarray) -> np.ndarray:
        """``A(k)^-1 b``: the pivots and ``L`` forward, node by node, then ``U`` backward."""
        K, starts = self.stair.K, self.stair.starts
        b = np.asarray(b, dtype=complex).reshape(b.shape[0], -1)
        carried = np.zeros((0, b.shape[1]), complex)
        ys = []
        for j, (lu, piv, _) in enumerate(self.nodes):
            y = np.asfortranarray(np.concatenate([carried, b[starts[j] : starts[j + 1]]]))
            y = lapack.zlaswp(y, piv, overwrite_a=1)
            y1 = blas.ztrsm(1.0, lu[:K], y[:K], lower=1, diag=1)
            carried = y[K:] - lu[K:] @ y1
            ys.append(y1)
        u = np.empty((len(self.nodes), K, b.shape[1]), complex)
        nxt = None
        for j in range(len(self.nodes) - 1, -1, -1):
            lu, _, U12 = self.nodes[j]
            y = ys[j] if nxt is None else ys[j] - U12 @ nxt
            nxt = blas.ztrsm(1.0, lu[:K], y, lower=0)
            u[j] = nxt
        return u.reshape(-1, b.shape[1])


def staircase_factor(stair: Staircase, k: float) -> StaircaseLU:
    """The LU with partial pivoting of ``A(k)``, one node at a time.

    At node ``j`` the rows that still touch it, the ``c`` rows carried from
    node ``j - 1`` (on node ``j`` alone) and the rows starting there (on nodes
    ``j`` and ``j + 1``), form a dense panel ``[L | R]``; LAPACK's ``getrf``
    factorises its ``K`` columns of node ``j`` with row pivoting over all of
    them, ``P L = [L11; L21] U11``, which leaves

        U12 = L11^-1 (P R)_1,   carried = (P R)_2 - L21 U12   (on node j + 1),

    and the last node's panel is square. A right-hand side follows the same
    pivots and ``L`` forward, and back substitution is
    ``u_j = U11^-1 (y_j - U12 u_{j+1})`` (:meth:`StaircaseLU.solve`). This is
    the banded matrix's LU with partial pivoting (the pivot of a column is
    sought among all rows that touch it, as in a banded ``getrf``), done in
    dense ``K``-column blocks (``K^3`` work per node, at BLAS-3 speed): the
    arithmetic of a sparse LU in natural order, without its symbolic work.

    Raises
    ------
    numpy.linalg.LinAlgError
        For an exactly singular ``A(k)``.
    """
    K, starts, indptr, indices = stair.K, stair.starts, stair.indptr, stair.indices
    data = stair.jac if k == 0 else stair.jac + (1j * k) * stair.grad
    n_nodes = starts.size - 1
    rows_max = int(np.max(starts[1:] - K * np.arange(n_nodes)))  # carried + new rows
    buffer = np.empty(rows_max * 2 * K, complex)
    carried = np.zeros((0, K), complex)
    nodes = []
    for j in range(n_nodes):
        r0, r1 = int(starts[j]), int(starts[j + 1])
        c, m = carried.shape[0], carried.shape[0] + r1 - r0
        width = K if j == n_nodes - 1 else 2 * K
        panel = buffer[: m * width].reshape((m, width), order="F")
        panel[...] = 0.0
        panel[:c, :K] = carried
        a0, a1 = int(indptr[r0]), int(indptr[r1])
        rows = np.repeat(np.arange(c, m), np.diff(indptr[r0 : r1 + 1]))
        panel[rows, indices[a0:a1] - j * K] = data[a0:a1]
        lu, piv, info = lapack.zgetrf(panel[:, :K], overwrite_a=1)
        if info > 0:
            raise np.linalg.LinAlgError(f"A(k) is exactly singular at k = {k:g} (node {j})")
        U12 = None
        if j < n_nodes - 1:
            rest = lapack.zlaswp(panel[:, K:], piv, overwrite_a=1)
            U12 = blas.ztrsm(1.0, lu[:K], rest[:K], lower=1, diag=1)
            carried = rest[K:] - lu[K:] @ U12
        nodes.append((np.array(lu, order="F"), piv.copy(), U12))
    return StaircaseLU(float(k), stair, nodes)


def staircase_solve(stair: Staircase, k: float, b: np.ndarray) -> np.ndarray:
    """``A(k)^-1 b`` by :func:`staircase_factor` (the node-by-node LU) and its solve."""
    return staircase_factor(stair, k).solve(b)


def refined_mesh(z: np.ndarray, P: np.ndarray, refine: int) -> tuple[np.ndarray, np.ndarray]:
    """Each interval of ``z`` cut into ``refine`` equal ones, ``P`` interpolated linearly.

    ``refine = 1`` returns ``z`` and ``P`` themselves. ``P`` has depth first.
    """
    if refine == 1:
        return z, P
    t = np.arange(refine) / refine
    fine = np.append((z[:-1, None] + np.diff(z)[:, None] * t[None]).ravel(), z[-1])
    flat = P.reshape(z.size, -1)
    out = np.stack([np.interp(fine, z, flat[:, c]) for c in range(flat.shape[1])], axis=1)
    return fine, out.reshape((fine.size,) + P.shape[1:])


def linear_boxes(
    star: Star,
    m: np.ndarray,
    z: np.ndarray,
    P: np.ndarray,
    components: list[np.ndarray],
    g_top: np.ndarray,
    g_bottom: np.ndarray,
    reflect: np.ndarray | None,
) -> list[LinearBox]:
    """The linearised box scheme about ``P`` (shape ``(len(z), n_dirs, len(m))``).

    Parameters
    ----------
    star : Star
        The model.
    m : ndarray of int
        The window of levels.
    z, P : ndarray
        Mesh and the state on it.
    components : list of ndarray
        Closed sub-networks (flat chain indices) as the nonlinear slab solves
        them; those the load does not reach (zero ``g_top`` and ``g_bottom`` on
        their chains) carry no perturbation and are left out.
    g_top, g_bottom : ndarray, shape (n_dirs, len(m))
        Perturbation of the ingoing densities for a unit footprint: downward
        rows at ``z = 0``, upward rows at ``z = d`` (zero for the reflecting
        bottom, whose rows are ``u_up(d) = u_partner(d)``).
    reflect : ndarray or None
        A specular bottom's map (:class:`~fixedpoints.nonlinear.boxscheme.BoxProblem`).

    Returns
    -------
    list of LinearBox
        One per sub-network the load reaches.
    """
    M = m.size
    cos_all, sin_all = np.repeat(star.cos, M), np.repeat(star.sin, M)
    f_all = np.tile(star.levels(m), star.n_dirs)
    W_all = np.stack([f_all * cos_all**2, f_all * sin_all * cos_all, f_all * sin_all**2])
    mir_n = star.n_dirs - 1 - np.arange(star.n_dirs)  # theta -> -theta
    mir_flat = (mir_n[:, None] * M + np.arange(M)[None]).ravel()
    symmetric = reflect is None and np.abs(P[:, mir_n] - P).max() <= MIRROR_RTOL * P.max()
    loads = [(g_top, g_bottom)]
    done: set[int] = set()
    out = []
    for a, chains in enumerate(components):
        if a in done:
            continue
        image = np.sort(mir_flat[chains])
        pair = [
            b
            for b, other in enumerate(components)
            if symmetric and b != a and np.array_equal(np.sort(other), image)
        ]
        columns = list(loads)
        if pair:  # the image sub-network is solved through this one's factorisation
            done.add(pair[0])
            columns.append((g_top[mir_n], g_bottom[mir_n]))
        if not any(t.ravel()[chains].any() or b.ravel()[chains].any() for t, b in columns):
            continue
        problems = [BoxProblem(star, z, M, chains, t, b, reflect) for t, b in columns]
        plate = problems[0]
        gradient = (plate.mass @ sp.diags(np.tile(sin_all[chains], z.size))).tocsc()
        cos = cos_all[chains]
        down, up = np.flatnonzero(cos > 0), np.flatnonzero(cos < 0)
        last = (z.size - 1) * chains.size
        # The plate rows as u[idx] - u[partner] = value (partner -1: none; the specular
        # bottom's upward chain i takes the density of its downward partner at z = d).
        partner = np.full(down.size + up.size, -1)
        if reflect is not None:
            local = {int(c): i for i, c in enumerate(chains)}
            n, level = np.divmod(chains[up], M)
            partner[down.size :] = last + np.array(
                [local[int(reflect[i]) * M + int(j)] for i, j in zip(n, level, strict=True)]
            )
        values = np.stack(
            [np.concatenate([t.ravel()[chains][down], b.ravel()[chains][up]]) for t, b in columns],
            axis=1,
        )
        zero = np.zeros(plate.size)
        out.append(
            LinearBox(
                z=z,
                chains=chains,
                jacobian=plate.jacobian(plate.pack(P)),
                gradient=gradient,
                # F(0) = 0: the plate rows only
                rhs=np.stack([-pr.residual(zero) for pr in problems], axis=1),
                weights=W_all[:, chains],
                plates=(np.concatenate([down, last + up]), partner, values),
                mirrored=(False, True)[: len(columns)],
            )
        )
    return out


def _interpolation(z: np.ndarray, z_out: np.ndarray) -> sp.csr_matrix:
    """Cubic Lagrange interpolation from the nodes ``z`` to the depths ``z_out``, sparse.

    Each depth takes the four nodes around it (the interval holding it and one
    node either side, shifted inwards at the ends), so the interpolation error is
    ``O(h^4)`` and does not limit the extrapolated scheme (:func:`box_spectrum`'s
    node values are second order, their extrapolation fourth); the weights sum to 1,
    so a stress that is the same at every node (``k = 0``) is that at every depth.
    With fewer than four nodes the interpolation is linear.
    """
    width = min(4, z.size)
    j = np.clip(np.searchsorted(z, z_out, side="right") - 1, 0, z.size - 2)
    first = np.clip(j - (width - 2) // 2, 0, z.size - width)
    cols = first[:, None] + np.arange(width)[None]  # (n_out, width)
    nodes = z[cols]
    vals = np.ones(cols.shape)
    for a in range(width):
        for b in range(width):
            if a != b:
                vals[:, a] *= (z_out - nodes[:, b]) / (nodes[:, a] - nodes[:, b])
    rows = np.repeat(np.arange(z_out.size), width)
    return sp.csr_matrix((vals.ravel(), (rows, cols.ravel())), shape=(z_out.size, z.size))


def box_spectrum(
    boxes: list[LinearBox],
    k: np.ndarray,
    footprint,
    z_out: np.ndarray,
    *,
    solver: str = "auto",
    progress: str | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``sigma_hat_ab(k, z_out)`` of the linearised slab, one LU per ``k`` and box.

    Parameters
    ----------
    boxes : list of LinearBox
        From :func:`linear_boxes` (one mesh).
    k : ndarray
        Wavenumbers.
    footprint : callable
        ``phi_hat(k)`` of the load (:meth:`response.bvp.loads.Load.footprint`);
        wavenumbers where it is below ``FOOTPRINT_CUT`` are not solved (zero).
    z_out : ndarray
        Depths in ``[0, d]``; the node values are interpolated by cubics through
        four nodes (fourth order, like the extrapolated scheme).
    solver : {"auto", "staircase", "superlu"}
        :func:`staircase_solve` (dense blocks node by node), SuperLU with the
        COLAMD column order (the same equations by a general sparse LU), or
        the staircase from :data:`STAIRCASE_MIN_K` unknowns per node on.
    progress : str, optional
        Show a progress bar over the wavenumbers with this description.

    Returns
    -------
    sigma : ndarray, shape (3, len(k), len(z_out)), complex
        ``sigma_hat`` for (zz, xz, xx) summed over the boxes.
    residual_bc : ndarray, shape (len(k),)
        ``max |u - prescribed|`` over the plate rows, relative to the largest prescribed value.
    residual_ode : ndarray, shape (len(k),)
        ``max |A u - b| / (max |A| max |u| + max |b|)`` of the linear system.
    methods : ndarray of str
        ``"box"``, or ``"skipped"`` where the footprint is negligible.
    """
    solver = choice(solver, "solver", SOLVERS)
    k = np.asarray(k, dtype=float)
    sigma = np.zeros((3, k.size, z_out.size), dtype=complex)
    res_bc, res_ode = np.zeros(k.size), np.zeros(k.size)
    methods = np.full(k.size, "box", dtype=object)
    if not boxes:
        return sigma, res_bc, res_ode, methods
    Q = _interpolation(boxes[0].z, np.asarray(z_out, dtype=float))
    phi = np.asarray(footprint(k), dtype=float)
    pairs = enumerate(zip(k.tolist(), phi.tolist(), strict=True))
    if progress is not None:
        from tqdm.auto import tqdm  # slow to import: only for a progress bar

        pairs = tqdm(pairs, total=k.size, desc=progress, leave=False)
    for i, (kk, ph) in pairs:
        if ph < FOOTPRINT_CUT:
            methods[i] = "skipped"
            continue
        for box in boxes:
            A = box.matrix(kk)
            b = ph * box.rhs
            U = box.solve(kk, b, solver)
            idx, partner, values = box.plates
            for c, image in enumerate(box.mirrored):
                u, r = U[:, c], A @ U[:, c]
                weights = box.weights
                if image:  # the mirror image: A_image(k) = conj(A(k)), shear reversed
                    u, r = np.conj(u), np.conj(r)
                    weights = weights * np.array([1.0, -1.0, 1.0])[:, None]
                scale = abs(A).max() * np.abs(u).max() + np.abs(b[:, c]).max()
                if scale > 0:
                    res_ode[i] = max(res_ode[i], float(np.abs(r - b[:, c]).max() / scale))
                lhs = u[idx] - np.where(partner >= 0, u[np.maximum(partner, 0)], 0.0)
                top = np.abs(values[:, c]).max() * ph
                if top > 0:
                    res_bc[i] = max(res_bc[i], float(np.abs(lhs - ph * values[:, c]).max() / top))
                nodes = u.reshape(box.z.size, box.chains.size) @ weights.T  # (nodes, 3)
                sigma[:, i] += (Q @ nodes).T
    return sigma, res_bc, res_ode, methods
