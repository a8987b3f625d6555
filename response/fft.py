"""Inverse real FFT along the wavenumber axis, through pyFFTW with cached plans.

Falls back to :func:`scipy.fft.irfft` when pyFFTW is not importable.
"""

from __future__ import annotations

import numpy as np

try:
    import pyfftw
    import pyfftw.builders
except ImportError:  # pragma: no cover - exercised only without pyFFTW
    pyfftw = None

__all__ = ["irfft", "BACKEND"]

BACKEND = "pyfftw" if pyfftw is not None else "scipy"

#: FFTW plans keyed by (input shape, n); each plan owns aligned buffers.
_PLANS: dict[tuple[tuple[int, ...], int], object] = {}


def irfft(spectrum: np.ndarray, n: int) -> np.ndarray:
    """``irfft`` along axis 0: ``out[j] = (1/n) sum_k c_k spectrum[k] e^{2 pi i j k / n}``.

    Parameters
    ----------
    spectrum : ndarray, shape (n // 2 + 1, ...)
        Non-negative-wavenumber coefficients (complex).
    n : int
        Length of the real output along axis 0.

    Returns
    -------
    ndarray, shape (n, ...)
        Same normalisation as :func:`numpy.fft.irfft` (``1/n`` on the inverse).
    """
    spectrum = np.asarray(spectrum, dtype=complex)
    if pyfftw is None:
        import scipy.fft

        return scipy.fft.irfft(spectrum, n=n, axis=0)
    key = (spectrum.shape, n)
    plan = _PLANS.get(key)
    if plan is None:
        template = pyfftw.empty_aligned(spectrum.shape, dtype="complex128")
        plan = pyfftw.builders.irfft(template, n=n, axis=0, avoid_copy=False)
        _PLANS[key] = plan
    return np.array(plan(spectrum), copy=True)
