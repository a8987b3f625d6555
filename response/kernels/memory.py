"""Memory checks: refuse, before allocating, an array that would not fit.

:func:`available_memory` reads ``MemAvailable`` (Linux), :func:`check_memory`
compares a planned allocation with half of it and says which parameter to change.
"""

from __future__ import annotations

import os

__all__ = ["available_memory", "check_memory"]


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
