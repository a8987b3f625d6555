r"""Classical plane elasticity of a slab, solved by the same per-wavenumber engine.

A slab ``0 <= z <= d`` (``x`` horizontal, ``z`` depth pointing down, top at
``z = 0``) carries a vertical point force ``F`` on its free top surface. Its
stresses are computed exactly as the force-chain kernels are
(:mod:`response.kernels.build`): Fourier transform in ``x``, one linear two-point
problem ``du/dz = A(k) u`` per wavenumber solved by
:func:`response.bvp.wavenumbers.solve_wavenumbers` on the operator
:class:`ElasticOperator` (in place of a fixed point's
:class:`fixedpoints.linear.Transport`), inverse real FFT by
:func:`response.kernels.fft.irfft`. The result can be set beside a force-chain kernel
on the same grid (same ``period`` and ``n_x``).

Conventions
-----------
* Stresses are **positive in compression** (as in the force-chain library):
  ``sigma = -sigma_t`` with ``sigma_t`` the usual tension-positive stress.
* Fourier pair ``f(x) = (1/2 pi) int f_hat(k) e^{i k x} dk``,
  ``f_hat(k) = int f(x) e^{-i k x} dx`` (``u ~ e^{i k x}`` as in
  :mod:`fixedpoints.linear`), so ``d/dx -> i k``.
* Load: the top surface (outer normal ``-e_z``) receives the traction
  ``t = F delta(x) e_z``, i.e. ``sigma_zz(x, 0) = F delta(x)`` and
  ``sigma_xz(x, 0) = 0``. Everything is per unit force, ``F = 1``, and per unit
  length along the out-of-plane axis ``y``; multiply by ``F`` for another force.
* Vertical force balance ``d/dz int sigma_zz dx = -int d_x sigma_xz dx = 0`` gives
  ``int sigma_zz dx = F`` at every depth (the ``k = 0`` mode).

Materials
---------
Plane compliances (engineering shear strain ``gamma_xz = 2 eps_xz``), axes of
orthotropy along ``x`` and ``z``::

    eps_xx   = s11 sigma_t_xx + s12 sigma_t_zz
    eps_zz   = s12 sigma_t_xx + s22 sigma_t_zz
    gamma_xz = s66 sigma_t_xz

This is the plane-stress form; plane strain uses the reduced compliances
``s_ij - s_i3 s_j3 / s33`` (``3`` = the out-of-plane axis ``y``), see
:meth:`OrthotropicElastic.plane_strain`. Isotropic, in units of ``1/E``:

    plane stress:  s11 = s22 = 1,          s12 = -nu,           s66 = 2 (1 + nu)
    plane strain:  s11 = s22 = 1 - nu^2,   s12 = -nu (1 + nu),  s66 = 2 (1 + nu)

``E`` (and any common factor of the compliances) drops out of the stresses: the
load is a traction and the only other boundary data are zero displacements, so
the stress problem is homogeneous of degree zero in the compliances. Only the
displacements scale with ``1/E``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Literal

import numpy as np

from fixedpoints.linear import Block, MirrorInfo
from fixedpoints.reprs import ShortRepr
from fixedpoints.validate import choice, depths, integer, positive, real, real_array
from response.bvp.loads import Load
from response.bvp.wavenumbers import solve_wavenumbers
from response.util.workers import n_workers

from .fft import irfft

__all__ = [
    "ElasticFourier",
    "ElasticKernel",
    "ElasticOperator",
    "IsotropicElastic",
    "OrthotropicElastic",
    "characteristic_roots",
    "elastic_fourier",
    "elastic_kernel",
    "flamant",
    "half_plane_kernel",
    "system_matrix",
]

#: Prescribed: tractions ``(sigma_xz, sigma_zz)`` on top, ``(U_x, U_z)`` on a rigid bottom.
_TOP = np.array([2, 3])
_BOTTOM = np.array([0, 1])
#: Rigid slab: above ``|k| d min Re p_j`` of this, the bottom changes the amplitudes by
#: ``~ e^{-50}`` relative to ``F``, and the half-plane amplitudes are used.
BOTTOM_CUT = 50.0

#: The unit vertical point force on the top: ``(sigma_xz, sigma_zz)(x, 0) = (0, 1) delta(x)``
#: (``g`` over the top rows ``_TOP``, footprint ``phi_hat = 1``).
_POINT_FORCE = Load(
    kind="custom",
    g=np.array([0.0, 1.0]),
    w0=0.0,
    level=None,
    angle=0.0,
    injected_force=np.array([0.0, 1.0]),
)


@dataclass(frozen=True)
class OrthotropicElastic:
    """Orthotropic plane compliances, axes of orthotropy along ``x`` and ``z``.

    ``eps_xx = s11 s_xx + s12 s_zz``, ``eps_zz = s12 s_xx + s22 s_zz``,
    ``gamma_xz = s66 s_xz`` (tension-positive stresses ``s``; plane-stress
    form, or reduced compliances for plane strain, see :meth:`plane_strain`).

    Parameters
    ----------
    s11, s22, s12, s66 : float
        Compliances (units of 1/stress). Positive definite:
        ``s11, s22, s66 > 0`` and ``s12^2 < s11 s22``.
    """

    s11: float
    s22: float
    s12: float
    s66: float

    def __post_init__(self) -> None:
        for name in ("s11", "s22", "s12", "s66"):
            value = real(getattr(self, name), name)
            if name != "s12" and not value > 0:
                raise ValueError(f"{name} must be > 0 (positive-definite compliance), got {value}")
        if not self.s12**2 < self.s11 * self.s22:
            raise ValueError(
                f"s12 must satisfy s12**2 < s11*s22 (positive-definite compliance), got "
                f"s12 = {self.s12}, s11*s22 = {self.s11 * self.s22}"
            )

    @classmethod
    def plane_strain(
        cls,
        s11: float,
        s22: float,
        s33: float,
        s12: float,
        s13: float,
        s23: float,
        s66: float,
    ) -> OrthotropicElastic:
        """Reduced compliances of a plane-strain state (``eps_yy = 0``).

        Axes ``1 = x``, ``2 = z`` (in plane), ``3 = y`` (out of plane).
        ``eps_yy = s13 s_xx + s23 s_zz + s33 s_yy = 0`` eliminates ``s_yy``::

            b11 = s11 - s13^2 / s33,   b22 = s22 - s23^2 / s33,
            b12 = s12 - s13 s23 / s33, b66 = s66.

        Raises
        ------
        ValueError
            If the 3-D normal compliance ``[[s11, s12, s13], [s12, s22, s23],
            [s13, s23, s33]]`` is not positive definite, or ``s66 <= 0``.
        """
        named = dict(s11=s11, s22=s22, s33=s33, s12=s12, s13=s13, s23=s23, s66=s66)
        s11, s22, s33, s12, s13, s23, s66 = (real(v, name) for name, v in named.items())
        S = np.array([[s11, s12, s13], [s12, s22, s23], [s13, s23, s33]], dtype=float)
        if not np.all(np.linalg.eigvalsh(S) > 0):
            raise ValueError(
                "compliance (s11, s22, s33, s12, s13, s23) must be finite and positive definite"
            )
        return cls(s11 - s13**2 / s33, s22 - s23**2 / s33, s12 - s13 * s23 / s33, s66)


@dataclass(frozen=True)
class IsotropicElastic:
    """Isotropic linear elasticity in plane strain or plane stress.

    Parameters
    ----------
    nu : float
        Poisson ratio, ``-1 < nu < 1/2``.
    plane : {"strain", "stress"}
        Plane strain (``eps_yy = 0``, thick slab) or plane stress
        (``sigma_yy = 0``, thin plate).
    E : float
        Young's modulus (default 1). It drops out of every stress; it only
        scales the displacements of :func:`elastic_fourier`.
    """

    nu: float
    plane: Literal["strain", "stress"] = "strain"
    E: float = 1.0

    def __post_init__(self) -> None:
        if not -1.0 < real(self.nu, "nu") < 0.5:
            raise ValueError(f"nu must lie in (-1, 0.5), got {self.nu}")
        choice(self.plane, "plane", ("strain", "stress"))
        positive(self.E, "E")

    @property
    def compliance(self) -> OrthotropicElastic:
        """The plane compliances (see the module docstring)."""
        nu, E = self.nu, self.E
        if self.plane == "stress":
            return OrthotropicElastic(1 / E, 1 / E, -nu / E, 2 * (1 + nu) / E)
        return OrthotropicElastic(
            (1 - nu**2) / E, (1 - nu**2) / E, -nu * (1 + nu) / E, 2 * (1 + nu) / E
        )


Material = IsotropicElastic | OrthotropicElastic


def _compliance(material: Material) -> OrthotropicElastic:
    if isinstance(material, IsotropicElastic):
        return material.compliance
    if isinstance(material, OrthotropicElastic):
        return material
    raise TypeError(f"material must be IsotropicElastic or OrthotropicElastic, got {material!r}")


def characteristic_roots(material: Material) -> np.ndarray:
    r"""Lekhnitskii's complex parameters ``mu_1, mu_2`` (``Im mu > 0``).

    The Airy function ``phi`` (``sigma_xx = phi_zz``, ``sigma_zz = phi_xx``,
    ``sigma_xz = -phi_xz``) of an orthotropic plane body obeys the compatibility
    equation ``s11 phi_zzzz + (2 s12 + s66) phi_xxzz + s22 phi_xxxx = 0``;
    ``phi = f(x + mu z)`` solves it when

        s11 mu^4 + (2 s12 + s66) mu^2 + s22 = 0

    (S. G. Lekhnitskii, *Anisotropic Plates*, Gordon and Breach 1968; *Theory of
    Elasticity of an Anisotropic Body*, Mir 1981; his ``(x, y)`` are our
    ``(x, z)``). Positive definiteness excludes real roots. The roots with
    ``Im mu > 0`` are

    * ``mu = i beta_1, i beta_2`` (``beta > 0``) when ``2 s12 + s66 >= 2 sqrt(s11 s22)``;
      equality is a double root (isotropic: ``mu = i, i``);
    * ``mu = +-a + i b`` when ``2 s12 + s66 < 2 sqrt(s11 s22)``.

    Returns
    -------
    ndarray, shape (2,), complex
        ``mu_1, mu_2`` sorted by real part.
    """
    m = _compliance(material)
    t = np.roots([m.s11, 2 * m.s12 + m.s66, m.s22]).astype(complex)
    mu = np.sqrt(t)
    mu = np.where(mu.imag < 0, -mu, mu)
    return mu[np.lexsort((mu.imag, mu.real))]


def system_matrix(material: Material, k: float) -> np.ndarray:
    r"""``A(k)`` of ``du/dz = A(k) u``, ``u = (U_x, U_z, sigma_xz, sigma_zz)`` (Fourier amplitudes).

    Derivation (compression-positive ``sigma``, so the tension-positive law reads
    ``eps = -S sigma``; ``Delta = s11 s22 - s12^2``)::

        equilibrium    d_x sigma_xx + d_z sigma_xz = 0,   d_x sigma_xz + d_z sigma_zz = 0
        constitutive   d_x U_x = -(s11 sigma_xx + s12 sigma_zz)
                       d_z U_z = -(s12 sigma_xx + s22 sigma_zz)
                       d_z U_x + d_x U_z = -s66 sigma_xz

    With ``d_x -> i k`` the first constitutive line is algebraic,

        sigma_xx = -(i k U_x + s12 sigma_zz) / s11,

    and the other four equations, with ``sigma_xx`` eliminated, are::

        dU_x/dz     = -i k U_z - s66 sigma_xz
        dU_z/dz     =  i k (s12/s11) U_x - (Delta/s11) sigma_zz
        dsigma_xz/dz = -(k^2/s11) U_x + i k (s12/s11) sigma_zz
        dsigma_zz/dz = -i k sigma_xz

            | 0              -i k   -s66   0             |
     A(k) = | i k s12/s11     0      0     -Delta/s11    |
            | -k^2/s11        0      0      i k s12/s11  |
            | 0               0     -i k    0            |

    ``det(A - lambda) = 0`` is ``s11 lambda^4 - (2 s12 + s66) k^2 lambda^2 +
    s22 k^4 = 0``, i.e. ``lambda = i k mu`` with ``mu`` the roots of
    :func:`characteristic_roots` and their conjugates: ``lambda = -|k| p_j`` and
    ``+|k| p_j``, ``p_j = -i mu_j`` (``Re p_j > 0``), two decaying and two growing
    modes. Isotropic (``mu = i, i``) ``A`` is defective at every ``k``
    (``(a + b z) e^{-|k| z}``); at ``k = 0`` it is nilpotent for every material.
    ``A(-k) = conj A(k)`` makes the kernels real.
    """
    return _system_matrices(_compliance(material), np.array([float(k)]))[0]


def _system_matrices(m: OrthotropicElastic, k: np.ndarray) -> np.ndarray:
    """:func:`system_matrix` for every ``k`` of a 1-D array, shape (nk, 4, 4)."""
    ik = 1j * k
    r = m.s12 / m.s11
    A = np.zeros((k.size, 4, 4), dtype=complex)
    A[:, 0, 1] = -ik
    A[:, 0, 2] = -m.s66
    A[:, 1, 0] = ik * r
    A[:, 1, 3] = -(m.s11 * m.s22 - m.s12**2) / m.s11
    A[:, 2, 0] = -(k**2) / m.s11
    A[:, 2, 3] = ik * r
    A[:, 3, 2] = -ik
    return A


def _scaled_matrices(m: OrthotropicElastic, k: np.ndarray) -> np.ndarray:
    """``D^-1 A(k) D`` for each ``k != 0``, ``D = diag(c/|k|, c/|k|, 1, 1)``, shape (nk, 4, 4).

    In these variables (``U -> (|k|/c) U``) ``A = |k| A_1(sign k)``, entries
    ``~ |k|``: the zero-cluster and growth tests of the solver, relative to
    ``||A||``, see the same matrix at every ``k``; ``c = sqrt(s11 s66)``.
    """
    c = np.sqrt(m.s11 * m.s66)
    d = np.ones((k.size, 4))
    d[:, :2] = (c / np.abs(k))[:, None]
    return _system_matrices(m, k) * d[:, None, :] / d[:, :, None]


class ElasticOperator:
    r"""The elastic slab as an operator of :func:`response.bvp.wavenumbers.solve_wavenumbers`.

    It has the members of :class:`response.bvp.wavenumbers.SlabOperator`: per
    wavenumber ``k != 0`` the balanced system ``du/dz = A_s(k) u`` of the scaled
    amplitudes ``u = ((|k|/c) U_x, (|k|/c) U_z, sigma_xz, sigma_zz)``,
    ``A_s = D^-1 A(k) D`` (:func:`system_matrix`, ``D = diag(c/|k|, c/|k|, 1,
    1)``, ``c = sqrt(s11 s66)``), one sub-network with the tractions
    ``(sigma_xz, sigma_zz)`` prescribed on top and, for a rigid base, the
    displacements ``(U_x, U_z)`` at ``z = d``. No mirror symmetry is used and
    no algebraic rows are eliminated.

    The outputs (:meth:`weights`) are the stresses and the displacements::

        sigma_zz = u_4,  sigma_xz = u_3,
        sigma_xx = -(i sign(k) c u_1 + s12 u_4) / s11   (= -(i k U_x + s12 sigma_zz) / s11),
        U_x = (c/|k|) u_1,  U_z = (c/|k|) u_2.

    ``k = 0`` is not an operator wavenumber (``A(0)`` is nilpotent and the
    scaling singular); :func:`elastic_fourier` sets it in closed form.

    Parameters
    ----------
    material : IsotropicElastic or OrthotropicElastic
    bottom : {"rigid", "infinite"}
        A rough rigid base at ``z = d`` (``U_x = U_z = 0``), or none (a
        half-plane, ``depth = np.inf``).
    """

    def __init__(self, material: Material, bottom: Literal["rigid", "infinite"] = "rigid") -> None:
        if bottom not in ("rigid", "infinite"):
            raise ValueError(f"bottom must be 'rigid' or 'infinite', got {bottom!r}")
        self.compliance = _compliance(material)
        self.bottom = bottom

    #: Order of ``A(k)``.
    size = 4

    @property
    def up(self) -> np.ndarray:
        """Bottom-prescribed components: ``(U_x, U_z)`` on a rigid base, none in a half-plane."""
        return _BOTTOM.copy() if self.bottom == "rigid" else np.zeros(0, dtype=int)

    @cached_property
    def blocks(self) -> tuple[Block, ...]:
        """One sub-network: top rows ``(sigma_xz, sigma_zz)``, bottom rows :attr:`up`."""
        up = self.up
        return (Block(np.arange(self.size), _TOP, up, np.arange(_TOP.size), np.arange(up.size)),)

    @property
    def mirror(self) -> MirrorInfo:
        """No mirror map is used (:meth:`fixedpoints.linear.MirrorInfo.none`)."""
        return MirrorInfo.none(1)

    @staticmethod
    def _wavenumbers(k) -> np.ndarray:
        k = np.atleast_1d(np.asarray(k, dtype=float))
        if k.ndim != 1 or not np.all(np.isfinite(k)) or np.any(k == 0):
            raise ValueError(f"k must be finite, non-zero wavenumbers (scalar or 1-D), got {k}")
        return k

    def hh_solve(self, k) -> None:
        """None: no algebraic rows are eliminated (``sigma_xx`` is an output, :meth:`weights`)."""
        return None

    def matrices(self, k, pos: np.ndarray | None = None, X: np.ndarray | None = None) -> np.ndarray:
        """``A_s(k)[pos][:, pos]`` for every ``k``, shape (nk, n, n), complex.

        Parameters
        ----------
        k : float or array_like
            Finite, non-zero wavenumbers.
        pos : ndarray of int, optional
            Components (default all four).
        X : None
            Unused (:meth:`hh_solve` returns None).
        """
        A = _scaled_matrices(self.compliance, self._wavenumbers(k))
        return A if pos is None else A[:, pos][:, :, pos]

    def weights(self, k, X: np.ndarray | None = None) -> np.ndarray:
        """Output weights for ``(sigma_zz, sigma_xz, sigma_xx, U_x, U_z)``, shape (nk, 5, 4).

        Rows as in the class docstring; ``X`` is unused.
        """
        k = self._wavenumbers(k)
        m = self.compliance
        c = np.sqrt(m.s11 * m.s66)
        w = np.zeros((k.size, 5, 4), dtype=complex)
        w[:, 0, 3] = 1.0
        w[:, 1, 2] = 1.0
        w[:, 2, 0] = -1j * np.sign(k) * c / m.s11
        w[:, 2, 3] = -m.s12 / m.s11
        w[:, 3, 0] = w[:, 4, 1] = c / np.abs(k)
        return w


@dataclass(frozen=True, repr=False)
class ElasticFourier(ShortRepr):
    """Fourier amplitudes of the slab response to a unit point force.

    Attributes
    ----------
    k : ndarray, shape (nk,)
        Wavenumbers.
    z : ndarray, shape (nz,)
        Depths.
    u : ndarray, shape (nk, nz, 4), complex
        ``(U_x, U_z, sigma_xz, sigma_zz)`` amplitudes (displacements in units of
        the compliances times ``F``; NaN at ``k = 0`` for ``depth = inf``, where
        the half-plane displacement transform diverges like ``1/|k|``).
    sigma_xx : ndarray, shape (nk, nz), complex
        ``-(i k U_x + s12 sigma_zz) / s11``.
    residual_bc, residual_ode : float
        Largest slab-solver residuals over the wavenumbers solved.
    """

    k: np.ndarray
    z: np.ndarray
    u: np.ndarray
    sigma_xx: np.ndarray
    residual_bc: float
    residual_ode: float


def _validate_geometry(
    depth: float, z: np.ndarray, bottom: str | None
) -> tuple[float, np.ndarray, str]:
    if not (isinstance(depth, float | np.floating) and depth == np.inf):
        depth = positive(depth, "depth")  # finite, or np.inf for a half-plane
    depth = float(depth)
    if bottom is None:
        bottom = "rigid" if np.isfinite(depth) else "infinite"
    choice(bottom, "bottom", ("rigid", "infinite"))
    if (bottom == "infinite") == bool(np.isfinite(depth)):
        raise ValueError(
            f"bottom={bottom!r} does not fit depth={depth}: 'rigid' needs a finite depth, "
            "'infinite' needs depth=np.inf"
        )
    z = depths(z, depth)
    return depth, z, bottom


def elastic_fourier(
    material: Material,
    k: np.ndarray,
    depth: float,
    z: np.ndarray,
    *,
    bottom: Literal["rigid", "infinite"] | None = None,
    workers: int | None = None,
) -> ElasticFourier:
    r"""Amplitudes ``u(k, z)`` of a unit point force on the free top of an elastic slab.

    The wavenumbers ``|k|`` of all ``k != 0`` go through
    :func:`response.bvp.wavenumbers.solve_wavenumbers` on :class:`ElasticOperator`,
    which solves ``du/dz = A(k) u`` (:func:`system_matrix`) with::

        z = 0:  sigma_xz = 0,  sigma_zz = 1          (free surface, unit force)
        z = d:  U_x = U_z = 0                        (bottom="rigid", rough rigid base)
        or      u bounded as z -> inf                (bottom="infinite", depth=np.inf)

    in the balanced variables ``U -> (|k|/c) U``, ``c = sqrt(s11 s66)``, where
    ``A = |k| A_1`` with ``A_1`` independent of ``|k|`` (up to ``sign k``), by
    DISORT-scaled mode matching. Hence the half-plane amplitudes depend on
    ``|k| z`` only: they come from one solve at ``|k| = 1`` on the depths
    ``|k| z``. A rigid slab is solved at each ``|k|`` with
    ``|k| d min Re p_j < BOTTOM_CUT = 50``; above, the bottom alters the
    amplitudes by ``O(e^{-50})`` and the half-plane amplitudes are used. An
    isotropic material (``A`` defective at every ``k``) takes the Schur path of
    :func:`response.bvp.slab.solve_slab`. Negative ``k`` are the complex
    conjugates of ``|k|`` (``A(-k) = conj A(k)``).

    ``k = 0`` (``A(0)`` nilpotent, displacements defined up to rigid motions)
    is set exactly: ``sigma_zz = 1`` (vertical force balance) and
    ``sigma_xz = 0`` (``dsigma_xz/dz = -i k sigma_xx = 0`` and the free top),
    and

    * rigid slab: ``U_x = 0`` (``dU_x/dz = -s66 sigma_xz = 0``, ``U_x(d) = 0``),
      ``U_z = (Delta/s11)(d - z)``, ``sigma_xx = -s12/s11``: the mean horizontal
      strain ``i k U_x`` vanishes (``U_x`` decays exponentially in ``|x|``);
    * half-plane: the amplitudes are functions of ``|k| z``, so their ``k -> 0``
      limit is the surface value ``sigma_xx(k, 0) = p1 p2 = sqrt(s22/s11)`` (1
      for isotropy: ``int sigma_xx dx = F`` for Flamant); ``U`` is NaN.

    Parameters
    ----------
    material : IsotropicElastic or OrthotropicElastic
    k : array_like, shape (nk,)
        Real wavenumbers (any sign; 0 allowed).
    depth : float
        Slab thickness ``d > 0``, or ``np.inf`` for a half-plane.
    z : array_like, shape (nz,)
        Depths in ``[0, depth]``.
    bottom : {"rigid", "infinite"}, optional
        Default: "rigid" for finite ``depth``, "infinite" for ``np.inf``.
    workers : int, optional
        Threads of the wavenumber solve (default: one per usable CPU, at most 8).

    Returns
    -------
    ElasticFourier
    """
    m = _compliance(material)
    depth, z, bottom = _validate_geometry(depth, z, bottom)
    k = real_array(k, "k")
    nonzero = k != 0
    kk = np.abs(k)
    if bottom == "infinite":
        half = nonzero
    else:
        half = kk * depth * float(characteristic_roots(m).imag.min()) >= BOTTOM_CUT
    u = np.zeros((k.size, z.size, 4), dtype=complex)
    sigma_xx = np.zeros((k.size, z.size), dtype=complex)
    residuals = []
    if np.any(half):
        # Half-plane amplitudes depend on |k| z only (A_s(k) = |k| A_1): one solve at
        # |k| = 1 on the depths |k| z; the displacements carry the factor c/|k|.
        zeta = np.outer(kk[half], z).ravel()
        one = solve_wavenumbers(
            ElasticOperator(m, "infinite"), _POINT_FORCE, np.ones(1), zeta, np.inf, workers=workers
        )
        rows = np.stack([one.extra[0], one.extra[1], one.sigma_xz, one.sigma_zz, one.sigma_xx])
        rows = rows[:, 0].reshape(5, -1, z.size)
        rows[:2] /= kk[half][None, :, None]
        u[half] = np.moveaxis(rows[:4], 0, -1)
        sigma_xx[half] = rows[4]
        residuals.append(one)
    slab = nonzero & ~half
    if np.any(slab):
        sol = solve_wavenumbers(
            ElasticOperator(m, bottom), _POINT_FORCE, kk[slab], z, depth, workers=workers
        )
        u[slab, :, 0], u[slab, :, 1] = sol.extra
        u[slab, :, 2], u[slab, :, 3] = sol.sigma_xz, sol.sigma_zz
        sigma_xx[slab] = sol.sigma_xx
        residuals.append(sol)
    negative = k < 0
    u[negative] = u[negative].conj()
    sigma_xx[negative] = sigma_xx[negative].conj()

    zero = ~nonzero
    u[zero, :, 2] = 0.0
    u[zero, :, 3] = 1.0
    if bottom == "rigid":
        u[zero, :, 0] = 0.0
        u[zero, :, 1] = (m.s11 * m.s22 - m.s12**2) / m.s11 * (depth - z)
        sigma_xx[zero] = -m.s12 / m.s11
    else:
        u[zero, :, :2] = np.nan
        sigma_xx[zero] = np.sqrt(m.s22 / m.s11)
    res_bc = max((float(r.residual_bc.max(initial=0.0)) for r in residuals), default=0.0)
    res_ode = max((float(r.residual_ode.max(initial=0.0)) for r in residuals), default=0.0)
    return ElasticFourier(k, z, u, sigma_xx, res_bc, res_ode)


@dataclass(frozen=True, repr=False)
class ElasticKernel(ShortRepr):
    """Stresses ``sigma_ab(x, z)`` of a unit vertical point force (compression positive).

    Attributes
    ----------
    x : ndarray, shape (nx,)
        Horizontal positions (ascending).
    z : ndarray, shape (nz,)
        Depths.
    sigma_zz, sigma_xz, sigma_xx : ndarray, shape (nz, nx)
        Stresses per unit force.
    """

    x: np.ndarray
    z: np.ndarray
    sigma_zz: np.ndarray
    sigma_xz: np.ndarray
    sigma_xx: np.ndarray


def elastic_kernel(
    material: Material,
    depth: float,
    z: np.ndarray,
    *,
    period: float,
    n_x: int,
    bottom: Literal["rigid", "infinite"] | None = None,
    workers: int | None = None,
) -> ElasticKernel:
    r"""Stress kernel of an elastic slab under a unit point force, by inverse FFT.

    On the periodic grid ``x_j = (j - s) h``, ``s = n_x // 2``, ``h = L / n_x``,
    with ``k_m = 2 pi m / L`` (``m = 0 .. n_x // 2``)::

        sigma(x_j, z) = (1/L) sum_{|m| <= n_x/2} sigma_hat(k_m, z) e^{i k_m x_j}
                      = (1/h) irfft_j(sigma_hat(k_m, z) e^{-2 pi i m s / n_x}),

    one inverse real FFT (:func:`response.kernels.fft.irfft`) along ``m``; the
    centring factor is ``(-1)^m`` for even ``n_x``. The amplitudes come from
    :func:`elastic_fourier` (grid as in :func:`response.kernels.build.kernel`, so
    ``period`` and ``n_x`` of a force-chain kernel give the same ``x``). By
    Poisson summation this is the response to a row of forces spaced by ``L``,
    truncated at ``|k| <= pi / h``. Errors:

    * truncation: the amplitudes decay as ``e^{-|k| z min Re p_j}``; the error
      relative to the peak is about ``(K/2) e^{-K}``, ``K = pi z min Re p / h``
      (``h <= z min Re p / 6`` gives ``~1e-7``). At ``z = 0`` the kernel is the
      grid delta ``1/h`` at ``x = 0``.
    * periodic images: a rigid slab's kernel decays like ``e^{-q |x| / d}``
      (``q = O(1)``; ``L = 10 d`` leaves ``~1e-7`` of the peak); a half-plane's
      decays algebraically, and the images (largest at ``x = +-L/2``) add, in
      units of the peak ``2 F/(pi z)`` of ``sigma_zz`` (isotropic), about
      ``(pi^2 - 4) (z/L)^2 = 5.9 (z/L)^2`` to ``sigma_xx``, ``8 (z/L)^3`` to
      ``sigma_xz`` and ``32 (z/L)^4`` to ``sigma_zz``.

    Parameters
    ----------
    material : IsotropicElastic or OrthotropicElastic
    depth : float
        Slab thickness ``d > 0``, or ``np.inf``.
    z : array_like, shape (nz,)
        Depths in ``[0, depth]``.
    period : float
        x-period ``L``.
    n_x : int
        Number of x points (``>= 2``, even or odd).
    bottom : {"rigid", "infinite"}, optional
        See :func:`elastic_fourier`.
    workers : int, optional
        Threads of the wavenumber solve and the FFT (default: one per usable
        CPU, at most 8).

    Returns
    -------
    ElasticKernel
    """
    period = positive(period, "period")
    n_x = integer(n_x, "n_x", lo=2)
    threads = n_workers(workers)
    h = period / n_x
    m = np.arange(n_x // 2 + 1)
    k = 2.0 * np.pi / period * m
    f = elastic_fourier(material, k, depth, z, bottom=bottom, workers=threads)
    if n_x % 2 == 0:
        centre = np.where(m % 2, -1.0, 1.0)
    else:
        centre = np.exp(-2j * np.pi * ((m * (n_x // 2)) % n_x) / n_x)
    spectrum = np.stack([f.u[..., 3], f.u[..., 2], f.sigma_xx]).transpose(0, 2, 1)
    zz, xz, xx = irfft(spectrum * (centre / h), n_x, axis=-1, threads=threads)
    return ElasticKernel((np.arange(n_x) - n_x // 2) * h, f.z, zz, xz, xx)


def _closed_form_grid(x: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    x = real_array(x, "x")
    z = real_array(z, "z")
    if not np.all(z > 0):
        raise ValueError(
            f"z must be > 0 (the closed forms are singular at the surface), got min z = {z.min():g}"
        )
    return x, z


def flamant(x: np.ndarray, z: np.ndarray) -> ElasticKernel:
    r"""Flamant's solution: isotropic half-plane, unit vertical point force.

    Radial stress ``sigma_rr = 2 F cos(theta) / (pi r)`` (compression positive,
    ``theta`` from the downward vertical), so with ``r^2 = x^2 + z^2``::

        sigma_zz = 2 F z^3 / (pi r^4),  sigma_xz = 2 F x z^2 / (pi r^4),
        sigma_xx = 2 F x^2 z / (pi r^4),

    independent of ``nu`` and of plane strain/stress (A. Flamant, C. R. Acad.
    Sci. Paris 114, 1465 (1892); S. P. Timoshenko and J. N. Goodier, *Theory of
    Elasticity*, 3rd ed., McGraw-Hill 1970, sec. 36). ``F = 1``.

    Parameters
    ----------
    x : array_like, shape (nx,)
    z : array_like, shape (nz,)
        Depths ``> 0``.

    Returns
    -------
    ElasticKernel
        Stresses of shape (nz, nx).
    """
    x, z = _closed_form_grid(x, z)
    X, Z = x[None, :], z[:, None]
    f = 2.0 / (np.pi * (X**2 + Z**2) ** 2)
    return ElasticKernel(x, z, f * Z**3, f * X * Z**2, f * X**2 * Z)


def half_plane_kernel(material: Material, x: np.ndarray, z: np.ndarray) -> ElasticKernel:
    r"""Orthotropic half-plane under a unit vertical point force, in closed form.

    Derivation (Airy function ``phi``, :func:`characteristic_roots`). For
    ``k != 0`` the bounded solutions are ``phi_hat = sum_j C_j e^{-p_j |k| z}``
    with ``p_j = -i mu_j`` (``Re p_j > 0``) the roots of
    ``s11 p^4 - (2 s12 + s66) p^2 + s22 = 0``; the top conditions
    ``sigma_zz = -k^2 phi_hat = F``, ``sigma_xz = -i k phi_hat' = 0`` give, with
    ``e_j = e^{-p_j |k| z}`` and ``g = p1 p2 = sqrt(s22/s11)``::

        sigma_zz_hat = F (p2 e_1 - p1 e_2) / (p2 - p1)
        sigma_xx_hat = F g (p2 e_2 - p1 e_1) / (p2 - p1)
        sigma_xz_hat = i sgn(k) F g (e_2 - e_1) / (p2 - p1)

    Inverting with ``(1/pi) Re int_0^inf e^{-(p z - i x) k} dk = (1/pi) Re 1/(p z - i x)``
    and ``(p1 z - i x)(p2 z - i x) = g z^2 - x^2 - i h x z``,
    ``h = p1 + p2 = sqrt((2 s12 + s66)/s11 + 2 g)`` (both real), gives::

        (sigma_zz, sigma_xz, sigma_xx) = (C F / pi) z (z^2, x z, x^2) / D,
        D = s11 x^4 + (2 s12 + s66) x^2 z^2 + s22 z^4
          = s11 |x + mu_1 z|^2 |x + mu_2 z|^2,
        C = s11 g h = sqrt(s22 (2 s12 + s66 + 2 sqrt(s11 s22))).

    This is Lekhnitskii's radial stress distribution for a force normal to the
    edge of an orthotropic half-plane (S. G. Lekhnitskii, *Anisotropic Plates*,
    Gordon and Breach 1968; *Theory of Elasticity of an Anisotropic Body*, Mir
    1981): ``sigma_ab = sigma_r n_a n_b``, ``n = (sin theta, cos theta)``,
    ``sigma_r = C F cos(theta) / (pi r L(theta))``, ``L = s11 sin^4 + (2 s12 +
    s66) sin^2 cos^2 + s22 cos^4``. Isotropic: ``C = 2 s11``, ``D = s11 r^4``,
    Flamant. Also ``int sigma_zz dx = F`` and ``int sigma_xx dx = g F``.

    ``sigma_zz(x)`` at fixed ``z`` peaks where ``D`` is least: at ``x = 0`` if
    ``2 s12 + s66 >= 0``, else at the two points
    ``x = +-z sqrt(-(2 s12 + s66) / (2 s11)) = +-z sqrt(a^2 - b^2)``
    (``mu = +-a + i b``, two peaks iff ``a > b``). As ``b -> 0`` they sharpen into
    two rays ``x = +-a z``, a nearly hyperbolic (wave-like) response.

    Parameters
    ----------
    material : IsotropicElastic or OrthotropicElastic
        The medium: its compliances set ``mu`` and so the peak positions.
    x, z : array_like
        Horizontal positions, shape ``(nx,)``, and depths ``> 0``, shape ``(nz,)``.

    Returns
    -------
    ElasticKernel
        The stresses for ``F = 1``, each of shape ``(nz, nx)``.
    """
    m = _compliance(material)
    x, z = _closed_form_grid(x, z)
    X, Z = x[None, :], z[:, None]
    b = 2 * m.s12 + m.s66
    C = np.sqrt(m.s22 * (b + 2 * np.sqrt(m.s11 * m.s22)))
    f = C / (np.pi * (m.s11 * X**4 + b * X**2 * Z**2 + m.s22 * Z**4))
    return ElasticKernel(x, z, f * Z**3, f * X * Z**2, f * X**2 * Z)
