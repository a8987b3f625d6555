"""How many threads the wavenumber solves and the FFTs use."""

from __future__ import annotations

import os

from fixedpoints.validate import integer

__all__ = ["n_workers", "usable_cpus"]

#: Most threads used by default (beyond this the chunks get too small to pay off).
MAX_DEFAULT = 8


def n_workers(workers: int | None = None) -> int:
    """``workers`` checked, or the number of usable CPUs (at most ``MAX_DEFAULT``) if None.

    Raises
    ------
    TypeError
        If ``workers`` is not an integer (or None).
    ValueError
        If it is ``< 1``.
    """
    if workers is None:
        return min(usable_cpus(), MAX_DEFAULT)
    return integer(workers, "workers", lo=1)


def usable_cpus() -> int:
    """CPUs this process may run on (its affinity mask where the system has one)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not on Linux
        return os.cpu_count() or 1
