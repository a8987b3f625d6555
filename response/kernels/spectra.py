"""Solved spectra on nested wavenumber grids, and the bands each depth's grid is made of.

All grids are nested in the finest one, ``k = 2 pi key / (L_unit 2^_FINEST)``
with integer keys: :class:`SpectrumCache` solves every key once (one batched
:func:`response.bvp.wavenumbers.solve_wavenumbers` call per request, at every
depth), :class:`Band` is one level ``k_j = 2 pi j / period`` of a depth's grid
with its smooth low-pass in ``k``, and :class:`DepthGrid` is a depth's bands
with its error estimates.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from fixedpoints.linear import Transport
from fixedpoints.reprs import ShortRepr
from response.bvp.loads import Load
from response.bvp.wavenumbers import WavenumberSolution, solve_wavenumbers

__all__ = ["Band", "DepthGrid", "SpectrumCache"]

#: Grids are nested in ``k = 2 pi key / (L_unit 2^_FINEST)``; periods up to ``L_unit 2^_FINEST``.
_FINEST = 40


def _rows(rows: np.ndarray) -> np.ndarray | slice:
    """``rows`` as a slice where they are one ascending run (a view instead of a copy)."""
    if rows.size and rows[-1] - rows[0] + 1 == rows.size and np.all(np.diff(rows) == 1):
        return slice(int(rows[0]), int(rows[-1]) + 1)
    return rows


class SpectrumCache:
    """``sigma_hat_ab(k, z)`` on nested wavenumber grids, each ``k`` solved once.

    Wavenumbers are identified by integer keys on the finest grid,
    ``k = 2 pi key / (L_unit 2^_FINEST)``; :meth:`ensure` solves the keys not
    yet known in one batched call of
    :func:`response.bvp.wavenumbers.solve_wavenumbers` at every depth ``z``.
    """

    def __init__(
        self,
        T: Transport,
        load: Load,
        z: np.ndarray,
        depth: float,
        *,
        unit: float = 1.0,
        g_bottom: np.ndarray | None = None,
        rtol: float = 1e-8,
        max_basis_condition: float | None = None,
        workers: int | None = None,
        progress: bool = False,
    ) -> None:
        self.T, self.load, self.depth = T, load, float(depth)
        self.z = np.asarray(z, dtype=float)
        self.unit = float(unit)
        self.g_bottom, self.rtol = g_bottom, rtol
        self.max_basis_condition = max_basis_condition
        self.workers, self.progress = workers, progress
        self.row: dict[int, int] = {}
        self._data = np.zeros((3, 0, self.z.size), dtype=complex)
        self._n = 0
        self.residual_bc = np.zeros(0)
        self.residual_ode = np.zeros(0)
        self.methods = np.zeros(0, dtype=object)
        self.calls: list[dict] = []

    def k(self, keys: np.ndarray) -> np.ndarray:
        """Wavenumbers of integer keys."""
        return 2.0 * np.pi * np.asarray(keys, dtype=float) / (self.unit * 2.0**_FINEST)

    def ensure(self, keys: np.ndarray) -> None:
        """Solve every key not yet in the cache (one batched call of :meth:`solve`)."""
        keys = np.unique(np.asarray(keys, dtype=np.int64))
        new = np.array([q for q in keys.tolist() if q not in self.row], dtype=np.int64)
        if new.size == 0:
            return
        sol = self.solve(self.k(new))
        need = self._n + new.size
        if need > self._data.shape[1]:
            grown = np.zeros((3, max(need, 2 * self._data.shape[1]), self.z.size), dtype=complex)
            grown[:, : self._n] = self._data[:, : self._n]
            self._data = grown
        for c, part in enumerate((sol.sigma_zz, sol.sigma_xz, sol.sigma_xx)):
            self._data[c, self._n : need] = part
        self.residual_bc = np.r_[self.residual_bc, sol.residual_bc]
        self.residual_ode = np.r_[self.residual_ode, sol.residual_ode]
        self.methods = np.r_[self.methods, sol.methods]
        for i, q in enumerate(new.tolist()):
            self.row[q] = self._n + i
        self._n = need
        self.calls.append(dict(sol.stats, n_new=int(new.size)))

    def solve(self, k: np.ndarray) -> WavenumberSolution:
        """``sigma_hat`` at the wavenumbers ``k`` and every depth: the one solver call.

        Here :func:`response.bvp.wavenumbers.solve_wavenumbers` on the operator
        ``T``; a cache of another slab problem (the linearised nonlinear slab,
        :mod:`response.kernels.realslab`) overrides it, and everything else
        (the nesting, :meth:`ensure`, :meth:`get`, :meth:`solution`, the grid
        planning on top) stays the same.
        """
        return solve_wavenumbers(
            self.T,
            self.load,
            k,
            self.z,
            self.depth,
            g_bottom=self.g_bottom,
            rtol=self.rtol,
            max_basis_condition=self.max_basis_condition,
            workers=self.workers,
            progress=self.progress,
        )

    def get(self, keys: np.ndarray) -> np.ndarray:
        """``sigma_hat`` (3, len(keys), nz) for known keys."""
        rows = np.array([self.row[int(q)] for q in np.asarray(keys).tolist()], dtype=int)
        return self._data[:, _rows(rows)]

    def solution(self) -> WavenumberSolution:
        """Everything solved so far, sorted by ``k``, as one wavenumber solution.

        Returns
        -------
        response.bvp.wavenumbers.WavenumberSolution
        """
        keys = np.array(sorted(self.row), dtype=np.int64)
        rows = _rows(np.array([self.row[int(q)] for q in keys.tolist()], dtype=int))
        data = self._data[:, rows]
        stats: dict = {"n_k": int(keys.size), "eig": {}, "fallback": 0, "calls": len(self.calls)}
        for c in self.calls:
            for key, n in c.get("eig", {}).items():
                stats["eig"][key] = stats["eig"].get(key, 0) + n
            stats["fallback"] += c.get("fallback", 0)
            for name in ("workers", "mirror_reused", "real_form"):
                if name in c:
                    stats[name] = c[name]
        stats["n_eig"] = int(sum(stats["eig"].values()))
        return WavenumberSolution(
            self.k(keys),
            *data,
            self.residual_bc[rows],
            self.residual_ode[rows],
            self.methods[rows],
            stats,
        )


@dataclass
class Band:
    """One level of a depth's grid: ``k_j = 2 pi j / period`` for ``j < n_k``.

    The band carries ``sigma_hat (chi_l - chi_{l+1})`` where
    ``chi_l(k) = erfc((k - cut) / width) / 2`` is this band's smooth low-pass
    (``chi_0 = 1``: the first band has no cut) and ``chi_{l+1}`` that of the
    next, finer band.
    """

    period: float
    exponent: int
    n_k: int
    cut: float = np.inf
    width: float = 1.0

    def keys(self) -> np.ndarray:
        """Integer keys of the band's wavenumbers on the finest grid."""
        return np.arange(self.n_k, dtype=np.int64) << (_FINEST - self.exponent)

    def k(self) -> np.ndarray:
        """The band's wavenumbers ``2 pi j / period``, ``j < n_k``."""
        return 2.0 * np.pi / self.period * np.arange(self.n_k)

    def chi(self, k: np.ndarray) -> np.ndarray:
        """The band's low-pass ``chi(k) = erfc((k - cut) / width) / 2`` (1 without a cut)."""
        if not np.isfinite(self.cut):
            return np.ones_like(k)
        from scipy.special import erfc

        return 0.5 * erfc((k - self.cut) / self.width)


