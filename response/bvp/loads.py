"""Loads on the top surface: which downward chains are injected, and with what footprint.

A load is a perturbation ``u_down(x, 0) = g * phi(x)`` of the downward chain
densities at the top, ``g`` a vector over the downward components of the
transport operator and ``phi`` a unit-area footprint: a point (``w0 = 0``) or a
Gaussian of standard deviation ``w0``, whose Fourier transform is
``phi_hat(k) = exp(-k^2 w0^2 / 2)``.

The force injected through the surface is the traction
``t_a = sum_down f_m n_a cos(theta_n) g`` (``a = x, z``); its vertical part
``t_z = sum f cos^2(theta) g`` is the *injected vertical force*.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fixedpoints.linear import Transport
from fixedpoints.reprs import ShortRepr
from fixedpoints.validate import choice, instance, integer, nonnegative, real, real_array

__all__ = [
    "FOOTPRINT_CUT",
    "LOAD_KINDS",
    "MAX_LOAD",
    "Load",
    "make_load",
    "vertical_magnitude",
]

LOAD_KINDS = ("needle", "needle-f0", "tilted", "proportional")

#: Footprint amplitudes below this are not solved (their stress is zero to rounding).
FOOTPRINT_CUT = 1e-17

#: Largest ``|g|`` of an array load. The slab solver squares amplitudes (residual
#: norms), which overflow beyond ``sqrt(1.8e308) = 1.3e154``. Measured on
#: ``kernel(sixfold(2.0), 10.0, z=[5, 10], load=s * [1, 1])``: up to ``s = 1e150`` the
#: kernel equals that of ``[1, 1]`` to 4e-16 (also at ``s = 1e-300``); ``1e154``
#: overflowed in a product, ``1e200`` gave NaN residuals and ``1e308`` infinite fields.
MAX_LOAD = 1e150


@dataclass(frozen=True, repr=False)
class Load(ShortRepr):
    """A top-surface load.

    Attributes
    ----------
    kind : str
        ``"needle"``, ``"tilted"``, ``"proportional"`` or ``"custom"``.
    g : ndarray
        Injection over the downward components, ordered as ``Transport.down``.
    w0 : float
        Gaussian footprint width (standard deviation, units of ``lambda``); 0 is a point.
    level : int or None
        Strength level of a needle or tilted load.
    angle : float
        Tilt of the injected force from the vertical (radians), tilted loads.
    injected_force : ndarray, shape (2,)
        ``(t_x, t_z)``, the injected traction (force per unit ``phi``).
    """

    kind: str
    g: np.ndarray
    w0: float
    level: int | None
    angle: float
    injected_force: np.ndarray

    def footprint(self, k: np.ndarray) -> np.ndarray:
        """``phi_hat(k) = exp(-k^2 w0^2 / 2)``."""
        return np.exp(-0.5 * (np.asarray(k) * self.w0) ** 2)

    @property
    def k_cut(self) -> float:
        """The wavenumber where the footprint falls to ``FOOTPRINT_CUT``.

        ``sqrt(2 ln(1 / FOOTPRINT_CUT)) / w0``; ``inf`` for a point load (``w0 = 0``).
        """
        return np.sqrt(2.0 * np.log(1.0 / FOOTPRINT_CUT)) / self.w0 if self.w0 > 0 else np.inf


def _stress_level(T: Transport) -> int:
    """Level index (into the window) carrying the most stress ``f_m sum_n P[n, m]``."""
    fp = T.fixed_point
    return int(np.argmax(fp.f * fp.P.sum(axis=0)))


def _traction(T: Transport, g: np.ndarray) -> np.ndarray:
    """``(t_x, t_z) = sum_down f_m n_a cos(theta) g``: the stress weights ``(xz, zz)`` on ``g``."""
    W = T.stress_weights[:, T.active[T.down]]
    return np.array([W[1] @ g, W[0] @ g])


def vertical_magnitude(T: Transport, load: Load) -> float:
    """``sum_down f_m cos^2(theta) |g|``: the vertical force the load's chains would
    inject if none cancelled (what ``injected_force`` is small or not against)."""
    W = T.stress_weights[:, T.active[T.down]]
    return float(W[0] @ np.abs(load.g))


def make_load(
    T: Transport,
    load: str | np.ndarray = "needle",
    *,
    w0: float = 1.0,
    level: int | None = None,
    angle: float = 0.0,
) -> Load:
    """Build a top-surface load for the operator ``T``.

    Parameters
    ----------
    T : Transport
        The transport operator of the fixed point.
    load : {"needle", "needle-f0", "tilted", "proportional"} or array_like
        ``"needle"``: a vertical force, equal injection (``g = 1/2`` each) into
        the two downward directions nearest the vertical (``n = 1`` and
        ``n = n_dirs``) at the strength level ``level``, so the injected
        vertical force is ``f_m cos^2(theta_1)``. By default ``level`` is the
        level of the window whose chains carry most of the background stress
        (``f_m sum_n Pbar[n, m]`` largest): the load then perturbs the chains
        that carry the state's force, not ones it hardly has. ``"needle-f0"``:
        the same needle at the level ``m = 0`` (chains of the unit strength
        ``f0``); it takes no ``level``.
        ``"tilted"``: the same two chains with weights ``(1 +- t)/2``,
        ``t = tan(angle) / tan(theta_1)``, so that the injected force points
        ``angle`` away from the vertical (towards ``+x`` for ``angle > 0``);
        needs ``|angle| <= theta_1``. ``"proportional"``: ``g`` proportional to
        the fixed point's own downward densities ``Pbar``. An array: either a
        vector over ``T.down`` or a ``(n_dirs, n_levels)`` array that vanishes
        on every non-downward chain.
    w0 : float
        Footprint width ``>= 0`` (units of ``lambda``; default 1).
    level : int, optional
        Strength level ``m`` of a ``"needle"`` or ``"tilted"`` load; default the
        level of the window carrying most stress. Refused with the other loads,
        which do not use it.
    angle : float
        Tilt (radians) of a ``"tilted"`` load. Any other load is vertical or
        fixed by ``g``: a non-zero ``angle`` is refused with it.

    Raises
    ------
    TypeError
        For a ``T`` that is no :class:`~fixedpoints.linear.Transport`, or a
        number (``w0``, ``level``, ``angle``) or load entry of the wrong type.
    ValueError
        For an unknown kind, a level outside the window, an impossible tilt,
        a ``level`` or ``angle`` the chosen load does not use, a negative or
        non-finite ``w0``, NaN in a load, an array load above
        :data:`MAX_LOAD`, or a load on upward or horizontal chains.
    """
    instance(T, "T", Transport)
    fp, star = T.fixed_point, T.fixed_point.star
    w0 = nonnegative(w0, "w0")
    angle = real(angle, "angle")
    if level is not None:
        level = integer(level, "level")
    M = fp.n_levels
    down_flat = T.active[T.down]
    if isinstance(load, str):
        choice(load, "load", LOAD_KINDS)
    _unused_options(load if isinstance(load, str) else None, level, angle)
    if isinstance(load, str):
        if load == "proportional":
            g = fp.P.ravel()[down_flat].copy()
            return Load("proportional", g, w0, None, 0.0, _traction(T, g))
        if load == "needle-f0":
            level = 0
        if level is None:
            li = _stress_level(T)
        else:
            if not fp.m[0] <= level <= fp.m[-1]:
                raise ValueError(
                    f"level must lie in the window [{fp.m[0]}, {fp.m[-1]}], got {level}"
                )
            li = int(level - fp.m[0])
        weights = np.array([0.5, 0.5])
        load = "needle" if load == "needle-f0" else load
        if load == "tilted":
            theta1 = star.theta[0]
            if not (np.isfinite(angle) and abs(angle) <= theta1 + 1e-12):
                raise ValueError(
                    f"angle must satisfy |angle| <= theta_1 = {theta1:.6g} rad (the needle "
                    f"chains' direction), got {angle}"
                )
            t = np.tan(angle) / np.tan(theta1)
            weights = np.array([0.5 * (1 + t), 0.5 * (1 - t)])
        full = np.zeros(star.n_dirs * M)
        first, last = star.needle_directions()
        full[first * M + li] = weights[0]
        full[last * M + li] = weights[1]
        g = full[down_flat]
        return Load(load, g, w0, int(fp.m[li]), angle, _traction(T, g))

    arr = real_array(load, "load", ndim=None)
    if arr.ndim == 1:
        if arr.shape != (T.down.size,):
            raise ValueError(
                f"a load vector must have one entry per downward chain ({T.down.size}), "
                f"got shape {arr.shape}"
            )
        g = arr.copy()
    elif arr.shape == (star.n_dirs, M):
        flat = arr.ravel()
        mask = np.ones(flat.size, dtype=bool)
        mask[down_flat] = False
        if np.any(flat[mask] != 0):
            raise ValueError(
                "load may only inject downward chains (cos theta > 0); it has non-zero "
                "entries on upward or horizontal chains"
            )
        g = flat[down_flat].copy()
    else:
        raise ValueError(
            f"load array must have shape ({T.down.size},) or ({star.n_dirs}, {M}), got {arr.shape}"
        )
    if not np.any(g):
        raise ValueError("load is identically zero")
    if np.abs(g).max() > MAX_LOAD:
        raise ValueError(
            f"load entries must have |g| <= MAX_LOAD = {MAX_LOAD:g} (beyond it the slab "
            f"solver's squared amplitudes overflow), got |g| up to {np.abs(g).max():g}; the "
            "normalised kernel does not depend on the scale of g: divide it by its largest entry"
        )
    return Load("custom", g, w0, None, 0.0, _traction(T, g))


def _unused_options(kind: str | None, level: int | None, angle: float) -> None:
    """Refuse a ``level`` or non-zero ``angle`` that the load ``kind`` (None: an array) does
    not use.

    Only ``"needle"`` and ``"tilted"`` take a level and only ``"tilted"`` an angle
    (``"needle-f0"`` is the needle at ``m = 0``, ``"proportional"`` and array loads
    are fixed by their ``g``): ignoring either would compute another load than the
    one asked for. ``angle = 0`` is the vertical force every other load has.
    """
    given = "an array" if kind is None else repr(kind)
    if level is not None and kind not in ("needle", "tilted"):
        raise ValueError(
            f"level applies to load='needle' or 'tilted' only, got level = {level} with "
            f"load = {given}"
        )
    if angle != 0 and kind != "tilted":
        raise ValueError(
            f"angle applies to load='tilted' only, got angle = {angle:g} with load = {given}"
        )
