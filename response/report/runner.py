"""The report's run engine: families one after the other or in worker processes.

:func:`run_families` computes a list of families (:func:`response.report.stages.run_family`
each) and keeps the report folder's summary current: summary.json and
summary.csv are rewritten (atomically, :func:`response.report.summary.write_summary`)
before and after every family, with the run's status (``running``,
``complete``, ``interrupted``, ``failed``). It never raises for an interrupt
or a failure: the :class:`Run` it returns says what finished, the run's
status and the exit status it gives (:data:`EXIT_OK`, :data:`EXIT_FAILED`,
:data:`EXIT_SIGINT`, :data:`EXIT_SIGTERM`). What a family that was being
computed when the run stopped wrote is removed
(:func:`response.report.folder.remove_family`: its figures, then its folder
once empty), and its row says why.

With ``processes > 1`` the families run in that many worker processes. Each
worker computes one family, with one kernel thread unless the settings give
``workers`` and the BLAS held to one thread, and sends back only its summary
row; the families are started largest model first (most chain directions:
12-fold, then 8-fold, then 6-fold; the spec order within a model), and the
summary keeps the spec order. Workers ignore SIGINT (Ctrl-C reaches the whole
process group: the parent stops the run) and die on SIGTERM, which is how
they are stopped, and with their parent: a parent killed with SIGKILL leaves
no worker computing (:func:`response.util.workers.die_with_parent`). A worker
that dies fails the run like an error, its family recorded as ``failed``.

SIGTERM stops a run like Ctrl-C inside :func:`sigterm_stops_the_run` (it
raises :class:`Terminated` in the main thread), and the final summary is
written with both signals held, so that it is never cut short. Nothing here
prints but the progress bar (tqdm, on stderr, with ``progress=True``): the
command line (:mod:`response.cli.commands`) prints the tables and messages.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import sys
import threading
import time
from collections import deque
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from multiprocessing.connection import wait
from pathlib import Path

from threadpoolctl import threadpool_limits

from response.util.values import error_line
from response.util.workers import die_with_parent

from .catalogue import FamilySpec
from .folder import remove_family
from .settings import Settings
from .stages import FamilyResult, run_family
from .summary import FamilyRow, write_summary

__all__ = [
    "EXIT_FAILED",
    "EXIT_OK",
    "EXIT_SIGINT",
    "EXIT_SIGTERM",
    "Run",
    "Terminated",
    "run_families",
    "save_final",
    "sigterm_stops_the_run",
]

#: The exit statuses a run gives: finished (failed families are recorded in their rows),
#: failed (an error outside the families' own stages, a worker that died, a summary that
#: cannot be written), interrupted by SIGINT, terminated by SIGTERM.
EXIT_OK, EXIT_FAILED, EXIT_SIGINT, EXIT_SIGTERM = 0, 1, 130, 143


class Terminated(BaseException):
    """Raised in the main thread by SIGTERM, so that the run stops like on Ctrl-C."""


@contextmanager
def sigterm_stops_the_run() -> Iterator[None]:
    """SIGTERM raises :class:`Terminated` while the command runs (main thread only)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        raise Terminated()

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


@contextmanager
def _signals_held() -> Iterator[None]:
    """SIGINT and SIGTERM wait while the final summary is written (main thread, POSIX)."""
    posix = hasattr(signal, "pthread_sigmask")
    if not posix or threading.current_thread() is not threading.main_thread():
        yield
        return
    sigs = {signal.SIGINT, signal.SIGTERM}
    signal.pthread_sigmask(signal.SIG_BLOCK, sigs)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_UNBLOCK, sigs)


