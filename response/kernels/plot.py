"""Figures of response kernels: heat map, profiles, scaled collapse, peaks against depth.

Every function takes an optional ``ax=`` (a matplotlib Axes) and returns the
Axes it drew into. Without ``ax`` a new :class:`matplotlib.figure.Figure` is
made (no pyplot, so no window opens and no global figure state is kept;
save it with ``ax.figure.savefig(path)``). matplotlib is imported when a
figure is drawn, not with this module. The stress arguments are either
arrays ``x (nx,)``, ``z (nz,)``, ``sigma (nz, nx)`` or a
:class:`response.Kernel` passed as ``x`` (then ``z`` and ``sigma`` are read
from it). Lengths are in units of the mean splitting length ``lambda``;
``sigma_zz`` is per unit transmitted vertical force (units ``1/lambda``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from fixedpoints.validate import boolean, instance, interval, positive, real_array

from .elastic import flamant

if TYPE_CHECKING:
    from matplotlib.axes import Axes

__all__ = ["DIRECTION_STYLES", "heatmap", "profiles", "collapse", "peaks_vs_depth"]

_SIGMA_UNIT = r"$\sigma_{zz}$  [per unit transmitted force, $1/\lambda$]"


def _axes(ax: Axes | None) -> Axes:
    """``ax`` (checked to be a matplotlib Axes), or the Axes of a new figure (no pyplot)."""
    if ax is not None:
        from matplotlib.axes import Axes

        return instance(ax, "ax", Axes)
    from matplotlib.figure import Figure

    return Figure(figsize=(6.4, 4.8)).add_subplot()


def _labelled(ax: Axes, xlabel: str, ylabel: str, title: str | None) -> Axes:
    """Axis labels (with units) and the optional title; returns ``ax``."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title)
    return ax


def _unpack(x, z, sigma):
    if hasattr(x, "sigma_zz"):
        K = x
        return np.asarray(K.x), np.asarray(K.z), np.asarray(K.sigma_zz)
    if z is None or sigma is None:
        raise ValueError("pass x, z and sigma arrays, or a Kernel as the first argument")
    x, z, sigma = np.asarray(x, float), np.asarray(z, float), np.asarray(sigma, float)
    if sigma.shape != (z.size, x.size):
        raise ValueError(f"sigma must have shape (len(z), len(x)) = {(z.size, x.size)}")
    return x, z, sigma


def _nearest(z: np.ndarray, depths: Sequence[float] | None) -> list[int]:
    """Indices of the grid depths ``z`` nearest each of ``depths`` (finite, in
    ``[0, max z]``), or of five spread over ``z``."""
    if depths is None:
        return sorted(set(np.linspace(0, z.size - 1, 5).round().astype(int).tolist()))
    wanted = real_array(depths, "depths", lo=0.0, hi=float(z.max()))
    return sorted({int(np.argmin(np.abs(z - d))) for d in wanted})


def _xlim(xlim: float | None) -> float | None:
    return None if xlim is None else positive(xlim, "xlim")


def heatmap(
    x,
    z=None,
    sigma=None,
    ax: Axes | None = None,
    *,
    xlim: float | None = None,
    floor: float = 1e-3,
    title: str | None = None,
) -> Axes:
    """``sigma_zz(x, z)`` as a heat map, depth downward, logarithmic colours.

    Parameters
    ----------
    x, z, sigma : arrays or Kernel
        See the module notes.
    ax : matplotlib Axes, optional
    xlim : float, optional
        Show ``|x| <= xlim`` (default the whole period).
    floor : float
        Values below ``floor * max(sigma)`` (negative ones included) get the
        lowest colour.
    title : str, optional
    """
    from matplotlib.colors import LogNorm

    x, z, sigma = _unpack(x, z, sigma)
    xlim = _xlim(xlim)
    floor = interval(floor, "floor", 0.0, 1.0, open_lo=True, open_hi=True)
    ax = _axes(ax)
    if xlim is not None:
        keep = np.abs(x) <= xlim
        x, sigma = x[keep], sigma[:, keep]
    top = float(np.max(sigma))
    if not top > 0:
        raise ValueError("sigma has no positive value to draw")
    shown = np.clip(sigma, floor * top, None)
    mesh = ax.pcolormesh(
        x,
        z,
        shown,
        shading="nearest",
        norm=LogNorm(floor * top, top),
        cmap="viridis",
        rasterized=True,
    )
    ax.set_ylim(float(z.max()), 0.0)
    ax.figure.colorbar(mesh, ax=ax, label=_SIGMA_UNIT)
    return _labelled(ax, r"$x$  [$\lambda$]", r"depth $z$  [$\lambda$]", title)


