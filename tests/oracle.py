"""Test oracle of the wavenumber stage: the straightforward loop over ``k``.

One :func:`response.bvp.slab.solve_slab` call per wavenumber and sub-network on
:meth:`fixedpoints.linear.Transport.matrix`, the horizontal chains rebuilt
by :meth:`~fixedpoints.linear.Transport.rebuild`, the stresses formed with
:attr:`~fixedpoints.linear.Transport.stress_weights`. It shares no stacked
code with :func:`response.bvp.wavenumbers.solve_wavenumbers`, which the tests
compare with it.
"""

from __future__ import annotations

import numpy as np

from fixedpoints.linear import Transport
from response.bvp.loads import FOOTPRINT_CUT, Load
from response.bvp.slab import solve_slab
from response.bvp.wavenumbers import WavenumberSolution


def reference_wavenumbers(
    T: Transport,
    load: Load,
    k: np.ndarray,
    z: np.ndarray,
    depth: float,
    g_bottom: np.ndarray | None = None,
) -> WavenumberSolution:
    """``sigma_hat_ab(k, z)`` by one :func:`solve_slab` call per ``k`` and sub-network.

    Each call keeps :func:`solve_slab`'s default ``rtol``, which the tests' calls
    of :func:`response.bvp.wavenumbers.solve_wavenumbers` keep too.
    """
    k = np.asarray(k, dtype=float)
    z = np.asarray(z, dtype=float)
    nz, nk = z.size, k.size
    W = T.stress_weights
    sig = np.zeros((3, nk, nz), dtype=complex)
    res_bc, res_ode = np.zeros(nk), np.zeros(nk)
    methods = np.full(nk, "skipped", dtype=object)
    phi = load.footprint(k)
    for ik in range(nk):
        if phi[ik] < FOOTPRINT_CUT:
            continue
        M = T.matrix(k[ik])
        u = np.zeros((nz, T.size), dtype=complex)
        used = []
        for block in T.blocks:
            b = block.pos
            gb = None if g_bottom is None else phi[ik] * g_bottom[block.up_index]
            sol = solve_slab(
                M[np.ix_(b, b)],
                depth,
                z,
                top=block.top,
                g_top=phi[ik] * load.g[block.g_index],
                bottom=block.bottom,
                g_bottom=gb,
            )
            u[:, b] = sol.u
            res_bc[ik] = max(res_bc[ik], sol.residual_bc)
            res_ode[ik] = max(res_ode[ik], sol.residual_ode)
            used.append(sol.method)
        methods[ik] = "schur" if "schur" in used else "eig"
        u_full = T.rebuild(k[ik], u.T) if T.horizontal.size else u.T
        sig[:, ik] = W @ u_full
    n_solved = int(np.sum(methods != "skipped"))
    stats = {"method": "reference", "n_k": n_solved}
    return WavenumberSolution(k, sig[0], sig[1], sig[2], res_bc, res_ode, methods, stats)
