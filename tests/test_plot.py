"""The scaled-collapse figure overlays the isotropic elastic response."""

from __future__ import annotations

import numpy as np

import fixedpoints as fx
from response import kernel
from response.kernels.grids import UniformGrid
from response.kernels.plot import collapse


def test_collapse_overlays_flamant_and_labels_axes() -> None:
    K = kernel(fx.sixfold(2.0), 20.0, z=[5.0, 20.0], grid=UniformGrid(period=200.0, dx=0.5))
    ax = collapse(K, depths=[5.0, 20.0], directions=[-(3**-0.5), 3**-0.5])
    lines = {line.get_label(): line for line in ax.lines}
    assert {"z = 5", "z = 20", "isotropic elasticity (Flamant)"} <= set(lines)
    u, y = lines["isotropic elasticity (Flamant)"].get_data()
    np.testing.assert_allclose(y, 2 / (np.pi * (1 + u**2) ** 2), rtol=1e-14)
    # The force-chain curves are the kernel itself, scaled.
    u5, y5 = lines["z = 5"].get_data()
    np.testing.assert_allclose(u5, K.x / 5.0)
    np.testing.assert_allclose(y5, 5.0 * K.sigma_zz[0])
    assert "x / z" in ax.get_xlabel() and "sigma_{zz}" in ax.get_ylabel()
    assert len(collapse(K, depths=[5.0], elastic=False).lines) == 1
