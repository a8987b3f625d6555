"""Figures of a sweep (:func:`response.sweep`): phase maps and slow modes against ``N``.

A sweep over ``p`` and one over the stress ratio ``K`` are drawn alike, with
``p`` or ``K`` (the dataset's ``parameter`` attribute) on the maps' vertical axis.

Each function takes the sweep's :class:`xarray.Dataset` and an optional
``ax=``, and returns the Axes it drew into (a new
:class:`matplotlib.figure.Figure` without ``ax``; no pyplot).
:func:`sweep_figure` puts them together: one phase map per ``j``, then ``c``
and ``D`` of the top-controlled slow modes against ``N``.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .dataset import KINDS

if TYPE_CHECKING:
    import xarray as xr
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["modes_against_n", "phase_map", "sweep_figure"]

#: Colour of each response type, then of a case that is not ok.
KIND_COLOURS = {
    "hyperbolic": "#4477aa",
    "elliptic": "#ee6677",
    "ill-posed": "#ccbb44",
    "mixed": "#aa3377",
    "bottom-controlled": "#66ccee",
    "not computed": "#dddddd",
}

_LABELS = {"c": r"$c = x/z$ of top-controlled modes", "D": r"$D$ of top-controlled modes"}

#: Axis label of the swept parameter.
PARAMETER_LABELS = {"p": r"$p$", "K": r"stress ratio $K = \sigma_{xx}/\sigma_{zz}$"}


def _parameter(ds: xr.Dataset) -> str:
    """The swept parameter of ``ds``: ``"K"`` or ``"p"``."""
    return "K" if "K" in ds.dims else "p"


def _axes(ax: Axes | None) -> Axes:
    """``ax``, or the Axes of a new Figure."""
    if ax is not None:
        return ax
    from matplotlib.figure import Figure

    return Figure(figsize=(5.0, 4.0)).add_subplot()


def phase_map(ds: xr.Dataset, j: int, ax: Axes | None = None) -> Axes:
    """Response type over ``(N, p)`` or ``(N, K)`` for family ``j``, with the peak count per cell.

    Cells are coloured by ``kind`` (:data:`KIND_COLOURS`); a case that is not
    ok is grey and says why (``inadm.``, ``invalid``, ``error``). The text in a
    cell is the number of maxima at the kernel's deepest depth (when the sweep
    computed kernels), else at the far field's ``z = 1e4`` (when it computed
    far fields; ``no ff`` where the far field does not exist), and ``?`` when
    a slow mode did not converge between windows.
    """
    from matplotlib.colors import BoundaryNorm, ListedColormap

    ax = _axes(ax)
    par = _parameter(ds)
    case = ds.sel(j=j)
    names = [*KINDS, "not computed"]
    kinds = np.asarray(case.kind.transpose(par, "N").values, dtype=str)
    status = np.asarray(case.status.transpose(par, "N").values, dtype=str)
    index = np.vectorize(lambda k: names.index(k) if k in KINDS else len(KINDS))(kinds)
    cmap = ListedColormap([KIND_COLOURS[n] for n in names])
    norm = BoundaryNorm(np.arange(len(names) + 1) - 0.5, cmap.N)
    ax.imshow(index, cmap=cmap, norm=norm, origin="lower", aspect="auto")
    converged = case.converged.transpose(par, "N").values
    name = next((v for v in ("n_peaks", "ff_n_peaks") if v in case), None)
    peaks = None if name is None else case[name].transpose(par, "N").values
    no_ff = (
        ~case.ff_ok.transpose(par, "N").values
        if name == "ff_n_peaks"
        else np.zeros(status.shape, dtype=bool)
    )
    for (ip, iN), st in np.ndenumerate(status):
        if st != "ok":
            text = {"inadmissible": "inadm."}.get(st, st)
        else:
            text = "" if peaks is None or peaks[ip, iN] < 0 else f"{peaks[ip, iN]} pk"
            text = "no ff" if no_ff[ip, iN] else text
            text += "" if converged[ip, iN] else "?"
        ax.text(iN, ip, text, ha="center", va="center", fontsize=8)
    ax.set_xticks(range(ds.sizes["N"]), [f"{int(n)}" for n in ds.N.values])
    ax.set_yticks(range(ds.sizes[par]), [f"{v:g}" for v in ds[par].values])
    ax.set_xlabel(r"$N$ ($4N$-fold model)")
    ax.set_ylabel(PARAMETER_LABELS[par])
    ax.set_title(f"j = {j}" if j else "isotropic (j = 0)")
    return ax


def modes_against_n(ds: xr.Dataset, quantity: str = "c", ax: Axes | None = None) -> Axes:
    """``c`` or ``D`` of every top-controlled slow mode against ``N``, one marker per ``(j, p)``.

    (One per ``(j, K)`` for a sweep over the stress ratio.)

    Filled markers: converged between windows; open: not converged. ``D`` is on
    a logarithmic axis when every value drawn is positive.
    """
    if quantity not in _LABELS:
        raise ValueError(f"quantity must be 'c' or 'D', got {quantity!r}")
    ax = _axes(ax)
    markers = "osD^v<>ph*"
    drawn = []
    par = _parameter(ds)
    for n_line, (j, v) in enumerate((j, v) for j in ds.j.values for v in ds[par].values):
        case = ds.sel({"j": j, par: v})
        top = (case.mode_side == "top").values
        N = np.broadcast_to(ds.N.values[:, None], top.shape)
        values = case[quantity].values
        ok = top & np.isfinite(values)
        if not ok.any():
            continue
        drawn.append(values[ok])
        conv = case.mode_converged.values
        colour = f"C{n_line % 10}"
        marker = markers[n_line % len(markers)]
        label = f"j = {j}, {par} = {v:g}"
        for sel, face in ((ok & conv, colour), (ok & ~conv, "none")):
            ax.plot(N[sel], values[sel], marker, mfc=face, mec=colour, label=label, ls="none")
            label = None
    if quantity == "D" and drawn and np.all(np.concatenate(drawn) > 0):
        ax.set_yscale("log")
    Ns = ds.N.values
    ax.set_xticks(Ns, [f"{int(n)}" for n in Ns])
    ax.set_xlim(Ns.min() - 0.5, Ns.max() + 0.5)
    ax.set_xlabel(r"$N$ ($4N$-fold model)")
    ax.set_ylabel(_LABELS[quantity])
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7, title="open: not converged", title_fontsize=7)
    return ax


def sweep_figure(ds: xr.Dataset, path: str | Path | None = None, *, dpi: int = 110) -> Figure:
    """One phase map per ``j`` (:func:`phase_map`), then ``c`` and ``D`` against ``N``.

    Saved to ``path`` when given.
    """
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch

    n_j = ds.sizes["j"]
    cols = n_j + 2
    fig = Figure(figsize=(3.6 * cols, 3.8), layout="constrained")
    axes = fig.subplots(1, cols, squeeze=False)[0]
    for ax, j in zip(axes, ds.j.values, strict=False):
        phase_map(ds, int(j), ax=ax)
    modes_against_n(ds, "c", ax=axes[n_j])
    modes_against_n(ds, "D", ax=axes[n_j + 1])
    handles = [Patch(color=c, label=k) for k, c in KIND_COLOURS.items()]
    fig.legend(handles=handles, loc="outside lower center", ncols=len(handles), fontsize=8)
    if path is not None:
        fig.savefig(path, dpi=dpi)
    return fig