@dataclass(repr=False)
class DepthGrid(ShortRepr):
    """The grid of one depth: one band, or coarse-to-fine bands split smoothly in k.

    A single band is the uniform grid ``k_j = 2 pi j / period``. With several
    bands, band ``l`` (period ``L_0 2^l``) carries the part of the spectrum
    between the smooth cuts of band ``l`` and band ``l + 1``, so wide,
    low-``k`` structure is sampled finely and narrow, high-``k`` structure
    coarsely; the profile is the sum of the bands' profiles, each periodic
    with its own period and zero outside it.

    Attributes
    ----------
    z : float
        Depth.
    bands : list of Band
        Coarsest first; the last band has the largest period.
    n_x : int
        x points of the profile over the largest period.
    k_tail, images : float
        Estimated truncation error and periodic-image error (the largest over
        the bands), relative to the peak.
    """

    z: float
    bands: list[Band]
    n_x: int
    k_tail: float = np.inf
    images: float = np.inf
    converged: bool = False
    dx: float = field(default=0.25, repr=False)

    @property
    def period(self) -> float:
        """The largest period (the last band's)."""
        return self.bands[-1].period

    @property
    def n_k(self) -> int:
        """Distinct wavenumbers of this depth."""
        return int(self.keys().size)

    @property
    def k_max(self) -> float:
        """The largest wavenumber of any band."""
        return max(float(b.k()[-1]) for b in self.bands)

    def keys(self) -> np.ndarray:
        """Integer keys of every band's wavenumbers, sorted, each once."""
        return np.unique(np.concatenate([b.keys() for b in self.bands]))
