"""Depth sums of modal solutions: ``sum_j beta_j exp(lambda_j (z - a_j))`` at every depth.

The eig-path solution of a stack of wavenumbers is a sum over modes; these
functions evaluate it at the requested depths, factorising the exponentials on
a uniform grid of depths (:func:`uniform_blocks`) so that a mode costs about
``2 sqrt(nz)`` exponentials instead of ``nz``.
"""

from __future__ import annotations

import numpy as np

__all__ = ["deepest_evaluated", "depth_sum", "depth_sum_into", "uniform_blocks"]


def uniform_blocks(z: np.ndarray) -> tuple[float, int, int] | None:
    """``(dz, B, m)`` when ``z`` is a uniform grid worth factorising.

    Then ``z_{B m' + r} = z_0 + (B m' + r) dz`` for ``m' < m``, ``r < B``.
    """
    nz = z.size
    if nz < 16:
        return None
    dz = (z[-1] - z[0]) / (nz - 1)
    if not (dz > 0 and np.allclose(np.diff(z), dz, rtol=1e-12, atol=0.0)):
        return None
    B = int(np.ceil(np.sqrt(nz)))
    return dz, B, -(-nz // B)


def depth_sum(beta: np.ndarray, lam: np.ndarray, anchor: np.ndarray, z: np.ndarray) -> np.ndarray:
    """``out[:, i, t] = sum_j beta[:, i, j] exp(lambda_j (z_t - a_j))``, shape (nc, r, nz)."""
    out = np.empty((beta.shape[1], beta.shape[0], z.size), dtype=complex)
    depth_sum_into(out, slice(None), beta, lam, anchor, z, accumulate=False)
    return np.moveaxis(out, 0, 1)


def depth_sum_into(
    out: np.ndarray,
    rows,
    beta: np.ndarray,
    lam: np.ndarray,
    anchor: np.ndarray,
    z: np.ndarray,
    accumulate: bool,
) -> None:
    """``out[i, rows, :] (+)= sum_j beta[:, i, j] exp(lambda_j (z - a_j))`` for each ``i``.

    Written component by component into the (r, nk, nz) result, so that no
    (nc, r, nz) temporary is copied around. On a uniform grid of depths the
    exponentials factor as ``exp(lambda (z_0 + B m dz - a)) exp(lambda r dz)``:
    ``B + m ~ 2 sqrt(nz)`` exponentials per mode instead of ``nz``, and the sum
    over modes is one stacked product ``(beta * base) @ mult``. Growing modes
    take each block's last depth as reference, so both factors have modulus
    <= 1 (no overflow); both are evaluated directly (a few ulps), and only
    contributions below ~1e-300 of the anchored scale, which underflow in
    either form, can differ.
    """
    nc, r, n = beta.shape
    nz = z.size
    blocks = uniform_blocks(z)
    with np.errstate(under="ignore", over="ignore", invalid="ignore"):
        if blocks is None:
            E = np.exp(lam[:, :, None] * (z[None, None, :] - anchor[:, :, None]))

            def parts(i):
                return (beta[:, i : i + 1, :] @ E)[:, 0]

        else:
            dz, B, m = blocks
            shift = np.where(lam.real > 0, (B - 1) * dz, 0.0)
            zb = z[0] + B * dz * np.arange(m)
            base = np.exp(lam[:, None, :] * (zb[None, :, None] + (shift - anchor)[:, None, :]))
            mult = np.exp(lam[:, :, None] * (dz * np.arange(B)[None, None, :] - shift[:, :, None]))

            def parts(i):
                return ((beta[:, i, None, :] * base) @ mult).reshape(nc, m * B)[:, :nz]

        for i in range(r):
            if accumulate:
                out[i, rows] += parts(i)
            else:
                out[i, rows] = parts(i)


def deepest_evaluated(z: np.ndarray) -> float:
    """The largest depth at which :func:`depth_sum_into` evaluates exponentials.

    ``max z``, or on a factorised uniform grid the last depth of the last
    (padded) block, ``z_0 + (B m - 1) dz``.
    """
    blocks = uniform_blocks(z)
    if blocks is None:
        return float(z.max()) if z.size else 0.0
    dz, B, m = blocks
    return float(z[0] + (B * m - 1) * dz)
