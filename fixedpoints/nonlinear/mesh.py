"""The depth mesh of the nonlinear slab, and its size before it is built.

:func:`slab_mesh` spaces the nodes ``h_min`` at both plates, growing to
``h_max`` inside; :func:`mesh_nodes` counts them in closed form, so that a
mesh too fine or a slab too deep is refused before a node is placed, and
:func:`size_problem` says why a problem's Newton steps would take too long.
"""

from __future__ import annotations

import math

import numpy as np

from fixedpoints.validate import positive

__all__ = ["MAX_NODES", "MAX_WORK", "mesh_nodes", "size_problem", "slab_mesh"]

#: Most mesh nodes a slab may have (d = 400 with the default spacing has 861; the
#: CLI's deepest d = 1e4 has 2e4).
MAX_NODES = 100_000

#: Largest ``nodes x K^3`` (``K``: unknowns per node of the largest closed
#: sub-network), the operation count of one banded LU of the Newton matrix.
#: Measured on the shared 2-core machine: 4 to 7 ns per unit, so 10 to 14 s a
#: Newton step at the limit, and a solve takes 50 to 150 steps (the 8-fold
#: BC2 slab at d = 100, 261 nodes, K = 124: 5e8, 3.3 s a step; the 32-fold
#: slab at d = 10 with 18 levels, 75 nodes, K = 288: 1.8e9, 7.5 s a step).
MAX_WORK = 2e9


def mesh_nodes(depth: float, h_min: float = 0.05, h_max: float = 0.5, growth: float = 1.0) -> int:
    """The number of nodes of :func:`slab_mesh` with these arguments, without building it.

    In the graded part the spacing grows geometrically, ``1 + growth s``
    multiplying by ``1 + growth h_min`` per node, so the count is a
    logarithm there and ``(depth / 2 - s_c) / h_max`` beyond (within a node
    or two of the mesh's own count).

    Raises
    ------
    ValueError
        For a non-positive argument or ``h_min > h_max``.
    """
    depth = positive(depth, "depth")
    h_min, h_max = positive(h_min, "h_min"), positive(h_max, "h_max")
    growth = positive(growth, "growth")
    if h_min > h_max:
        raise ValueError(f"h_min must be <= h_max = {h_max}, got {h_min}")
    half = depth / 2
    s_c = (h_max / h_min - 1) / growth  # where the spacing reaches h_max
    rate = math.log1p(growth * h_min)
    if half <= s_c:
        steps = math.log1p(growth * half) / rate
    else:
        steps = math.log(h_max / h_min) / rate + (half - s_c) / h_max
    return 2 * max(math.ceil(steps), 1) + 1


def slab_mesh(
    depth: float, h_min: float = 0.05, h_max: float = 0.5, growth: float = 1.0
) -> np.ndarray:
    """Nodes ``0 .. depth``, spaced ``h_min`` at both plates, growing to ``h_max`` inside.

    The spacing at distance ``s`` from the nearer plate is
    ``min(h_max, h_min (1 + growth s))``: boundary layers (a few ``lambda``)
    are resolved, the bulk is not over-resolved, and halving ``h_min`` and
    ``h_max`` together halves every spacing (a clean refinement for
    Richardson-type checks).

    Raises
    ------
    ValueError
        For a non-positive argument, ``h_min > h_max``, or more than
        :data:`MAX_NODES` nodes (:func:`mesh_nodes`).
    """
    nodes = mesh_nodes(depth, h_min, h_max, growth)
    if nodes > MAX_NODES:
        raise ValueError(
            f"the mesh would have about {nodes:.3g} nodes (depth = {depth:g}, h_min = {h_min:g}, "
            f"h_max = {h_max:g}), more than MAX_NODES = {MAX_NODES}: use a larger h_min or "
            "h_max, or a shallower depth"
        )
    half = [0.0]
    while half[-1] < depth / 2:
        half.append(half[-1] + min(h_max, h_min * (1 + growth * half[-1])))
    n = max(len(half) - 1, 1)
    half = np.array(half[: n + 1]) * (depth / 2) / half[n]
    return np.concatenate([half, depth - half[-2::-1]])


def size_problem(nodes: int, unknowns: int, what: str) -> str:
    """Why a slab is too big: its Newton step (a banded LU) costs more than :data:`MAX_WORK`.

    Parameters
    ----------
    nodes : int
        Mesh nodes.
    unknowns : int
        Unknowns per node of the largest closed sub-network (the band width).
    what : str
        The problem in words, for the message (model and window).

    Returns
    -------
    str
        A message naming the size ``nodes x unknowns^3`` and the limit, or ``""``.
    """
    work = float(nodes) * float(unknowns) ** 3
    if work <= MAX_WORK:
        return ""
    return (
        f"{what}: {nodes} mesh nodes x {unknowns} unknowns per node make a Newton step of "
        f"nodes x unknowns^3 = {work:.3g} operations, more than MAX_WORK = {MAX_WORK:g} "
        "(about 10 s a step, 50 to 150 steps a solve): use a shallower depth, a larger "
        "h_max, a shorter window (levels=, window_tol=) or a smaller model"
    )
