"""The operator stage: the linearised transport operator of a fixed point, with x-gradients.

Perturbing ``P = Pbar + u`` with ``u ~ exp(i k x)`` turns
``(sin th d/dx + cos th d/dz) P = F(P)`` into (docs/physics.rst, "Linear response")::

    C du/dz = (J - i k S) u,      C = diag(cos th),  S = diag(sin th),

with ``J`` the Jacobian of ``F`` at ``Pbar`` under the conservative closure.
Rows with ``cos th = 0`` (the 6-fold horizontal chains) are algebraic; they
are eliminated by a Schur complement, leaving ``du_a/dz = M(k) u_a`` on the
*active* (non-horizontal) components::

    M(k) = C_a^-1 (J_aa - i k S_a - J_ah A_hh(k)^-1 J_ha),   A_hh(k) = J_hh - i k S_h,
    u_h = -A_hh(k)^-1 J_ha u_a.

Everything the later stages need from the operator is here, once: ``M(k)``
for one ``k`` or a stack of them (:meth:`Transport.matrices`), its expansion
about ``k = 0`` (:meth:`Transport.expansion`), the stress weights
``f n_a n_b`` (:attr:`Transport.stress_weights`, and :meth:`Transport.weights`
with the horizontal chains folded in), the split into independent
sub-networks with their boundary rows (:attr:`Transport.blocks`) and the
mirror map (:attr:`Transport.mirror`).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from .boltzmann import Closure, jacobian
from .fixedpoint import FixedPoint
from .reprs import ShortRepr
from .validate import choice, instance

__all__ = ["Block", "MirrorInfo", "MIRROR_RTOL", "Transport", "transport"]

#: Relative entry-by-entry agreement required of ``J``, ``cos``, ``sin`` under the mirror.
MIRROR_RTOL = 1e-12


@dataclass(frozen=True, repr=False)
class Block(ShortRepr):
    """One independent sub-network of the operator and its boundary rows.

    Attributes
    ----------
    pos : ndarray of int
        Positions into ``Transport.active`` of the sub-network's components.
    top : ndarray of int
        Local rows (into ``pos``) of the downward chains, prescribed at ``z = 0``.
    bottom : ndarray of int
        Local rows of the upward chains, prescribed at ``z = d``.
    g_index : ndarray of int
        Indices of the ``top`` rows into ``Transport.down`` (and a load's ``g``).
    up_index : ndarray of int
        Indices of the ``bottom`` rows into ``Transport.up`` (and ``g_bottom``).
    """

    pos: np.ndarray
    top: np.ndarray
    bottom: np.ndarray
    g_index: np.ndarray
    up_index: np.ndarray


@dataclass(frozen=True)
class MirrorInfo:
    """How the mirror ``x -> -x`` acts on the sub-networks of a transport operator.

    Attributes
    ----------
    symmetric : bool
        True when ``J``, ``cos`` and ``sin`` map onto ``J``, ``cos``, ``-sin``
        (then ``M(k)[mir, mir] = conj(M(k))`` for every real ``k``).
    source : tuple of int
        For every sub-network ``b``: ``b`` itself when its own matrix is
        decomposed, or the index ``a < b`` of the sub-network whose
        decomposition it reuses.
    perm : tuple of ndarray or None
        For a reusing sub-network ``b``: ``perm[b][i]`` is the local index in
        ``source[b]`` of the mirror image of local index ``i`` of ``b``, so that
        ``M_b[i, j] = conj(M_a[perm[i], perm[j]])``. For a self-mirrored
        sub-network: the involution on its own local indices. None otherwise.
    self_mirror : tuple of bool
        Sub-networks the mirror maps onto themselves.
    """

    symmetric: bool
    source: tuple[int, ...]
    perm: tuple[np.ndarray | None, ...]
    self_mirror: tuple[bool, ...]

    @classmethod
    def none(cls, n_blocks: int) -> MirrorInfo:
        """No symmetry used: every sub-network decomposes its own matrix."""
        return cls(False, tuple(range(n_blocks)), (None,) * n_blocks, (False,) * n_blocks)

    def real_basis(self, b: int) -> np.ndarray | None:
        """Unitary ``U`` with ``U^H M_b(k) U`` real, for a self-mirrored sub-network ``b``.

        ``conj(U) = Pi U`` for the involution ``Pi = perm[b]``, so ``U^H M U`` is
        real whenever ``M[perm][:, perm] = conj(M)``. None for other sub-networks.
        """
        if not self.self_mirror[b]:
            return None
        perm = self.perm[b]
        n = perm.size
        U = np.zeros((n, n), dtype=complex)
        col = 0
        h = np.sqrt(0.5)
        for i in range(n):
            j = int(perm[i])
            if j == i:
                U[i, col] = 1.0
                col += 1
            elif i < j:
                U[i, col] = U[j, col] = h
                U[i, col + 1], U[j, col + 1] = 1j * h, -1j * h
                col += 2
        return U


def _close(a: np.ndarray, b: np.ndarray, rtol: float) -> bool:
    return bool(np.all(np.abs(a - b) <= rtol * np.maximum(np.abs(a), np.abs(b)) + 1e-300))


@dataclass(frozen=True, repr=False)
class Transport(ShortRepr):
    """The operator ``C du/dz = (J - i k S) u`` of a fixed point on its window.

    Attributes
    ----------
    fixed_point : FixedPoint
        The background ``Pbar``.
    J : ndarray, shape (n, n)
        Dense Jacobian ``dF/dP`` (``n = n_dirs * n_levels``, direction-major).
    active, horizontal : ndarray of int
        Flat indices with ``cos th != 0`` and ``cos th = 0``.
    cos, sin : ndarray, shape (n,)
        ``cos th`` and ``sin th`` of every flat index.
    f : ndarray, shape (n,)
        Strength ``f_m`` of every flat index.
    pattern : scipy.sparse.csr_matrix
        Structural coupling pattern of the model (ones where ``J`` may be nonzero).
    """

    fixed_point: FixedPoint
    J: np.ndarray
    active: np.ndarray
    horizontal: np.ndarray
    cos: np.ndarray
    sin: np.ndarray
    f: np.ndarray
    pattern: sp.csr_matrix

    @property
    def down(self) -> np.ndarray:
        """Positions in ``active`` of the downward chains (prescribed at the top, ``z = 0``)."""
        return np.flatnonzero(self.cos[self.active] > 0)

    @property
    def up(self) -> np.ndarray:
        """Positions in ``active`` of the upward chains (prescribed at the bottom, ``z = d``)."""
        return np.flatnonzero(self.cos[self.active] < 0)

    @property
    def size(self) -> int:
        """Number of active components (the order of ``M(k)``)."""
        return self.active.size

    @cached_property
    def stress_weights(self) -> np.ndarray:
        """``f_m n_a n_b`` for (zz, xz, xx), shape (3, n), flat indices: ``sigma_ab = W_ab . P``."""
        return np.stack([self.f * self.cos**2, self.f * self.sin * self.cos, self.f * self.sin**2])

    @cached_property
    def _parts(self) -> dict[str, np.ndarray]:
        a, h = self.active, self.horizontal
        parts = {"J_aa": self.J[np.ix_(a, a)], "cos_a": self.cos[a], "sin_a": self.sin[a]}
        if h.size:
            parts.update(
                J_ah=self.J[np.ix_(a, h)],
                J_ha=self.J[np.ix_(h, a)],
                J_hh=self.J[np.ix_(h, h)],
                sin_h=self.sin[h],
            )
        return parts

    def _wavenumbers(self, k) -> np.ndarray:
        k = np.atleast_1d(np.asarray(k, dtype=float))
        if k.ndim != 1 or not np.all(np.isfinite(k)):
            raise ValueError(f"k must be finite wavenumbers (a scalar or a 1-D array), got {k}")
        return k

    def hh_solve(self, k) -> np.ndarray | None:
        """``A_hh(k)^-1 J_ha`` for every ``k``, shape (nk, nh, n_active); None without
        horizontal chains. Pass it to :meth:`matrices` and :meth:`weights` at the same ``k``."""
        if not self.horizontal.size:
            return None
        k = self._wavenumbers(k)
        p = self._parts
        Ahh = p["J_hh"][None].astype(complex) - 1j * k[:, None, None] * np.diag(p["sin_h"])[None]
        rhs = np.broadcast_to(p["J_ha"].astype(complex), (k.size,) + p["J_ha"].shape)
        return np.linalg.solve(Ahh, rhs)

    def matrices(self, k, pos: np.ndarray | None = None, X: np.ndarray | None = None) -> np.ndarray:
        """``M(k)[pos][:, pos]`` for every ``k`` of a stack, shape (nk, n, n), complex.

        Parameters
        ----------
        k : float or array_like
            Wavenumbers (finite).
        pos : ndarray of int, optional
            Positions into ``active`` (a sub-network's ``Block.pos``); default all.
        X : ndarray, optional
            :meth:`hh_solve` at the same ``k``, if already at hand.
        """
        k = self._wavenumbers(k)
        p = self._parts
        pos = np.arange(self.size) if pos is None else np.asarray(pos)
        n = pos.size
        M = np.empty((k.size, n, n), dtype=complex)
        M[:] = p["J_aa"][np.ix_(pos, pos)][None]
        d = np.arange(n)
        M[:, d, d] -= 1j * k[:, None] * p["sin_a"][pos][None, :]
        if self.horizontal.size:
            X = self.hh_solve(k) if X is None else X
            M -= p["J_ah"][pos][None] @ X[:, :, pos]
        M /= p["cos_a"][pos][None, :, None]
        return M

    def matrix(self, k: float = 0.0) -> np.ndarray:
        """``M(k)`` with ``du_a/dz = M(k) u_a`` (complex; real-valued when ``k = 0``).

        Raises
        ------
        ValueError
            If ``k`` is not a finite number.
        """
        if np.ndim(k) != 0:
            raise ValueError(f"k must be a scalar wavenumber, got shape {np.shape(k)}")
        M = self.matrices(k)[0]
        return M.real.copy() if float(k) == 0 else M

    @cached_property
    def _sparse_J_aa(self) -> sp.csr_matrix:
        return sp.csr_matrix(self._parts["J_aa"])

    def sparse_matrix(self, k: float, pos: np.ndarray | None = None) -> sp.csc_matrix:
        """``M(k)[pos][:, pos] = C^-1 (J - i k S)`` as a sparse matrix (models without
        horizontal chains, where no Schur complement fills it in).

        Parameters
        ----------
        k : float
            Wavenumber (finite).
        pos : ndarray of int, optional
            Positions into ``active`` (a sub-network's ``Block.pos``); default all.

        Raises
        ------
        ValueError
            If the model has horizontal chains (the 6-fold star: use :meth:`matrix`).
        """
        if self.horizontal.size:
            raise ValueError(
                "sparse_matrix needs a model without horizontal chains (the Schur complement "
                "of the 6-fold horizontal chains is dense); use matrix()"
            )
        k = float(self._wavenumbers(k)[0]) if np.ndim(k) == 0 else None
        if k is None:
            raise ValueError("k must be a scalar wavenumber")
        p = self._parts
        pos = np.arange(self.size) if pos is None else np.asarray(pos)
        J = self._sparse_J_aa[pos][:, pos].astype(complex)
        M = J - sp.diags(1j * k * p["sin_a"][pos])
        return (sp.diags(1.0 / p["cos_a"][pos]) @ M).tocsc()

    def weights(self, k, X: np.ndarray | None = None) -> np.ndarray:
        """Effective stress weights ``w_eff(k)`` for (zz, xz, xx), shape (nk, 3, n_active).

        ``w_eff(k) = w_a - w_h A_hh(k)^-1 J_ha``, so that ``sigma_hat_ab = w_eff . u_active``
        once the horizontal chains are rebuilt (:meth:`rebuild`).
        """
        k = self._wavenumbers(k)
        W = self.stress_weights
        w_a = W[:, self.active]
        w = np.broadcast_to(w_a.astype(complex), (k.size,) + w_a.shape)
        if not self.horizontal.size:
            return w
        X = self.hh_solve(k) if X is None else X
        return w - W[:, self.horizontal][None] @ X

    def rebuild(self, k: float, u_active: np.ndarray) -> np.ndarray:
        """Full perturbation ``u`` from its active part (``u_h = -A_hh^-1 J_ha u_a``).

        ``u_active`` has the active components on its first axis; extra axes
        (depths, loads) are carried along.
        """
        u_active = np.asarray(u_active)
        out = np.zeros((self.cos.size,) + u_active.shape[1:], dtype=complex)
        out[self.active] = u_active
        if self.horizontal.size:
            X = self.hh_solve(float(k))[0]
            flat = u_active.reshape(u_active.shape[0], -1)
            out[self.horizontal] = (-X @ flat).reshape((self.horizontal.size,) + u_active.shape[1:])
        return out

    def expansion(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``M(k) = M0 + k M1 + k^2 M2 + O(k^3)``: ``(M0, M1, M2)`` on the active components.

        With ``X = J_hh^-1`` the Schur complement expands as
        ``A_hh^-1 = sum_n (i k)^n (X S_h)^n X``, so::

            M1 = C^-1 (-i S_a - i J_ah X S_h X J_ha),   M2 = C^-1 J_ah (X S_h)^2 X J_ha.
        """
        a, h = self.active, self.horizontal
        cos = self.cos[a][:, None]
        M1 = -1j * np.diag(self.sin[a]).astype(complex)
        M2 = np.zeros_like(M1)
        if h.size:
            p = self._parts
            XS = np.linalg.solve(p["J_hh"], np.diag(p["sin_h"]))
            XJ = np.linalg.solve(p["J_hh"], p["J_ha"])
            M1 = M1 - 1j * p["J_ah"] @ XS @ XJ
            M2 = M2 + p["J_ah"] @ XS @ XS @ XJ
        return self.matrix(0.0), M1 / cos, M2 / cos

    @cached_property
    def subnetworks(self) -> tuple[np.ndarray, ...]:
        """Active indices grouped into independent sub-networks.

        Found as the connected components of the model's coupling graph (the
        structural pattern of ``J`` after eliminating horizontal chains), so
        no parity rule is assumed. Each entry is an array of positions into
        ``active`` (not flat indices).
        """
        G = self.pattern
        if self.horizontal.size:
            # Elimination couples everything linked through a horizontal chain.
            h = self.horizontal
            G = G + G[:, h] @ G[h, :]
        G = G[self.active][:, self.active]
        n, labels = connected_components(G, directed=False)
        return tuple(np.flatnonzero(labels == c) for c in range(n))

    @cached_property
    def blocks(self) -> tuple[Block, ...]:
        """Every sub-network with its boundary rows (see :class:`Block`)."""
        down, up = self.down, self.up
        out = []
        for b in self.subnetworks:
            top = np.flatnonzero(np.isin(b, down))
            bottom = np.flatnonzero(np.isin(b, up))
            out.append(
                Block(b, top, bottom, np.searchsorted(down, b[top]), np.searchsorted(up, b[bottom]))
            )
        return tuple(out)

    @cached_property
    def mirror(self) -> MirrorInfo:
        """The mirror symmetry of the operator and how it maps the sub-networks.

        Nothing is assumed from labels: the mirror of the star (``n -> n_dirs-1-n``
        at the same level) must map ``J`` onto itself, ``cos`` onto ``cos`` and
        ``sin`` onto ``-sin`` entry by entry (relative :data:`MIRROR_RTOL`).
        """
        subs = self.subnetworks
        nb = len(subs)
        plain = MirrorInfo.none(nb)
        M = self.fixed_point.n_levels
        nd = self.fixed_point.star.n_dirs
        flat = np.arange(nd * M)
        mir_flat = (nd - 1 - flat // M) * M + flat % M
        if not (
            _close(self.J[np.ix_(mir_flat, mir_flat)], self.J, MIRROR_RTOL)
            and _close(self.cos[mir_flat], self.cos, MIRROR_RTOL)
            and _close(self.sin[mir_flat], -self.sin, MIRROR_RTOL)
        ):
            return plain
        pos_of = np.full(nd * M, -1)
        pos_of[self.active] = np.arange(self.active.size)
        mir_pos = pos_of[mir_flat[self.active]]
        if np.any(mir_pos < 0):
            return plain
        source, perm, selfm = list(range(nb)), [None] * nb, [False] * nb
        for b, pos in enumerate(subs):
            image = mir_pos[pos]
            for a in range(b + 1):
                if subs[a].size == pos.size and np.array_equal(np.sort(image), subs[a]):
                    local = np.searchsorted(subs[a], image)
                    if a == b:
                        selfm[b], perm[b] = True, local
                    elif source[a] == a and not selfm[a]:
                        source[b], perm[b] = a, local
                    break
        return MirrorInfo(True, tuple(source), tuple(perm), tuple(selfm))


def transport(fp: FixedPoint, closure: Closure = "conservative") -> Transport:
    """Build the linear transport operator of a fixed point on its window.

    Parameters
    ----------
    fp : FixedPoint
        An admissible fixed point.
    closure : {"conservative", "truncate"}
        Window closure of the Jacobian; ``"conservative"`` (default) keeps
        force balance exact, ``sum f_m n_n J[(n, m), :] = 0``.

    Raises
    ------
    ValueError
        If the fixed point is not admissible.
    """
    instance(fp, "fp", FixedPoint)
    choice(closure, "closure", ("conservative", "truncate"))
    if not fp.admissible:
        raise ValueError(f"{fp.label} is not admissible: {'; '.join(fp.issues)}")
    star, M = fp.star, fp.n_levels
    J = fp.jacobian(closure).toarray()
    cos = np.repeat(star.cos, M)
    sin = np.repeat(star.sin, M)
    f = np.tile(fp.f, star.n_dirs)
    pattern = abs(jacobian(star, np.ones_like(fp.P), closure)).tocsr()
    pattern.data[:] = 1.0
    return Transport(
        fixed_point=fp,
        J=J,
        active=np.flatnonzero(cos != 0),
        horizontal=np.flatnonzero(cos == 0),
        cos=cos,
        sin=sin,
        f=f,
        pattern=pattern,
    )