@dataclass
class Run:
    """A run of families: what finished, the run's status and the exit status it gives.

    Attributes
    ----------
    specs : sequence of FamilySpec
        The families, in the summary's order.
    settings : Settings
        The run's settings.
    out : Path or None
        The report folder (None: nothing is written).
    command : str
        The command line, recorded in summary.json.
    rows : list of FamilyRow
        One per spec: its result, or why it has none (``running``, ``not-run``, ...).
    results : list of FamilyResult
        The families that finished, in the order they finished.
    status, reason : str, str or None
        The run's status (:data:`response.report.summary.RUN_STATUSES`) and why it stopped.
    code : int
        The exit status the run gives.
    elapsed : float
        Seconds since the run started.
    row_dicts : list of dict
        ``rows`` as JSON, each converted once (the summary is rewritten often).
    """

    specs: Sequence[FamilySpec]
    settings: Settings
    out: Path | None
    command: str
    rows: list[FamilyRow]
    results: list[FamilyResult]
    status: str = "running"
    reason: str | None = None
    code: int = EXIT_OK
    elapsed: float = 0.0
    row_dicts: list[dict] = field(default_factory=list)  # rows as JSON, each converted once

    def __post_init__(self) -> None:
        self.row_dicts = [r.to_dict() for r in self.rows]

    def set_row(self, i: int, row: FamilyRow) -> None:
        """Replace the row of ``specs[i]`` (and its JSON)."""
        self.rows[i], self.row_dicts[i] = row, row.to_dict()

    @property
    def finished_rows(self) -> list[FamilyRow]:
        """The rows of the families whose computation finished (:attr:`FamilyRow.finished`)."""
        return [r for r in self.rows if r.finished]

    def save(self, *, final: bool = False) -> dict[str, Path] | None:
        """Write summary.json and summary.csv (atomically) when there is a report folder.

        The summaries written while the run goes on are one-line JSON (fast);
        the final one is indented.
        """
        if self.out is None:
            return None
        return write_summary(
            self.out,
            self.row_dicts,
            self.settings,
            self.elapsed,
            self.command,
            status=self.status,
            reason=self.reason,
            indent=1 if final else None,
        )

    def stop(self, status: str, reason: str, code: int) -> None:
        """Record that the run stopped: its status, why, and the exit status it gives."""
        self.status, self.reason, self.code = status, reason, code


def run_families(
    specs: Sequence[FamilySpec],
    settings: Settings,
    *,
    out: Path | None,
    progress: bool,
    command: str = "",
    figures: bool = True,
    compute_kernel: bool = True,
    processes: int = 1,
) -> Run:
    """Run ``specs``, the summary rewritten before and after each (see module notes).

    With ``processes`` 1 one by one in this process, else in that many
    worker processes (:func:`_run_in_processes`). Never raises for an
    interrupt or a failure: the returned run says what finished, its status
    and its exit status. Every family being computed when the run stops gets
    the row status ``interrupted`` or ``failed`` and its folder is removed;
    the families not started are ``not-run``.
    """
    from tqdm.auto import tqdm

    pending = "not started (the run is in progress)"
    run = Run(
        specs,
        settings,
        out,
        command,
        rows=[FamilyRow.unfinished(s, "not-run", pending) for s in specs],
        results=[],
    )
    t0 = time.perf_counter()
    in_flight: list[int] = []  # the families being computed (their indices in specs)
    parallel = processes > 1 and len(specs) > 1
    bar = tqdm(
        None if parallel else specs,
        total=len(specs),
        desc="families",
        unit="family",
        disable=not progress,
        file=sys.stderr,
    )
    kwargs = {"out_dir": out, "figures": figures, "compute_kernel": compute_kernel}
    try:
        run.save()
        if parallel:
            _run_in_processes(run, in_flight, processes, bar, t0, kwargs)
        else:
            for i, spec in enumerate(bar):
                bar.set_postfix_str(spec.key)
                in_flight.append(i)
                run.set_row(i, FamilyRow.unfinished(spec, "running", "being computed"))
                run.elapsed = time.perf_counter() - t0
                run.save()
                res = run_family(spec, settings, progress=progress, **kwargs)
                run.results.append(res)
                run.set_row(i, res.row)
                in_flight.remove(i)
                run.elapsed = time.perf_counter() - t0
                run.save()
        run.status = "complete"
    except KeyboardInterrupt:
        run.stop("interrupted", "interrupted by SIGINT", EXIT_SIGINT)
    except Terminated:
        run.stop("interrupted", "terminated by SIGTERM", EXIT_SIGTERM)
    except _WorkerFailed as exc:
        run.stop("failed", str(exc), EXIT_FAILED)
    except Exception as exc:  # noqa: BLE001 - recorded in the summary, one line on stderr
        run.stop("failed", error_line(exc), EXIT_FAILED)
    with _signals_held():
        bar.close()
        run.elapsed = time.perf_counter() - t0
        if in_flight:
            keys = ", ".join(specs[i].key for i in sorted(in_flight))
            run.reason = f"{run.reason} while computing {keys}"
            status = "failed" if run.status == "failed" else "interrupted"
            for i in in_flight:
                run.set_row(i, FamilyRow.unfinished(specs[i], status, run.reason))
                if out is not None:
                    _remove_family(out, specs[i].key)
        for i, row in enumerate(run.rows):
            if row.status == "not-run":
                reason = f"not started: the run was {run.status}"
                run.set_row(i, FamilyRow.unfinished(specs[i], "not-run", reason))
        save_final(run)
    return run


