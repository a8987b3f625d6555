"""The one inverse-FFT route: inverse real FFT along one axis, through pyFFTW with cached plans.

pyFFTW is imported when the first plan is made, not with this module (its
import takes about half a second).
"""

from __future__ import annotations

import numpy as np

__all__ = ["irfft"]

#: FFTW plans keyed by (input shape, n, axis, threads); each plan owns aligned buffers.
_PLANS: dict[tuple, object] = {}


def irfft(spectrum: np.ndarray, n: int, axis: int = 0, threads: int = 1) -> np.ndarray:
    """``irfft`` along ``axis``: ``out[j] = (1/n) sum_k c_k spectrum[k] e^{2 pi i j k / n}``.

    Parameters
    ----------
    spectrum : ndarray, shape (..., n // 2 + 1, ...)
        Non-negative-wavenumber coefficients (complex) along ``axis``.
    n : int
        Length of the real output along ``axis``.
    axis : int
        Transform axis. The last axis of a C-contiguous array is the fast one
        (contiguous transforms; about 3x faster than axis 0 for 200 x 4097).
    threads : int
        FFTW threads.

    Returns
    -------
    ndarray
        Same normalisation as :func:`numpy.fft.irfft` (``1/n`` on the inverse).
    """
    spectrum = np.asarray(spectrum, dtype=complex)
    key = (spectrum.shape, n, axis % spectrum.ndim, threads)
    plan = _PLANS.get(key)
    if plan is None:
        import pyfftw
        import pyfftw.builders

        template = pyfftw.empty_aligned(spectrum.shape, dtype="complex128")
        plan = pyfftw.builders.irfft(template, n=n, axis=axis, avoid_copy=False, threads=threads)
        _PLANS[key] = plan
    return np.array(plan(spectrum), copy=True)
