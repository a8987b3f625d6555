"""The four figures of a report family: heat map, profiles, scaling collapse, peaks vs depth.

They show what is not converged, as the tables do: a kernel whose largest
error estimate exceeds the tolerance has it in every title
(:func:`kernel_title`), the collapse draws the slow-mode directions that did
not converge in the window dotted and labelled ``?``
(:func:`response.kernels.plot.collapse`), and the peaks figure draws no line
through a fit that is not a power law (:func:`response.kernels.plot.peaks_vs_depth`).
"""

from __future__ import annotations

import textwrap
from collections.abc import Sequence
from pathlib import Path

from response.kernels import plot
from response.kernels.result import Kernel
from response.peaks.analysis import PeakAnalysis

from .catalogue import FEATURES
from .summary import FIGURES

__all__ = ["figure_paths", "kernel_title", "write_figures"]


def figure_paths(key: str) -> dict[str, str]:
    """The file of each figure of family ``key``, relative to the report folder.

    What :func:`write_figures` writes and an ``ok`` row's ``files`` lists.
    """
    return {name: f"{key}/{name}.png" for name in FIGURES}


def kernel_title(label: str, error: float | None, tol: float | None) -> str:
    """``label``, followed by ``? kernel error <error> > tol <tol>`` when ``error > tol``.

    ``error`` is the kernel's largest error estimate (None, or ``tol`` None:
    not known, no mark).
    """
    if error is None or tol is None or error <= tol:
        return label
    return f"{label}  ? kernel error {error:.1e} > tol {tol:g}"


def write_figures(
    out_dir: Path,
    key: str,
    K: Kernel,
    peaks: PeakAnalysis,
    *,
    directions: Sequence[float] = (),
    converged: Sequence[bool] | None = None,
    kernel_error: float | None = None,
    tol: float | None = None,
    depths: Sequence[float] = (),
    dpi: int = 110,
) -> dict[str, str]:
    """Draw :data:`response.report.summary.FIGURES` into ``out_dir / key``.

    A family with an entry in :data:`response.report.catalogue.FEATURES` gets that line, saying
    what its features are, under each figure.

    Parameters
    ----------
    out_dir : Path
        Report folder.
    key : str
        The family's key (its subfolder).
    K : Kernel
        The family's kernel (its fixed point's label titles the figures).
    peaks : PeakAnalysis
        Its tracks, fits and x extent.
    directions : sequence of float
        Slow-mode directions ``c`` marked on the collapse.
    converged : sequence of bool, optional
        Whether each of ``directions`` converged in the window (default: all);
        the others are drawn as not converged.
    kernel_error : float, optional
        The kernel's largest error estimate; above ``tol`` it is written in
        every title (:func:`kernel_title`).
    tol : float, optional
        The report's tolerance (needed for the mark).
    depths : sequence of float
        Depths of the profiles and the collapse.
    dpi : int
        Resolution.

    Returns
    -------
    dict
        Figure name to its path relative to ``out_dir``.
    """
    from matplotlib.figure import Figure  # not at import: the CLI's --help runs without it

    (out_dir / key).mkdir(parents=True, exist_ok=True)
    label = kernel_title(K.fixed_point.label, kernel_error, tol)
    xlim = peaks.x_extent
    note = FEATURES.get(key, "")
    files = figure_paths(key)
    for name in FIGURES:
        fig = Figure(figsize=(6.4, 4.8))
        ax = fig.add_subplot()
        if name == "heatmap":
            plot.heatmap(K.x, K.z, K.sigma_zz, ax=ax, xlim=xlim, title=label)
        elif name == "profiles":
            plot.profiles(K.x, K.z, K.sigma_zz, depths, ax=ax, xlim=xlim, title=label)
        elif name == "collapse":
            plot.collapse(
                K.x,
                K.z,
                K.sigma_zz,
                depths,
                ax=ax,
                directions=directions,
                converged=converged,
                title=label,
            )
        else:
            plot.peaks_vs_depth(peaks.tracks, peaks.fits, ax=ax, title=label)
        bottom = 0.11
        if note:
            fig.text(0.01, 0.005, textwrap.fill(note, 110), fontsize=6.5, va="bottom")
            bottom = 0.17
        fig.subplots_adjust(
            left=0.14, right=0.97 if name != "heatmap" else 0.99, bottom=bottom, top=0.93
        )
        fig.savefig(out_dir / files[name], dpi=dpi)
    return files
