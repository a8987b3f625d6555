"""Memory and size checks: refuse, before allocating, what would not fit or not finish.

:func:`available_memory` reads ``MemAvailable`` (Linux), :func:`check_memory`
compares a planned allocation with half of it and says which parameter to change.
:func:`check_operator` refuses, before the transport operator is built, an
eigen-problem beyond a measured order (and a dense Jacobian that would not fit).
"""

from __future__ import annotations

import os

from fixedpoints.validate import size_limit

__all__ = ["available_memory", "check_memory", "check_operator", "subnetwork_order"]


def available_memory() -> int:
    """Bytes of memory available to this process now (``MemAvailable`` on Linux)."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_AVPHYS_PAGES"))


def check_memory(n_bytes: float, what: str, change: str) -> None:
    """Refuse, before allocating, an array of ``n_bytes`` that would not fit in half the
    available memory.

    Raises
    ------
    ValueError
        Naming what needs the memory (``what``) and the parameter to change (``change``).
    """
    limit = available_memory() / 2
    if n_bytes > limit:
        raise ValueError(
            f"{what} needs {n_bytes / 2**30:.3g} GiB, more than half of the "
            f"{2 * limit / 2**30:.3g} GiB available; {change}"
        )


def subnetwork_order(n_dirs: int, n_levels: int, level_shift: bool = True) -> int:
    """Estimated order of the largest sub-network of ``M(k)``: ``n_dirs`` directions on
    ``n_levels`` levels.

    ``n_dirs n_levels / 2`` for the 4N-fold models (``level_shift``), which split into
    two parity sub-networks of equal order (every family of ``N = 2 .. 4`` checked);
    the single-level 6-fold is bounded by its ``n_dirs``. Computed from the star and
    the level count alone, so that it costs nothing before the operator is built.
    """
    n = n_dirs * n_levels
    return n // 2 if level_shift else n


def check_operator(
    label: str,
    n_dirs: int,
    n_levels: int,
    level_shift: bool,
    *,
    limit: int,
    why: str,
    change: str,
) -> None:
    """Refuse, before the transport operator is built, an eigen-problem too large to finish.

    The largest sub-network (:func:`subnetwork_order`) of the model ``label`` on
    ``n_levels`` levels must not exceed ``limit`` (a measured bound, which ``why``
    states), and the dense Jacobian of order ``n_dirs n_levels`` that
    :func:`fixedpoints.transport` allocates must fit (:func:`check_memory`).

    Raises
    ------
    ValueError
        Naming the order or the memory, its limit and ``change``.
    """
    what = f"{label} on {n_levels} levels"
    size_limit(
        subnetwork_order(n_dirs, n_levels, level_shift),
        limit,
        f"the order of the largest sub-network of M(k) of {what}",
        why=why,
        change=change,
    )
    n = n_dirs * n_levels
    check_memory(8.0 * n * n, f"the dense Jacobian (order {n}) of {what}", change)