def _remove_family(out: Path, key: str) -> None:
    """Remove what a family stopped mid-way wrote (:func:`response.report.folder.remove_family`).

    Best effort: the run is already stopping and its summary says why; a
    file that cannot be removed is left (it is not listed as the family's).
    """
    try:
        remove_family(out, key)
    except OSError:
        pass


class _WorkerFailed(Exception):
    """A worker process raised (its one-line message) or died (how) while computing a family."""


def _submission_order(specs: Sequence[FamilySpec]) -> list[int]:
    """The order in which the worker processes start ``specs``: largest model first.

    The models with more chain directions have the larger transfer matrices
    and the dearer kernels (the default report's 12-fold and 8-fold families
    take 5-40 s each, the 6-fold ones 1-2 s), so starting them first keeps
    the last family to finish short. Within a model the spec order is kept
    (a stable sort on the number of directions, no timing table).
    """
    return sorted(range(len(specs)), key=lambda i: -specs[i].model)


def _mp_context() -> multiprocessing.context.BaseContext:
    """Fork where the system has it (no re-import per family; test doubles carry over)."""
    methods = multiprocessing.get_all_start_methods()
    return multiprocessing.get_context("fork" if "fork" in methods else "spawn")


def _family_process(conn, parent: int, spec: FamilySpec, settings: Settings, kwargs: dict) -> None:
    """A worker process: compute one family, send back ``("row", row)`` or ``("error", line)``.

    It starts with SIGINT and SIGTERM blocked (see :func:`_start_family`):
    SIGINT is ignored (the parent stops the run and then the worker) and
    SIGTERM gets its default action (the worker dies; the parent's handler
    must not run here) before they are unblocked; it dies with its parent
    ``parent`` (:func:`response.util.workers.die_with_parent`: a killed
    parent leaves no worker computing and writing into the folder). The BLAS
    is held to one thread: the processes share the CPUs.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    die_with_parent(parent)
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT, signal.SIGTERM})
    try:
        with threadpool_limits(limits=1, user_api="blas"):
            res = run_family(spec, settings, progress=False, **kwargs)
        message = ("row", res.row)
    except BaseException as exc:  # noqa: BLE001 - reported to the parent, which stops the run
        message = ("error", error_line(exc))
    try:
        conn.send(message)
    except OSError:  # the parent is gone: nobody to tell
        pass
    except Exception as exc:  # noqa: BLE001 - e.g. a row that cannot be pickled
        conn.send(("error", f"cannot send the row of {spec.key}: {error_line(exc)}"))
    finally:
        conn.close()


def _start_family(ctx, spec: FamilySpec, settings: Settings, kwargs: dict):
    """Start a worker process for ``spec``; its process and the end of its pipe we read.

    Call it with SIGINT and SIGTERM held (:func:`_signals_held`): the child
    starts with them blocked until its own handlers are set, and the caller
    records the process before a signal can stop the run.
    """
    for stream in (sys.stdout, sys.stderr):  # a forked child must not write them again
        stream.flush()
    receive, send = ctx.Pipe(duplex=False)
    proc = ctx.Process(
        target=_family_process,
        args=(send, os.getpid(), spec, settings, kwargs),
        name=f"dfcn-{spec.key}",
        daemon=True,
    )
    proc.start()
    send.close()
    return proc, receive


def _death(proc) -> str:
    """How a worker process ended without sending its row."""
    code = proc.exitcode
    if code is not None and code < 0:
        try:
            return f"killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exited with status {code} before sending its row"


def _run_in_processes(
    run: Run, in_flight: list[int], processes: int, bar, t0: float, kwargs: dict
) -> None:
    """Compute ``run.specs`` in at most ``processes`` worker processes (see module notes).

    Fills ``run``'s rows as the families finish (the summary saved after
    each start and each finish) and keeps ``in_flight`` the families being
    computed, for :func:`run_families` to mark if the run stops. Raises what stops
    the run (KeyboardInterrupt, :class:`Terminated`, :class:`_WorkerFailed`,
    an error writing the summary); every worker still running is then
    terminated (SIGTERM, SIGKILL after 5 s) and reaped before this returns.
    Each worker's kernel gets one thread unless ``settings.workers`` is set.
    """
    specs = run.specs
    settings = run.settings
    if settings.workers is None:
        settings = replace(settings, workers=1)
    ctx = _mp_context()
    todo = deque(_submission_order(specs))
    workers: dict[int, tuple] = {}  # index in specs -> (process, pipe end)
    try:
        while todo or workers:
            while todo and len(workers) < processes:
                i = todo.popleft()
                with _signals_held():
                    workers[i] = _start_family(ctx, specs[i], settings, kwargs)
                    in_flight.append(i)
                run.set_row(i, FamilyRow.unfinished(specs[i], "running", "being computed"))
                run.elapsed = time.perf_counter() - t0
                run.save()
            bar.set_postfix_str(",".join(specs[i].key for i in workers))
            ready = set(wait([w for proc, conn in workers.values() for w in (conn, proc.sentinel)]))
            for i, (proc, conn) in list(workers.items()):
                if conn not in ready and proc.sentinel not in ready:
                    continue
                message = None
                if conn.poll():
                    try:
                        message = conn.recv()
                    except (EOFError, OSError):
                        message = None
                proc.join()
                conn.close()
                del workers[i]
                if message is None:
                    raise _WorkerFailed(
                        f"the worker process computing {specs[i].key} died ({_death(proc)})"
                    )
                kind, payload = message
                if kind == "error":
                    raise _WorkerFailed(payload)
                run.results.append(FamilyResult(spec=specs[i], row=payload))
                run.set_row(i, payload)
                in_flight.remove(i)
                run.elapsed = time.perf_counter() - t0
                run.save()
                bar.update(1)
    finally:
        with _signals_held():
            _stop_workers(list(workers.values()))


def _stop_workers(workers: Sequence[tuple]) -> None:
    """Terminate and reap worker processes: SIGTERM, then SIGKILL for any alive after 5 s."""
    for proc, _ in workers:
        if proc.is_alive():
            proc.terminate()
    for proc, conn in workers:
        proc.join(5.0)
        if proc.is_alive():
            proc.kill()
            proc.join()
        conn.close()


def save_final(run: Run) -> None:
    """Write the final summary; a write error makes the run ``failed`` (exit status 1)."""
    try:
        run.save(final=True)
    except OSError as exc:
        where = f" to {str(run.out)!r}" if run.out is not None else ""
        run.stop("failed", f"cannot write the summary{where}: {exc.strerror or exc}", EXIT_FAILED)
