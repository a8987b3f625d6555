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

__all__ = ["heatmap", "profiles", "collapse", "peaks_vs_depth"]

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


def collapse(
    x,
    z=None,
    sigma=None,
    depths: Sequence[float] | None = None,
    ax: Axes | None = None,
    *,
    directions: Sequence[float] = (),
    xlim: float | None = None,
    title: str | None = None,
    elastic: bool = True,
) -> Axes:
    """Scaled collapse ``z sigma_zz`` against ``x / z``.

    Hyperbolic kernels sharpen onto the slow-mode directions ``x/z = c``
    (drawn as dashed lines from ``directions``); elliptic ones collapse onto a
    single curve of width of order 1. With ``elastic`` the isotropic elastic
    half-plane (Flamant, :func:`response.kernels.elastic.flamant`) is overlaid: its
    collapse ``z sigma_zz = 2 / (pi (1 + (x/z)^2)^2)`` is the same at every
    depth, so hyperbolic and elliptic behaviour can be told apart at a glance.
    """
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
    for c in directions:
        ax.axvline(c, color="0.4", ls="--", lw=0.8)
    if directions:
        ax.plot([], [], color="0.4", ls="--", lw=0.8, label="slow-mode c")
    span = max([3.0] + [1.5 * abs(c) for c in directions]) if xlim is None else xlim
    ax.set_xlim(-span, span)
    ax.legend(fontsize="small")
    return _labelled(
        ax,
        r"$x / z$  [dimensionless]",
        r"$z\,\sigma_{zz}$  [per unit transmitted force, dimensionless]",
        title,
    )


def peaks_vs_depth(
    tracks, fits: dict | None = None, ax: Axes | None = None, *, title: str | None = None
) -> Axes:
    """Peak positions ``|x|`` and widths against depth on log-log axes, with fitted power laws.

    Parameters
    ----------
    tracks : response.peaks.analysis.PeakTracks
    fits : dict, optional
        ``{track: {"position": PowerLawFit, "width": PowerLawFit, "z_min": float}}``;
        each fit is drawn over ``z >= z_min`` with its exponent in the legend.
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
        zf = zt[zt >= f.get("z_min", zt.min())]
        if label != "central":
            ok = pos > 0
            ax.plot(zt[ok], pos[ok], "o", color=col, ms=3, label=f"|x_peak| ({label})")
            fit = f.get("position")
            if fit is not None and zf.size:
                ax.plot(
                    zf,
                    fit.prefactor * zf**fit.exponent,
                    "-",
                    color=col,
                    lw=1,
                    label=f"  fit z^{fit.exponent:.3f} +- {fit.exponent_error:.2g}",
                )
        ok = np.isfinite(wid) & (wid > 0)
        ax.plot(zt[ok], wid[ok], "s", color=col, ms=3, mfc="none", label=f"width ({label})")
        fit = f.get("width")
        if fit is not None and zf.size:
            ax.plot(
                zf,
                fit.prefactor * zf**fit.exponent,
                "--",
                color=col,
                lw=1,
                label=f"  fit z^{fit.exponent:.3f} +- {fit.exponent_error:.2g}",
            )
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
