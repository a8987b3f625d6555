"""Threads and processes of a computation, and worker processes that die with their parent.

:func:`n_workers` is the thread count of the wavenumber solves and the FFTs,
:func:`pool_size` the size of a process pool, :func:`die_with_parent` the
start of every worker process of the command line (the report's family
processes, the sweep's pool): a worker whose parent is killed, even with
SIGKILL, stops at once instead of computing on and writing into a folder
that a new run may own.
"""

from __future__ import annotations

import ctypes
import os
import signal
import sys
import threading
import time

from fixedpoints.validate import integer

__all__ = ["die_with_parent", "n_workers", "pool_size", "usable_cpus"]

#: Most threads used by default (beyond this the chunks get too small to pay off).
MAX_DEFAULT = 8

#: ``prctl`` option: the signal a process gets when its parent dies (Linux, <linux/prctl.h>).
PR_SET_PDEATHSIG = 1

#: Exit status of a worker that finds its parent gone: 128 + SIGTERM, as if the signal killed it.
ORPHAN_EXIT = 128 + signal.SIGTERM

#: Seconds between two looks at the parent where the system cannot signal its death.
PARENT_POLL_S = 1.0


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


def pool_size(requested: int | None, tasks: int) -> int:
    """Processes of a pool for ``tasks`` tasks: ``min(requested, tasks, usable CPUs)``, at least 1.

    ``requested=None`` asks for one per usable CPU. More processes than CPUs
    only share them, and more than tasks sit idle; each one costs a process's
    memory (a sweep asked for a million workers started thousands of them).

    Raises
    ------
    TypeError, ValueError
        If ``requested`` is not None or an integer ``>= 1``, or ``tasks`` not
        an integer ``>= 0``.
    """
    cpus = usable_cpus()
    want = cpus if requested is None else integer(requested, "workers", lo=1)
    return max(1, min(want, integer(tasks, "tasks", lo=0), cpus))


def die_with_parent(parent: int) -> None:
    """Make this worker process die when its parent ``parent`` (a pid) does.

    Call it first thing in the worker (a pool's ``initializer``). SIGTERM gets
    its default action (the worker must not run a handler it inherited from
    the parent through ``fork``), then on Linux the kernel is asked to send
    SIGTERM when the parent dies (``prctl(PR_SET_PDEATHSIG, SIGTERM)``); where
    it cannot be asked, a daemon thread looks at ``os.getppid()`` every
    :data:`PARENT_POLL_S` seconds (:func:`_watch_parent`). A parent that died
    before this call ends the worker at once (exit status :data:`ORPHAN_EXIT`).
    """
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if not _pdeathsig(signal.SIGTERM):  # pragma: no cover - not on Linux
        threading.Thread(
            target=_watch_parent, args=(parent,), name="dfcn-parent-watch", daemon=True
        ).start()
    if os.getppid() != parent:
        os._exit(ORPHAN_EXIT)


def _pdeathsig(sig: int) -> bool:
    """Ask the kernel for ``sig`` when the parent dies; whether it was done (Linux only)."""
    if not sys.platform.startswith("linux"):  # pragma: no cover - not on Linux
        return False
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        return libc.prctl(PR_SET_PDEATHSIG, int(sig), 0, 0, 0) == 0
    except (OSError, AttributeError):  # pragma: no cover - no prctl in the C library
        return False


def _watch_parent(parent: int, poll: float = PARENT_POLL_S) -> None:
    """Loop until the parent is gone (``os.getppid()`` changes), then end the process."""
    while os.getppid() == parent:
        time.sleep(poll)
    os._exit(ORPHAN_EXIT)