def profiles(
    x,
    z=None,
    sigma=None,
    depths: Sequence[float] | None = None,
    ax: Axes | None = None,
    *,
    xlim: float | None = None,
    title: str | None = None,
) -> Axes:
    """Profiles ``sigma_zz(x)`` at the grid depths nearest ``depths`` (default five)."""
    x, z, sigma = _unpack(x, z, sigma)
    rows, xlim = _nearest(z, depths), _xlim(xlim)
    ax = _axes(ax)
    for i in rows:
        ax.plot(x, sigma[i], label=f"z = {z[i]:g}")
    if xlim is not None:
        ax.set_xlim(-xlim, xlim)
    ax.axhline(0.0, color="0.6", lw=0.5)
    ax.legend(fontsize="small")
    return _labelled(ax, r"$x$  [$\lambda$]", _SIGMA_UNIT, title)


#: Line styles of the slow-mode directions on :func:`collapse`: converged, not converged.
DIRECTION_STYLES = {
    True: {"color": "0.4", "ls": "--", "lw": 0.8, "label": "slow-mode c"},
    False: {"color": "0.65", "ls": ":", "lw": 1.2, "label": "slow-mode c ? (not converged)"},
}


def collapse(
    x,
    z=None,
    sigma=None,
    depths: Sequence[float] | None = None,
    ax: Axes | None = None,
    *,
    directions: Sequence[float] = (),
    converged: Sequence[bool] | None = None,
    xlim: float | None = None,
    title: str | None = None,
    elastic: bool = True,
) -> Axes:
    """Scaled collapse ``z sigma_zz`` against ``x / z``.

    Hyperbolic kernels sharpen onto the slow-mode directions ``x/z = c``
    (drawn as vertical lines from ``directions``); elliptic ones collapse onto a
    single curve of width of order 1. With ``elastic`` the isotropic elastic
    half-plane (Flamant, :func:`response.kernels.elastic.flamant`) is overlaid: its
    collapse ``z sigma_zz = 2 / (pi (1 + (x/z)^2)^2)`` is the same at every
    depth, so hyperbolic and elliptic behaviour can be told apart at a glance.

    Parameters
    ----------
    x, z, sigma : arrays or Kernel
        See the module notes.
    depths : sequence of float, optional
        Depths drawn (the nearest grid depths; default five).
    ax : matplotlib Axes, optional
    directions : sequence of float
        Slow-mode directions ``c``.
    converged : sequence of bool, optional
        Whether each direction converged in the window (default: all). A
        converged one is dashed, labelled ``slow-mode c``; one that did not is
        dotted and lighter, labelled ``slow-mode c ? (not converged)``
        (:data:`DIRECTION_STYLES`), so that the figure, like the report's
        tables, shows which directions to doubt.
    xlim : float, optional
        Show ``|x/z| <= xlim`` (default ``max(3, 1.5 max |c|)``).
    title : str, optional
    elastic : bool
        Overlay the Flamant collapse.

    Raises
    ------
    ValueError
        If ``converged`` does not have one flag per direction.
    """
    flags = [True] * len(directions) if converged is None else list(converged)
    if len(flags) != len(directions):
        raise ValueError(
            f"converged must have one flag per direction: {len(directions)} directions, "
            f"{len(flags)} flags"
        )
    flags = [boolean(f, "converged") for f in flags]
    x, z, sigma = _unpack(x, z, sigma)
    rows, xlim = _nearest(z, depths), _xlim(xlim)
    directions = real_array(directions, "directions", nonempty=False).tolist()
    elastic = boolean(elastic, "elastic")
    ax = _axes(ax)
    for i in rows:
        if z[i] > 0:
            ax.plot(x / z[i], z[i] * sigma[i], label=f"z = {z[i]:g}")
    if elastic:
        u = np.linspace(-6.0, 6.0, 1201)
        ax.plot(
            u,
            flamant(u, np.array([1.0])).sigma_zz[0],
            color="k",
            ls=":",
            lw=1.5,
            label="isotropic elasticity (Flamant)",
        )
    for c, ok in zip(directions, flags, strict=True):
        ax.axvline(c, **DIRECTION_STYLES[ok])
    span = max([3.0] + [1.5 * abs(c) for c in directions]) if xlim is None else xlim
    ax.set_xlim(-span, span)
    handles = dict(zip(*reversed(ax.get_legend_handles_labels()), strict=True))
    ax.legend(handles.values(), handles.keys(), fontsize="small")  # one entry per label
    return _labelled(
        ax,
        r"$x / z$  [dimensionless]",
        r"$z\,\sigma_{zz}$  [per unit transmitted force, dimensionless]",
        title,
    )


