"""Neutral directions of a fixed point: the null space of ``J`` and the zero modes of ``A0``.

At a homogeneous fixed point ``Pbar`` the linearised model at ``k = 0`` is
``C du/dz = J u`` (docs/physics.rst, "Linear response"). Two counts describe its
neutral directions:

* ``null_dim = dim ker J``: the homogeneous perturbations that are again
  fixed points to first order (tangents of the family the point lies on).
* ``zero_modes``: the algebraic multiplicity of the eigenvalue 0 of the
  transport matrix ``A0 = M(0)`` (``C^-1 J`` with the 6-fold horizontal chains
  eliminated, :meth:`fixedpoints.linear.Transport.matrix`). These are the
  slow modes ``lambda(k) -> 0`` as ``k -> 0``. ``zero_modes > dim ker A0``
  means a Jordan block: ``A0`` is not diagonalisable on its null space.

Eigenvalues near zero are not counted: a Jordan block of size ``r`` turns
rounding ``eps`` into eigenvalues of size ``eps^(1/r)``. The multiplicity is
found instead from the growth of ``dim ker A0^r``, which stops at the
algebraic multiplicity.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .fixedpoint import FixedPoint
from .linear import Transport, transport
from .reprs import ShortRepr
from .validate import boolean, instance, tolerance

__all__ = ["NeutralManifold", "SubnetworkNeutral", "ZeroModes", "neutral_manifold", "zero_modes"]

#: Default rank tolerance: singular values ``<= rtol * ||.||_2`` count as zero.
DEFAULT_RTOL = 1e-10


@dataclass(frozen=True, repr=False)
class SubnetworkNeutral(ShortRepr):
    """Neutral counts of one independent sub-network.

    Attributes
    ----------
    active : ndarray of int
        Positions of the sub-network in ``Transport.active``.
    null_dim : int
        ``dim ker J`` restricted to the sub-network.
    kernel_dims : tuple of int
        ``dim ker A0^r`` for ``r = 1, 2, ...`` up to the first ``r`` where it
        stops growing (``A0`` restricted to the sub-network).
    """

    active: np.ndarray
    null_dim: int
    kernel_dims: tuple[int, ...]

    @property
    def zero_modes(self) -> int:
        """Algebraic multiplicity of the eigenvalue 0 of ``A0`` on the sub-network."""
        return self.kernel_dims[-1]


@dataclass(frozen=True, repr=False)
class NeutralManifold(ShortRepr):
    """Dimension of ``ker J`` and number of zero modes of ``A0`` at a fixed point.

    Attributes
    ----------
    null_dim : int
        ``dim ker J`` (conservative closure, dense SVD of the whole matrix).
    zero_modes : int
        Algebraic multiplicity of the eigenvalue 0 of ``A0 = M(0)``, summed
        over the sub-networks.
    per_subnetwork : tuple of SubnetworkNeutral
        The same counts for each independent sub-network.
    rank_tol : float
        The relative tolerance ``rtol`` used for every rank decision.
    kernel_dims : tuple of int
        ``dim ker A0^r``, ``r = 1, 2, ...``, summed over the sub-networks
        (shorter sequences padded with their last value).
    margin : tuple of float
        ``(largest singular value counted as zero, smallest counted as
        non-zero)`` over all rank decisions, each relative to the norm of its
        matrix (``||J||_2`` or ``||A0||_2``). Every ``rtol`` strictly between
        the two gives the same counts.
    """

    null_dim: int
    zero_modes: int
    per_subnetwork: tuple[SubnetworkNeutral, ...]
    rank_tol: float
    kernel_dims: tuple[int, ...]
    margin: tuple[float, float]

    @property
    def ker_A0(self) -> int:
        """``dim ker A0`` (geometric multiplicity of the eigenvalue 0)."""
        return self.kernel_dims[0]

    @property
    def diagonalisable(self) -> bool:
        """True when ``A0`` is diagonalisable on its null space (no Jordan block at 0)."""
        return self.zero_modes == self.ker_A0


class _RankLog:
    """Rank decisions ``s <= rtol * norm``, keeping the extreme relative values on each side."""

    def __init__(self, rtol: float) -> None:
        self.rtol = rtol
        self.zero = 0.0
        self.nonzero = np.inf

    def is_zero(self, s: np.ndarray, norm: float) -> np.ndarray:
        """Mask of the singular values ``s`` that count as zero."""
        rel = s / norm
        mask = rel <= self.rtol
        if mask.any():
            self.zero = max(self.zero, float(rel[mask].max()))
        if (~mask).any():
            self.nonzero = min(self.nonzero, float(rel[~mask].min()))
        return mask


def _kernel_dims(
    A: np.ndarray, svd: tuple[np.ndarray, np.ndarray], norm: float, ranks: _RankLog
) -> tuple[int, ...]:
    """``dim ker A^r`` for ``r = 1, 2, ...`` until it stops growing.

    ``v in ker A^r`` iff ``A v in ker A^(r-1)``, so with ``K`` an orthonormal
    basis of ``ker A^(r-1)``, ``ker A^r = ker((I - K K^T) A)``. Each step is a
    rank decision on a matrix the size of ``A``, relative to ``||A0||``, so no
    power of ``A`` is formed and a nilpotent ``A`` is handled. ``svd`` holds
    the singular values and right singular vectors (rows) of ``A`` itself.
    """
    s, Vt = svd
    K = Vt[ranks.is_zero(s, norm)].T
    dims = [K.shape[1]]
    while 0 < dims[-1] < A.shape[0]:
        _, s, Vt = np.linalg.svd(A - K @ (K.T @ A))
        K = Vt[ranks.is_zero(s, norm)].T
        if K.shape[1] == dims[-1]:
            break
        dims.append(K.shape[1])
    return tuple(dims)


def _subnetwork_dims(
    T: Transport, ranks: _RankLog, mirror: bool = False
) -> tuple[np.ndarray, list[tuple[int, ...]], list[float]]:
    """``A0``, and per sub-network ``dim ker A0^r`` (``r = 1, 2, ...``) and ``||block||_2``.

    With ``mirror``, a sub-network ``b`` that the mirror maps onto another one
    ``a`` (:attr:`fixedpoints.linear.Transport.mirror`) takes the counts and
    the norm of ``a``: its block is ``A0_b = Pi A0_a Pi^T`` (``A0`` is real),
    a permutation of ``A0_a``, with the same singular values and the same
    ``dim ker A0_b^r = dim ker A0_a^r``.
    """
    A0 = T.matrix(0.0)
    subs = T.subnetworks
    source = T.mirror.source if mirror else tuple(range(len(subs)))
    A_blocks = {a: A0[np.ix_(subs[a], subs[a])] for a in sorted(set(source))}
    svds = {a: np.linalg.svd(A)[1:] for a, A in A_blocks.items()}
    norm_A0 = max(float(s[0]) for s, _ in svds.values())  # ||A0||_2: A0 is block diagonal
    dims = {a: _kernel_dims(A, svds[a], norm_A0, ranks) for a, A in A_blocks.items()}
    return A0, [dims[a] for a in source], [float(svds[a][0][0]) for a in source]


@dataclass(frozen=True, repr=False)
class ZeroModes(ShortRepr):
    """The zero modes of ``A0 = M(0)`` per sub-network, as the slow modes need them.

    Attributes
    ----------
    A0 : ndarray
        ``M(0)`` on the active chains (block diagonal in the sub-networks).
    kernel_dims : tuple of tuple of int
        Per sub-network, ``dim ker A0^r`` for ``r = 1, 2, ...`` until it stops
        growing: the first is the geometric, the last the algebraic
        multiplicity of the eigenvalue 0.
    norms : tuple of float
        Per sub-network, ``||A0||_2`` of its block.
    """

    A0: np.ndarray
    kernel_dims: tuple[tuple[int, ...], ...]
    norms: tuple[float, ...]


def zero_modes(T: Transport, *, rtol: float = DEFAULT_RTOL, mirror: bool = True) -> ZeroModes:
    """Per sub-network, ``dim ker A0^r`` for ``r = 1, 2, ...`` until it stops growing.

    The same rank decisions as :func:`neutral_manifold` (its
    ``SubnetworkNeutral.kernel_dims``) without the singular values of ``J``,
    which the slow modes do not need and which cost most for large windows;
    the block norms come with them from the same singular values. With
    ``mirror`` (default) a sub-network that the mirror maps onto another one
    (the 4N-fold parity pair) reuses that one's counts and norm, its block
    being a permutation of the other's (``A0_b = Pi A0_a Pi^T``): half the
    singular value decompositions. ``mirror=False`` decides every block on
    its own (the same counts; the norms agree to rounding).

    Raises
    ------
    TypeError, ValueError
        If ``T`` is not a :class:`fixedpoints.linear.Transport`, ``rtol``
        is not in ``(0, 1)`` or ``mirror`` is not a bool.
    """
    instance(T, "T", Transport)
    ranks = _RankLog(tolerance(rtol, "rtol"))
    A0, dims, norms = _subnetwork_dims(T, ranks, boolean(mirror, "mirror"))
    return ZeroModes(A0=A0, kernel_dims=tuple(dims), norms=tuple(norms))


def neutral_manifold(fp: FixedPoint, *, rtol: float = DEFAULT_RTOL) -> NeutralManifold:
    """Count the neutral directions of a fixed point on its window.

    Parameters
    ----------
    fp : FixedPoint
        An admissible fixed point.
    rtol : float, keyword-only
        Rank tolerance in ``(0, 1)``: a singular value ``s`` of ``J``, of a
        diagonal block of ``J``, or of a matrix in the ``A0`` sequence below
        counts as zero when ``s <= rtol * ||J||_2`` (``||A0||_2`` for ``A0``).

    Returns
    -------
    NeutralManifold
        ``null_dim = dim ker J`` and ``zero_modes``, in total and per
        sub-network, with the rank margin.

    Raises
    ------
    ValueError
        If ``fp`` is not admissible or ``rtol`` is not in ``(0, 1)``.

    Notes
    -----
    ``J`` is the Jacobian with the conservative closure, whose left null
    vectors ``f_m sin th_n`` and ``f_m cos th_n`` (on each sub-network
    separately) force ``dim ker J >= 2`` per sub-network. The zero modes are
    the algebraic multiplicity of 0 in ``A0 = M(0)``, found from
    ``dim ker A0^r`` (``r = 1, 2, ...``) where it stops growing, sub-network
    by sub-network (``A0`` is block diagonal in them). A sub-network's block
    of ``J`` is its active chains plus the horizontal chains coupled to them.
    Counts on a window can differ from those of the infinite ladder when the
    first level dropped at the window's strong end holds densities above about
    ``rtol`` (the 8-fold ``j = 1`` member at ``p = 10`` on its ``tol = 1e-6``
    window has two singular values at ``9e-12 ||J||``): check ``margin``.

    Examples
    --------
    >>> import fixedpoints as fx
    >>> nm = fx.neutral_manifold(fx.sixfold(1.0))
    >>> nm.null_dim, nm.zero_modes, nm.kernel_dims
    (2, 4, (2, 4))
    """
    instance(fp, "fp", FixedPoint)
    ranks = _RankLog(tolerance(rtol, "rtol"))
    T = transport(fp)
    s_J = np.linalg.svd(T.J, compute_uv=False)
    null_dim = int(np.count_nonzero(ranks.is_zero(s_J, s_J[0])))

    coupled = T.pattern[T.horizontal][:, T.active]
    _, dims, _ = _subnetwork_dims(T, ranks)
    blocks = []
    for sub, kd in zip(T.subnetworks, dims, strict=True):
        h = T.horizontal[np.flatnonzero(coupled[:, sub].getnnz(axis=1))]
        idx = np.concatenate([T.active[sub], h])
        s_block = np.linalg.svd(T.J[np.ix_(idx, idx)], compute_uv=False)
        blocks.append(
            SubnetworkNeutral(
                active=sub,
                null_dim=int(np.count_nonzero(ranks.is_zero(s_block, s_J[0]))),
                kernel_dims=kd,
            )
        )
    depth = max(len(b.kernel_dims) for b in blocks)
    kernel_dims = tuple(
        sum(b.kernel_dims[min(r, len(b.kernel_dims) - 1)] for b in blocks) for r in range(depth)
    )
    return NeutralManifold(
        null_dim=null_dim,
        zero_modes=kernel_dims[-1],
        per_subnetwork=tuple(blocks),
        rank_tol=float(rtol),
        kernel_dims=kernel_dims,
        margin=(ranks.zero, ranks.nonzero),
    )
