"""The far field: the kernel at large depth from the slow modes alone.

Deep in the slab every fast mode has decayed (``Re lambda`` of order one at
``k = 0``) and the wavenumbers that matter are ``k ~ z^(-1/2)`` (hyperbolic) or
``k ~ 1/z`` (elliptic), where each slow mode ``j`` contributes
``sigma_hat_zz(k, z) = A_j e^{lambda_j(k) z}`` with ``A_j`` its load amplitude
as ``k -> 0`` (:attr:`response.modes.records.SlowMode.sigma_zz`, real part; the
imaginary part is ``O(k)``). With the kernel's convention
``sigma(x) = (1/2 pi) integral sigma_hat(k) e^{i k x} dk`` and ``xi = x - c z``:

* hyperbolic, ``lambda = -i c k - D k^2``, under the footprint
  ``phi_hat = e^{-k^2 w0^2 / 2}``: a drifting Gaussian of variance
  ``s^2 = 2 D z + w0^2``, ``sigma_zz = A e^{-xi^2 / 2 s^2} / sqrt(2 pi s^2)``;
* elliptic, ``lambda = -i c k - b |k|``: a Poisson (Cauchy) profile
  ``sigma_zz = A (b z / pi) / (xi^2 + b^2 z^2)`` (the footprint changes it by
  ``O((w0 / b z)^2)``, beyond the far field's order, and is left out);
* a double elliptic root (two top modes of one sub-network with the same
  ``c`` and ``b`` to :data:`DEGENERATE_RTOL`, the isotropic states' Jordan
  pairs): ``(alpha + beta |k| z) e^{lambda z}``, ``alpha = A_1 + A_2``,
  ``beta = sum_j A_j (lambda_j - lambda_mean) / k`` at the amplitudes'
  wavenumber, whose second term is ``beta (z / pi) (b^2 z^2 - xi^2) /
  (xi^2 + b^2 z^2)^2`` (Flamant's ``e^{-|k| z}(1 + |k| z)`` for ``alpha = beta``).

The shear and horizontal stresses follow mode by mode from force balance,
``d_z sigma_zz + d_x sigma_xz = 0`` and ``d_z sigma_xz + d_x sigma_xx = 0``:
``sigma_hat_xz = (i lambda / k) sigma_hat_zz``, ``sigma_hat_xx = (i lambda / k)^2
sigma_hat_zz``. Profiles are on the infinite line (no periodic images), normalised
as :func:`response.kernel` normalises: per unit transmitted vertical force,
``sum_j A_j``, so that ``integral sigma_zz dx = 1``. The error is that of the
asymptotics: ``O(z^(-1/2))`` relative for a hyperbolic mode (the ``O(k)`` part of
``A_j``, the ``k^3`` term of ``lambda``), measured against :func:`response.kernel`
in docs/numerics.rst ("The far field").

It is the response of a top-loaded *half space*. A slab of depth ``d`` (what
:func:`response.kernel` solves, rigid bottom by default) differs from it where
the bottom is felt at every depth, and :func:`far_field` warns there
(:class:`~response.kernels.result.KernelWarning`): bottom-controlled slow modes
carry what the bottom reflects (8-fold ``j = 3``: the half space transmits 0.651 of
the injected force, slabs of depth 100 and 300 0.757), and elliptic modes feel the
bottom at ``k < 1 / d``, and the half space may transmit nothing as ``k -> 0``.

Where the top modes are elliptic, the force must reach the far field: the top slow
modes' share of the injected force, solved afresh at two wavenumbers by an ordered
Schur basis (:mod:`response.kernels.farshare`), must be conserved as ``k -> 0``
(:data:`SHARE_RTOL`), and :func:`far_field` raises :class:`NoTransmissionError`
where it is not. Every purely elliptic member measured fails it, its share
vanishing as ``k``: the 8-fold isotropic state (``1.095 k`` at ``k = 1e-5 .. 1e-3``,
against the slab's 0.776 at depths 100 and 300), the 12-fold (``37.7 k`` below
``k = 1e-4``) and the 16-fold at the cutoff 1e-4 (0.729 at the modes' ``k =
5.9e-4``, -3.98 at ``1e-3``, 1.17 at ``1e-5``, ``2.8e5 k`` below ``1e-6``, where the
amplitudes' sum had given transmitted fractions of -8 to 1.1), and ``j = 2`` (12-fold,
and 16-fold at the cutoff 1e-4: ``3.3e2 k``, ``6.0e4 k``).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

from fixedpoints.fixedpoint import FixedPoint
from fixedpoints.linear import transport
from fixedpoints.validate import instance, nonnegative, real_array, size_limit
from response.bvp.loads import make_load
from response.modes.records import SlowModes
from response.modes.slow import slow_modes

from .build import MIN_TRANSMITTED
from .farshare import slow_share
from .planning import MAX_GRID_POINTS, MAX_X_POINTS
from .result import Kernel, KernelErrors, KernelSettings, KernelWarning, NoTransmissionError

__all__ = [
    "BLOCK_POINTS",
    "DEGENERATE_RTOL",
    "POINTS_PER_WIDTH",
    "SHARE_RTOL",
    "SHARE_STEP",
    "far_field",
]

#: Two top-controlled elliptic modes of one sub-network whose ``c`` (absolute) and ``b``
#: (relative) agree to this are one double root (the ``rtol`` of :func:`response.slow_modes`:
#: the 12-fold isotropic pairs agree to 2e-6, the distinct 8-fold isotropic ones differ by 0.16).
DEGENERATE_RTOL = 1e-3

#: A member with elliptic top modes has a far field only where the top slow modes' share of
#: the injected force is conserved as ``k -> 0``: their amplitudes' sum, at ``k_1`` (the
#: smallest wavenumber of the amplitudes), and the share at ``k_1 / SHARE_STEP`` solved
#: afresh (:func:`response.kernels.farshare.slow_share`, which is that sum at ``k_1``: to
#: 6e-15 on 8-fold ``j = 1``, 1e-7 on the 16-fold isotropic state at the cutoff 1e-4)
#: must agree to ``SHARE_RTOL`` (relative), and so must the share at the wavenumber of the
#: shallowest depth (:func:`_check_depths`). ``SHARE_RTOL`` is the far field's own error
#: against :func:`response.kernel` (5.2e-2 at ``z = 500`` on 8-fold ``j = 1``,
#: tests/test_farfield.py): a share off by less is within what the far field leaves out.
#: A conserved share moves by ``O(k_1)`` (8-fold ``j = 1``: 1.4e-11 from ``k = 4.1e-6``
#: to ``4.1e-7``; 16-fold ``j = 1``, ``K = 0.5`` at the cutoff 1e-4, hyperbolic and
#: elliptic modes: 2.4e-3 from ``2.0e-6`` to ``1e-6``); one that vanishes as ``k``
#: (every purely elliptic member measured: the 8-, 12- and 16-fold isotropic states and
#: ``j = 2``) moves by ``1 - 1 / SHARE_STEP = 68 %``. The step keeps the slow eigenvalues
#: ``SHARE_STEP^2 = 10`` times farther from the zero floor than the amplitudes' rule asks.
SHARE_RTOL, SHARE_STEP = 5e-2, math.sqrt(10.0)

#: Default x spacing: this many points per width (``s`` or ``b z``) of the narrowest profile.
POINTS_PER_WIDTH = 8

#: Default x extent: this many widths beyond the outermost drift ``|c| z`` (Gaussians, which
#: leave 1e-15 of their force outside), or this many times ``b z`` (Poisson profiles, which
#: leave ``2 / (pi 100)`` = 6e-3 of theirs at the deepest depth: pass ``x`` for more).
GAUSS_WIDTHS, POISSON_WIDTHS = 8.0, 100.0

#: The profiles are evaluated on blocks of depths of about this many points (at least one
#: depth), so that each block's temporaries stay in the CPU caches: the same arithmetic,
#: identical results. Measured on the 8-fold isotropic member (four Poisson profiles, 100
#: depths x 18,842 points): 0.98 s at once, 0.38 s in blocks of 8,192 points, 0.36 s of
#: 32,768, 0.63 s of 131,072 (load 4.6 on 2 cores; benchmarks/far_field.py).
BLOCK_POINTS = 32768


@dataclass(frozen=True)
class _Term:
    """One far-field profile: ``kind`` "gauss" (rate ``D``), "poisson" or "double" (rate ``b``)."""

    kind: str
    c: float
    rate: float
    amplitude: float
    beta: float = 0.0


def far_field(
    fixed_point: FixedPoint,
    z: float | np.ndarray,
    *,
    x: np.ndarray | None = None,
    load: str | np.ndarray = "needle",
    cutoff: float | None = None,
    w0: float = 1.0,
    modes: SlowModes | None = None,
) -> Kernel:
    """The kernel at large depth from the slow modes alone (see the module notes).

    Parameters
    ----------
    fixed_point : FixedPoint
        An admissible fixed point.
    z : float or array_like
        Depths ``> 0`` (units of ``lambda``); the far field holds where every
        fast mode has decayed and ``z`` is large against ``1 / k_valid``.
    x : array_like, optional
        Horizontal positions (finite, increasing, uniform spacing for
        ``period`` and ``dx`` to mean anything); default a uniform grid of
        :data:`POINTS_PER_WIDTH` points per width of the narrowest profile,
        over the widest (at most ``MAX_X_POINTS``).
    load : str or ndarray, keyword-only
        The top load, as in :func:`response.slow_modes` (default the needle).
    cutoff : float, optional, keyword-only
        The weak-chain cutoff ``f_min`` (units of ``f0``), as in :func:`response.slow_modes`.
    w0 : float, keyword-only
        Gaussian footprint width, as in :func:`response.kernel` (default 1;
        exact for the Gaussians, left out of the Poisson profiles).
    modes : SlowModes, optional, keyword-only
        ``slow_modes(fixed_point, load=load, cutoff=cutoff)`` if already
        computed: then no slow modes are computed (the far field at any depths
        costs one slow-mode call).

    Returns
    -------
    Kernel
        ``sigma_zz, sigma_xz, sigma_xx`` of shape ``(n_z, n_x)`` per unit
        transmitted vertical force; ``transmitted`` the slow modes' share of
        the injected force; ``settings.far_field`` True, ``settings.grid`` None,
        no wavenumbers (``k`` empty, ``spectrum`` None, ``grids`` empty);
        ``errors.force_balance`` the spread over depth of ``integral sigma_zz dx``
        on the x grid (the tails it leaves out), ``periodic_images`` 0 (no
        images), ``residual_bc``, ``residual_ode`` NaN (no slab solved), the
        window's None (the slow modes carry their own window check:
        ``modes.converged``).

    Raises
    ------
    TypeError, ValueError
        For bad arguments (as :func:`response.slow_modes`; ``z <= 0``, an
        ``x`` that is not finite and increasing, ``modes`` of another fixed
        point or cutoff), a top-controlled mode that is ill-posed (its far
        field grows) or resolved on no ladder point (without a perturbative
        ``D``), elliptic top modes whose share of the force at the shallowest
        depth's wavenumber is not their ``k -> 0`` share (``SHARE_RTOL``; the
        far field does not hold at that depth), a default x grid beyond
        ``MAX_X_POINTS`` or profiles beyond ``MAX_GRID_POINTS`` (as
        :func:`response.kernel`).
    NoTransmissionError
        When the slow modes transmit less than ``MIN_TRANSMITTED`` of the
        injected force (as :func:`response.kernel`), and for elliptic top modes
        whose share of it is not conserved as ``k -> 0`` (:data:`SHARE_RTOL`:
        it vanishes with ``k``, so that no force reaches the far field).

    Warns
    -----
    KernelWarning
        Where the far field, the response of a top-loaded half space, is
        measured not to approximate a slab's kernel: members with
        bottom-controlled slow modes (a slab's bottom reflects into them) and
        with elliptic modes (the module notes).
    """
    instance(fixed_point, "fixed_point", FixedPoint)
    z = real_array(z, "z", ndim=1)
    if not np.all(z > 0):
        raise ValueError(f"z must be > 0 (depths below the top), got min z = {z.min():g}")
    w0 = nonnegative(w0, "w0")
    if modes is None:
        modes = slow_modes(fixed_point, load=load, cutoff=cutoff)
    instance(modes, "modes", SlowModes)
    own = modes.fixed_point
    if own.label != fixed_point.label or own.star != fixed_point.star:
        raise ValueError(f"modes must be those of {fixed_point.label}, got {own.label}'s")
    if modes.cutoff != (None if cutoff is None else float(cutoff)):
        raise ValueError(f"modes were computed with cutoff = {modes.cutoff}, not cutoff = {cutoff}")
    terms = _terms(modes)
    _check_share(modes)
    _check_depths(modes, terms, float(z.min()), w0)
    _warn_half_space(modes)
    total = sum(t.amplitude for t in terms)
    fraction = total / modes.injected_force if modes.injected_force else math.nan
    if not abs(fraction) >= MIN_TRANSMITTED:
        raise NoTransmissionError(
            f"{own.label}: the slow modes transmit {fraction:.3g} of the injected force, "
            f"below MIN_TRANSMITTED = {MIN_TRANSMITTED:g}: no far field per unit transmitted "
            "force exists"
        )
    x = _default_x(terms, z, w0) if x is None else _given_x(x)
    size_limit(
        z.size * x.size,
        MAX_GRID_POINTS,
        "the far field's profiles (depths times x points)",
        why="the kernels' limit on their profiles",
        change="pass fewer depths or a coarser x",
        unit="points",
    )
    fields = np.zeros((3, z.size, x.size))
    rows = max(1, BLOCK_POINTS // x.size)
    for start in range(0, z.size, rows):
        block = slice(start, start + rows)
        for t in terms:
            _add_profile(fields[:, block], t, x[None, :], z[block, None], w0)
    fields /= total
    dx = float(x[1] - x[0]) if x.size > 1 else math.nan
    integral = np.trapezoid(fields[0], x, axis=-1)
    T = transport(own)
    errors = KernelErrors(
        force_balance=float(np.ptp(integral)) if x.size > 1 else math.nan,
        periodic_images=0.0,
        residual_bc=math.nan,
        residual_ode=math.nan,
    )
    settings = KernelSettings(
        grid=None,
        period=float(x[-1] - x[0] + dx) if x.size > 1 else math.nan,
        n_x=int(x.size),
        dx=dx,
        bands=(),
        n_k_solved=0,
        n_schur=0,
        window=tuple(int(m) for m in modes.windows[0]),
        matrix_size=T.size,
        subnetworks=tuple(len(s) for s in T.subnetworks),
        rtol=math.nan,
        cutoff=modes.cutoff,
        far_field=True,
    )
    return Kernel(
        fixed_point=own,
        load=make_load(T, load, w0=w0),
        depth=float(z.max()),
        x=x,
        z=z,
        sigma_zz=fields[0],
        sigma_xz=fields[1],
        sigma_xx=fields[2],
        transmitted=float(fraction),
        period=settings.period,
        k=np.zeros(0),
        errors=errors,
        settings=settings,
        spectrum=None,
        grids=[],
    )


def _terms(S: SlowModes) -> list[_Term]:
    """The far-field profiles of the top-controlled modes (double elliptic roots paired).

    Raises
    ------
    ValueError
        For an ill-posed top-controlled mode (anti-diffusive: no far field), and for one
        that no ladder point resolves and perturbation theory does not replace (its kind
        and ``D`` or ``b`` are not reliable, :attr:`response.modes.records.SlowMode.resolved`:
        the 28-fold isotropic state at the cutoff 1e-6, 20 slow modes below ten times its
        zero floor 3.1e-3, had a far field transmitting 1.78 of the injected force).
    """
    bad = [m for m in S.top if m.kind == "ill-posed"]
    if bad:
        raise ValueError(
            f"{S.fixed_point.label}: the top-controlled mode(s) c = "
            f"{', '.join(f'{m.c:.4g}' for m in bad)} are ill-posed (D or b < 0): their "
            "far field grows with depth"
        )
    blind = [m for m in S.top if not m.resolved and not np.isfinite(m.D_pt)]
    if blind:
        raise ValueError(
            f"{S.fixed_point.label}: the top-controlled mode(s) c = "
            f"{', '.join(f'{m.c:.4g}' for m in blind)} are resolved on no ladder point (zero "
            f"floor {max(S.zero_floor):.3g}) and have no perturbative D: their kind and D or b, "
            "and so their far field, are not reliable"
        )
    terms, used = [], set()
    top = list(S.top)
    for i, m in enumerate(top):
        if i in used:
            continue
        if m.kind == "hyperbolic":
            terms.append(_Term("gauss", m.c, m.D, m.sigma_zz.real))
            continue
        twin = next(
            (
                j
                for j in range(i + 1, len(top))
                if j not in used
                and top[j].kind == "elliptic"
                and top[j].subnetwork == m.subnetwork
                and abs(top[j].c - m.c) <= DEGENERATE_RTOL
                and abs(top[j].b - m.b) <= DEGENERATE_RTOL * abs(m.b)
            ),
            None,
        )
        if twin is None:
            terms.append(_Term("poisson", m.c, m.b, m.sigma_zz.real))
            continue
        used.add(twin)
        pair = (m, top[twin])
        at = int(np.argmin(np.abs(np.asarray(m.k) - m.sigma_k)))
        lam = np.array([p.eigenvalues[at] for p in pair])
        A = np.array([p.sigma_zz for p in pair])
        beta = np.sum(A * (lam - lam.mean())) / m.k[at]
        c = float(np.mean([p.c for p in pair]))
        b = float(np.mean([p.b for p in pair]))
        terms.append(_Term("double", c, b, float(A.sum().real), float(beta.real)))
    return terms


def _check_share(S: SlowModes) -> None:
    """Refuse elliptic top modes whose share of the injected force is not conserved as ``k -> 0``.

    The far field is the ``k -> 0`` limit: per unit transmitted force, it needs the
    top slow modes' share ``alpha(k)`` of :func:`response.kernels.farshare.slow_share`
    to have a limit other than 0. The amplitudes' sum (``alpha(k_1)``, ``k_1`` the
    smallest ``sigma_k`` of the top modes; a sub-network whose amplitudes were taken at a
    larger ``sigma_k`` enters with them) is compared with ``alpha(k_1 / SHARE_STEP)``
    (:data:`SHARE_RTOL`). Hyperbolic members are not checked (their far field is
    measured against :func:`response.kernel`, docs/numerics.rst): the dense Schur
    decomposition of every sub-network that is no mirror image would cost more than
    their far field.

    Raises
    ------
    NoTransmissionError
        Where the two shares differ by more than :data:`SHARE_RTOL`.
    ValueError
        Where the shares cannot be solved (the decaying modes are not what the top
        prescribes at ``k_1 / SHARE_STEP``).
    """
    if not any(m.kind == "elliptic" for m in S.top):
        return
    k1 = min(m.sigma_k for m in S.top)
    total = S.transmitted.real / S.injected_force
    try:
        late = slow_share(S, k1 / SHARE_STEP)
    except ValueError as exc:
        raise ValueError(f"the far field's force conservation cannot be checked: {exc}") from exc
    if abs(late.alpha - total) > SHARE_RTOL * max(abs(total), abs(late.alpha)):
        raise NoTransmissionError(
            f"{S.fixed_point.label}: the top slow modes' share of the injected force is not "
            f"conserved as k -> 0: {total:.4g} at k = {k1:.3g} (their amplitudes' sum), "
            f"{late.alpha:.4g} at k = {late.k:.3g} (solved afresh by an ordered Schur basis): "
            "the elliptic modes' share of the top-loaded half space vanishes with k, so no "
            "far field per unit transmitted force exists"
        )


def _check_depths(S: SlowModes, terms: list[_Term], z_min: float, w0: float) -> None:
    """Refuse a far field of elliptic top modes at depths whose wavenumbers it does not reach.

    The profile at depth ``z`` is made of the wavenumbers ``k <~ 1 / w`` of its widths
    ``w`` (``b z``, ``sqrt(2 D z + w0^2)``); the amplitudes are the ``k -> 0`` ones, so the
    top slow modes' share at ``k_z = 1 / w_min(z_min)``, the largest wavenumber of the
    shallowest depth, must be their sum to :data:`SHARE_RTOL`. Measured on the 16-fold
    ``j = 1``, ``K = 0.5`` member at the cutoff 1e-4 (hyperbolic and elliptic top modes,
    its share conserved below ``k = 2e-6``: 0.9252, 0.9230 at ``1e-6``): 1.471, 1.586,
    1.471 and 1.450 at ``k = 1e-5 .. 1e-2`` (examples/farfield_share.py), so that no
    depth ``z <= 1e5`` is in its far field (refused at ``z = 1e4``: 1.461 at ``k =
    4.6e-3``; at ``z = 1e7``, 0.885 at ``k = 4.6e-6``, 4.3 % off, holds). Checked where
    :func:`_check_share` is, and only where ``k_z`` is above the amplitudes' ``k_1``.

    A ``k_z`` beyond the modes' ladder (their largest ``k``) is refused unsolved: the
    40-fold ``j = 2`` member at the cutoff 1e-6 has a profile of width 3e-4 at ``z = 1e3``
    (``k_z = 3.3e3``), whose share took 53 s to solve.

    Raises
    ------
    ValueError
        Where the share at ``k_z`` differs from the amplitudes' sum, or cannot be solved,
        or ``k_z`` is beyond the ladder.
    """
    if not any(m.kind == "elliptic" for m in S.top):
        return
    k_z = 1.0 / min(float(_widths(t, np.array([z_min]), w0)[0]) for t in terms)
    if k_z <= min(m.sigma_k for m in S.top):
        return
    ladder = max(max(m.k) for m in S.top)
    if k_z > ladder:  # beyond the wavenumbers the slow modes were fitted on: not solved
        raise ValueError(
            f"{S.fixed_point.label}: the far field does not hold at z = {z_min:g}: its "
            f"wavenumber k = {k_z:.3g} (one over its narrowest profile's width) is beyond the "
            f"slow modes' ladder (k <= {ladder:.3g}): pass deeper depths"
        )
    total = S.transmitted.real / S.injected_force
    try:
        share = slow_share(S, k_z).alpha
    except ValueError as exc:
        share, why = math.nan, f" (not solved: {exc})"
    else:
        why = ""
    if not abs(share - total) <= SHARE_RTOL * max(abs(total), abs(share)):
        raise ValueError(
            f"{S.fixed_point.label}: the far field does not hold at z = {z_min:g}: the top slow "
            f"modes' share of the injected force at its wavenumber k = {k_z:.3g} (one over "
            f"its narrowest profile's width) is {share:.4g}{why}, their k -> 0 share "
            f"{total:.4g}: pass deeper depths"
        )


def _warn_half_space(S: SlowModes) -> None:
    """A :class:`KernelWarning` where the half-space far field is not a slab's kernel.

    Measured against :func:`response.kernel` (docs/numerics.rst, "The far field"):
    bottom-controlled slow modes carry what a slab's bottom reflects at every depth
    (8-fold ``j = 3``: transmitted 0.651 in the half space, 0.757 in slabs of depth
    100 and 300); elliptic modes feel the bottom at ``k < 1 / d`` whatever the depth,
    and the half space's share of the force may vanish with ``k`` (8-fold isotropic:
    ``1.09 k``, against 0.776 in the slabs).
    """
    why = []
    if any(m.side == "bottom" for m in S):
        why.append("it has bottom-controlled slow modes, which carry what a slab's bottom reflects")
    if any(m.kind == "elliptic" for m in S.top):
        why.append(
            "it has elliptic modes, which feel a slab's bottom at every depth, and the half "
            "space's share of the force may vanish with k (8-fold isotropic: 1.09 k)"
        )
    if why:
        warnings.warn(
            f"{S.fixed_point.label}: the far field is the top-loaded half space's and does not "
            f"approximate a slab's kernel here: {'; '.join(why)} (transmitted "
            f"{S.transmitted.real / S.injected_force:.3g} of the injected force)",
            KernelWarning,
            stacklevel=3,
        )


def _add_profile(out: np.ndarray, t: _Term, x: np.ndarray, z: np.ndarray, w0: float) -> None:
    """Add ``(sigma_zz, sigma_xz, sigma_xx)`` of one term (unnormalised) to ``out``,
    shape ``(3, n_z, n_x)``, for ``x`` of shape ``(1, n_x)`` and ``z`` of ``(n_z, 1)``."""
    xi = x - t.c * z
    if t.kind == "gauss":
        s2 = 2.0 * t.rate * z + w0**2
        g = np.exp(-(xi**2) / (2.0 * s2)) * (t.amplitude / np.sqrt(2.0 * np.pi * s2))
        # i lambda / k = c - i D k  ->  c - D d/dx on the profile, d/dx g = -(xi / s^2) g.
        u = t.c + t.rate * xi / s2
        out[0] += g
        out[1] += u * g
        out[2] += (u**2 - t.rate**2 / s2) * g
        return
    y = t.rate * z
    inv = 1.0 / (np.pi * (xi**2 + y**2))
    # The Poisson kernel P = y inv and its conjugate Q = xi inv; i lambda / k = c - i b sgn k,
    # and the Hilbert transform (-i sgn k) takes P to Q.
    terms = [(t.amplitude, y * inv, xi * inv)]
    if t.kind == "double":  # |k| z e^{-b |k| z} and its Hilbert pair
        inv2 = np.pi * inv**2 * z
        terms.append((t.beta, (y**2 - xi**2) * inv2, (2.0 * y) * xi * inv2))
    c, b = t.c, t.rate
    for a, p, q in terms:
        out[0] += a * p
        out[1] += (a * c) * p + (a * b) * q
        out[2] += (a * (c**2 - b**2)) * p + (2.0 * a * c * b) * q


def _widths(t: _Term, z: np.ndarray, w0: float) -> np.ndarray:
    return np.sqrt(2.0 * t.rate * z + w0**2) if t.kind == "gauss" else t.rate * z


def _default_x(terms: list[_Term], z: np.ndarray, w0: float) -> np.ndarray:
    """Uniform x: :data:`POINTS_PER_WIDTH` per narrowest width, over the widest extent."""
    dx = min(float(np.min(_widths(t, z, w0))) for t in terms) / POINTS_PER_WIDTH
    spread = {"gauss": GAUSS_WIDTHS}
    half = max(
        float(np.max(abs(t.c) * z + spread.get(t.kind, POISSON_WIDTHS) * _widths(t, z, w0)))
        for t in terms
    )
    n = 2 * math.ceil(half / dx)
    size_limit(
        n,
        MAX_X_POINTS,
        "the far field's default x grid",
        why="the kernels' limit on one depth's x grid",
        change="pass x, or depths closer together (it resolves the shallowest over the widest)",
        unit="points",
    )
    return (np.arange(n) - n // 2) * dx


def _given_x(x: object) -> np.ndarray:
    x = real_array(x, "x", ndim=1)
    if x.size > 1 and not np.all(np.diff(x) > 0):
        raise ValueError("x must be increasing")
    return x
