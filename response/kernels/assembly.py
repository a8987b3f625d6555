"""Profiles in x from spectra: the one inverse FFT route, the images estimate, the assembly.

:func:`centred_profiles` turns ``sigma_hat(k_j)`` into the centred
``sigma(x_i)`` by one inverse real FFT (:func:`response.kernels.fft.irfft`);
:func:`band_profiles` does it for each band of a depth's grid with its smooth
cut; :func:`assemble` puts every depth's profile on one common x grid.
:func:`images_estimate` is the one periodic-images estimate of a profile.
"""

from __future__ import annotations

import numpy as np

from .fft import irfft
from .memory import check_memory
from .spectra import DepthGrid, SpectrumCache

__all__ = [
    "assemble",
    "band_profiles",
    "centred_profiles",
    "embed",
    "images_estimate",
    "x_points",
]


def centred_profiles(spectrum: np.ndarray, period: float, n_x: int) -> np.ndarray:
    """Centred ``sigma(x_i)``, ``x_i = (i - n_x/2) L / n_x``, from ``sigma_hat(k_j)``, ``j < n_k``.

    ``sigma(x_i) = (1/L) sum_j c_j sigma_hat_j e^{i k_j x_i}`` (``c_j = 2`` except
    at ``k = 0`` and the Nyquist wavenumber), by one inverse real FFT of length
    ``n_x`` (even) along the last axis; the centring shift by ``n_x / 2`` points
    is the factor ``e^{i pi j} = (-1)^j`` on the spectrum. Wavenumbers (on the
    last axis) beyond ``n_k`` are zero.
    """
    spectrum = np.asarray(spectrum)
    m = min(spectrum.shape[-1], n_x // 2 + 1)
    sign = np.where(np.arange(m) % 2, -1.0, 1.0)
    full = np.zeros(spectrum.shape[:-1] + (n_x // 2 + 1,), dtype=complex)
    np.multiply(spectrum[..., :m], sign, out=full[..., :m])
    return irfft(full, n_x, axis=-1) * (n_x / period)


def images_estimate(profile: np.ndarray) -> np.ndarray | float:
    """The one periodic-images estimate: largest ``|p|`` over the outer thirty-second of
    the period on each side (last axis; absolute, not relative)."""
    p = np.abs(np.asarray(profile))
    e = max(1, p.shape[-1] // 32)
    out = np.maximum(p[..., :e].max(axis=-1), p[..., -e:].max(axis=-1))
    return float(out) if out.ndim == 0 else out


def embed(p: np.ndarray, n_x: int) -> np.ndarray:
    """Centred profiles of ``p.shape[-1] <= n_x`` points placed in ``n_x`` (zeros outside)."""
    m = p.shape[-1]
    if m == n_x:
        return p
    out = np.zeros(p.shape[:-1] + (n_x,), dtype=p.dtype)
    start = (n_x - m) // 2
    out[..., start : start + m] = p
    return out


def x_points(period: float, dx: float) -> int:
    """x points of a period at spacing ``<= dx`` (a power of two; periods are ``unit 2^a``)."""
    return int(2 ** np.ceil(np.log2(max(period / dx, 16))))


def band_profiles(spectra: list[np.ndarray], g: DepthGrid, dx: float) -> list[np.ndarray]:
    """Each band's profiles (on its own period, common spacing) from its spectrum samples
    (wavenumbers on the last axis)."""
    out = []
    for ell, (band, s) in enumerate(zip(g.bands, spectra, strict=True)):
        k = band.k()
        w = band.chi(k)
        if ell + 1 < len(g.bands):
            w = w - g.bands[ell + 1].chi(k)
        out.append(centred_profiles(s * w, band.period, x_points(band.period, dx)))
    return out


def assemble(
    cache: SpectrumCache, grids: list[DepthGrid], scale: float
) -> tuple[np.ndarray, np.ndarray, float]:
    """Every depth's profile on one x grid: ``(x, fields (3, nz, n_x), period)``.

    The common spacing is the finest of the depths' spacings and the common
    period the largest of their periods; both are ``unit 2^a``, so every
    band's period holds a power of two of common points. A band's profile is
    periodic with its own period; it is placed centred in the common grid and
    is zero outside its period (the grids keep ``sigma`` there below ``tol``).
    ``scale`` divides the fields (the transmitted vertical force). Depths with
    the same bands are transformed together.
    """
    dx = min(min(g.period / g.n_x for g in grids), min(g.bands[0].period for g in grids) / 16)
    period = max(g.period for g in grids)
    n_x = int(round(period / dx))
    check_memory(
        8.0 * 4 * len(grids) * n_x,
        f"the kernel's {len(grids)} profiles on one x grid of {n_x} points "
        f"(period {period:g}, spacing {dx:.3g})",
        "pass fewer depths z, a smaller depth, or a larger grid dx",
    )
    groups: dict[tuple, list[int]] = {}
    for i, g in enumerate(grids):
        groups.setdefault(tuple((b.period, b.n_k, b.cut, b.width) for b in g.bands), []).append(i)
    fields = None if len(groups) == 1 else np.zeros((3, len(grids), n_x))
    for members in groups.values():
        g = grids[members[0]]
        depths = slice(None) if fields is None else members  # one group: every depth, no copy
        spectra = [np.moveaxis(cache.get(b.keys())[:, :, depths], 1, 2) for b in g.bands]
        parts = [embed(p, n_x) for p in band_profiles(spectra, g, dx)]
        total = (parts[0] if len(parts) == 1 else sum(parts)) / scale
        if fields is None:
            fields = total
        else:
            fields[:, members] = total
    x = (np.arange(n_x) - n_x // 2) * dx
    return x, fields, period