def _power_law(ax: Axes, fit, style: str, colour: str) -> None:
    """Draw the fitted power law over its range; one that is not a power law gets no line.

    The legend entry gives the exponent, its error, the range and the rms
    residual of ``ln y``; where the fit fails :attr:`PowerLawFit.power_law`
    (:class:`response.peaks.records.PowerLawFit`) it says so, with the spread of
    the local exponent, and no line is drawn through the data.
    """
    lo, hi = fit.z_range
    text = (
        f"z^{fit.exponent:.3f} +- {fit.exponent_error:.2g} over z = {lo:.3g}..{hi:.3g}, "
        f"rms {fit.residual:.1g}"
    )
    if fit.power_law:
        zf = np.geomspace(lo, hi, 32)
        ax.plot(
            zf, fit.prefactor * zf**fit.exponent, style, color=colour, lw=1, label="  fit " + text
        )
    else:
        ax.plot(
            [],
            [],
            ls="none",
            label=f"  no power law (exponent varies by {fit.exponent_spread:.2g}): {text}",
        )


def peaks_vs_depth(
    tracks, fits: dict | None = None, ax: Axes | None = None, *, title: str | None = None
) -> Axes:
    """Peak positions ``|x|`` and widths against depth on log-log axes, with fitted power laws.

    Parameters
    ----------
    tracks : response.peaks.analysis.PeakTracks
    fits : dict, optional
        ``{track: {"position": PowerLawFit, "width": PowerLawFit}}``: each fit
        is drawn over its ``z_range``, with its exponent, range and residual in
        the legend; a fit that is not a power law (``power_law`` False) is
        listed as such and drawn as no line.
    ax : matplotlib Axes, optional
    title : str, optional
    """
    ax = _axes(ax)
    fits = fits or {}
    labels = list(tracks.labels)
    drawn = 0
    colours = iter(f"C{i}" for i in range(100))
    for t, label in enumerate(labels):
        if label == "left" and "right" in labels:
            continue  # mirror image of a right track
        present = tracks.tracks[t] >= 0
        if present.sum() < 2:
            continue
        col = next(colours)
        zt = tracks.z[present]
        pos = np.abs(tracks.positions(t)[present])
        wid = tracks.widths(t)[present]
        f = fits.get(t, {})
        if label != "central":
            ok = pos > 0
            ax.plot(zt[ok], pos[ok], "o", color=col, ms=3, label=f"|x_peak| ({label})")
            if f.get("position") is not None:
                _power_law(ax, f["position"], "-", col)
        ok = np.isfinite(wid) & (wid > 0)
        ax.plot(zt[ok], wid[ok], "s", color=col, ms=3, mfc="none", label=f"width ({label})")
        if f.get("width") is not None:
            _power_law(ax, f["width"], "--", col)
        drawn += 1
    if drawn:
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.legend(fontsize="x-small")
    else:
        ax.text(
            0.5, 0.5, "no peak tracked at two or more depths", ha="center", transform=ax.transAxes
        )
    return _labelled(
        ax, r"depth $z$  [$\lambda$]", r"peak position $|x|$, width  [$\lambda$]", title
    )
