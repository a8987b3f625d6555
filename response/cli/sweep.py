"""``dfcn-response sweep``: a sweep over ``N x j x p`` (or ``K``) into netCDF and phase maps.

``--K`` (instead of ``--p``) sweeps the stress ratio ``K = sigma_xx /
sigma_zz``: the members of each family matched by ``K``
(:func:`fixedpoints.matching.stress_ratio_member`), comparable across ``N``.

The subcommand of :mod:`response.cli.commands` (which registers it with
:func:`add_parser` and dispatches to :func:`run`). It calls
:func:`response.sweep` with a tqdm progress bar, keeps every finished
case under ``--store`` (default ``OUT/cases``: the same command with the
same ``--out`` resumes a killed run), and writes ``OUT/sweep.nc`` and
``OUT/sweep.png`` (:func:`response.sweeps.plot.sweep_figure`), each replaced
atomically (:mod:`response.util.atomic`: a full disk is one line on stderr,
exit status 1, and no partial file).

``--out`` is locked for the run (:func:`response.util.folders.folder_lock`: a
second sweep into it is refused). The cases run in
:func:`response.util.workers.pool_size` processes, ``min(--workers, cases,
usable CPUs)``, which die with the command (:func:`response.util.workers.die_with_parent`:
a sweep killed with SIGKILL leaves no worker computing).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from collections.abc import Iterator, Sequence
from concurrent.futures import Executor, ProcessPoolExecutor
from contextlib import ExitStack, contextmanager
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from response.modes import MAX_SLOW_LEVELS
from response.report.catalogue import MATCHED_P
from response.sweeps.plot import sweep_figure
from response.sweeps.runner import sweep
from response.util.atomic import write_atomically, write_file_atomically
from response.util.folders import FolderError, folder_lock
from response.util.workers import die_with_parent, pool_size

from .options import CUTOFF_HELP, RANGES, Entry, add_options, numeric, option, switch

if TYPE_CHECKING:
    import xarray as xr

__all__ = ["DEFAULTS", "EXIT_STATUS", "QUICK", "add_parser", "run"]

#: Defaults of the options (``--quick`` replaces those it names).
DEFAULTS = {
    "N": (2, 3, 4),
    "j": (0, 1, 2, 3),
    "p": (3.0, 10.0, 30.0),
    "tol": 1e-4,
    "window": "converge",
    "extend": 10,
    "depth": 100.0,
    "nz": 12,
}
#: ``--quick``: the 8-fold j = 1, 2 families at p = 3, 10 on small windows (seconds).
QUICK = {
    "N": (2,),
    "j": (1, 2),
    "p": (3.0, 10.0),
    "tol": 1e-3,
    "window": "given",
    "extend": 2,
    "depth": 20.0,
    "nz": 5,
}


#: Exit statuses of ``dfcn-response sweep``.
EXIT_STATUS: dict[int, str] = {
    0: "the sweep finished (a case it could not compute is flagged with its reason)",
    1: "an error (a traceback) or an unwritable file (one line); finished cases are kept in "
    "--store",
    2: "invalid options, an unusable --out or --store, or an --out in use (nothing computed)",
    130: "interrupted by SIGINT (Ctrl-C); finished cases are kept in --store: the same command "
    "resumes",
    143: "terminated by SIGTERM; the same",
}


def _options() -> dict[str, Sequence[Entry]]:
    """The option table of ``sweep``, by group.

    A numeric option's ``key`` names its range in
    :data:`response.cli.options.RANGES` where the sweep's own bounds differ
    from the report's (see there).
    """
    D, Q = DEFAULTS, QUICK

    def both(name: str, fmt=str) -> str:
        d, q = D[name], Q[name]
        show = (lambda v: ",".join(f"{x:g}" for x in v)) if isinstance(d, tuple) else fmt
        return f"default {show(d)}, --quick {show(q)}"

    cases: tuple[Entry, ...] = (
        numeric(
            "--N",
            key="sweep-N",
            integer=True,
            many=True,
            metavar="N,..",
            help=f"4N-fold models [integers {RANGES['sweep-N']}; {both('N')}]",
        ),
        numeric(
            "--j",
            integer=True,
            many=True,
            metavar="J,..",
            help="families: 0 = isotropic, else j as in Socolar 2003 (j > 4N - 1 is flagged "
            f"invalid for that N) [integers {RANGES['j']}; {both('j')}]",
        ),
        (
            numeric(
                "--p",
                key="sweep-p",
                many=True,
                metavar="P,..",
                help="family parameter p: normal-form members q0 = x0 = 1 "
                f"[numbers {RANGES['sweep-p']}; {both('p')}]",
            ),
            numeric(
                "--K",
                many=True,
                metavar="K,..",
                help="stress ratio K = sigma_xx/sigma_zz instead of --p: the member of each "
                f"family with that K, matched at p = {MATCHED_P:g} (j = 0 only at K = 1; a K the "
                f"family cannot reach is flagged inadmissible) [numbers {RANGES['K']}; no "
                "default]",
            ),
        ),
    )
    numerics: tuple[Entry, ...] = (
        switch(
            "--kernel",
            "also compute each case's kernel and its peaks (peak count in the phase maps)",
        ),
        switch(
            "--far-field",
            "also compute each case's far field from its slow modes at z = 1e3..1e5 and its "
            "peaks (the ff_ fields; its peak count in the phase maps without --kernel)",
        ),
        numeric(
            "--tol",
            key="sweep-tol",
            metavar="TOL",
            help="window tolerance of the fixed points and the kernels' tol "
            f"[{RANGES['sweep-tol']}; {both('tol', '{:g}'.format)}]",
        ),
        numeric(
            "--cutoff",
            metavar="F_MIN",
            help=CUTOFF_HELP[:-1] + "; a case beyond its member's range is flagged as its error]",
        ),
        option(
            "--window",
            choices=("converge", "given"),
            help="slow modes: extend the window until they agree (converge), or keep the one "
            f"tol picks and compare with --extend more weak levels (given) [{both('window')}]",
        ),
        numeric(
            "--extend",
            integer=True,
            metavar="E",
            help=f"weak levels added per window comparison [levels {RANGES['extend']}; "
            f"{both('extend')}]",
        ),
        numeric(
            "--max-levels",
            integer=True,
            default=MAX_SLOW_LEVELS,
            metavar="L",
            help="most levels of a window (--window converge) "
            f"[integer {RANGES['max-levels']}; default {MAX_SLOW_LEVELS}]",
        ),
        numeric(
            "--depth",
            key="sweep-depth",
            metavar="D",
            help=f"kernel depth [lambda, {RANGES['sweep-depth']}; {both('depth', '{:g}'.format)}]",
        ),
        numeric(
            "--nz",
            key="sweep-nz",
            integer=True,
            metavar="NZ",
            help=f"kernel depths, geometric 1..depth [integer {RANGES['sweep-nz']}; {both('nz')}]",
        ),
        switch("--quick", "small sweep on small windows (seconds): the --quick values above"),
    )
    execution: tuple[Entry, ...] = (
        (
            numeric(
                "--workers",
                key="sweep-workers",
                integer=True,
                metavar="W",
                help="processes running the cases, at most one per case and one per usable CPU "
                f"(min(W, cases, CPUs)) [integer {RANGES['sweep-workers']}; default: one per "
                "usable CPU]",
            ),
            option(
                "--dask",
                metavar="ADDRESS",
                help="run the cases on a Dask cluster: a scheduler address, or 'local' for a "
                'local cluster (needs the dask extra: pip install -e ".[dask]")',
            ),
        ),
        option(
            "--out",
            metavar="DIR",
            help="output folder (created) [default ./dfcn-sweep-YYYYmmdd-HHMMSS]",
        ),
        option(
            "--store",
            metavar="DIR",
            help="folder of the finished cases (resume) [default OUT/cases]",
        ),
        switch("--no-progress", "do not show the progress bar"),
    )
    return {"cases": cases, "numerics": numerics, "execution and output": execution}


def add_parser(sub, formatter_class) -> argparse.ArgumentParser:
    """Register ``sweep`` on the subparsers ``sub`` of ``dfcn-response``."""
    par = sub.add_parser(
        "sweep",
        formatter_class=formatter_class,
        help="slow modes (and kernels, far fields) over N x j x p (or K): netCDF and phase maps",
        description="Sweep the 4N-fold families over N x j x p, or N x j x K with --K (the "
        "members with stress ratio K = sigma_xx/sigma_zz, comparable across N): every case's "
        "slow modes (kind, c, D or b, convergence between windows) and, with --kernel, its "
        "kernel's peaks, with --far-field its far field's. Writes OUT/sweep.nc (one dimension "
        "per swept parameter; inadmissible cases flagged with their reason) and OUT/sweep.png "
        "(response type and peak count over (N, p) or (N, K) for each j; c and D against N). "
        "Finished cases are kept under "
        "--store, so the same command resumes a killed run.",
        epilog="exit status:\n"
        + "\n".join(f"  {code:<3}  {text}" for code, text in EXIT_STATUS.items()),
    )
    add_options(par, _options())
    return par


def _quantities(args) -> tuple[str, ...]:
    """What every case computes: the slow modes, and the kernel and the far field if asked."""
    asked = {"kernel": args.kernel, "far_field": args.far_field}
    return ("modes", *(name for name, on in asked.items() if on))


def _option(args, name: str):
    given = getattr(args, name)
    if given is not None:
        return given
    return (QUICK if args.quick else DEFAULTS)[name]


def _folder(path: Path, option: str, parser) -> Path:
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / ".write-test"
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        parser.error(f"cannot write to {option} {str(path)!r}: {exc.strerror or exc}")
    return path


@contextmanager
def _process_pool(workers: int) -> Iterator[ProcessPoolExecutor]:
    """A pool of ``workers`` processes that die with this one, stopped at once if the block raises.

    A sweep stopped by SIGINT or SIGTERM, or by an error, terminates the
    workers instead of waiting for the cases they compute, whose results
    would be dropped (SIGTERM on ``--quick --workers 2`` took 9.3 s to exit,
    1.0 s now; minutes for large cases); the pool is then shut down and its
    processes reaped.
    """
    pool = ProcessPoolExecutor(
        max_workers=workers, initializer=die_with_parent, initargs=(os.getpid(),)
    )
    try:
        yield pool
    except BaseException:
        terminate = getattr(pool, "terminate_workers", None)  # Python >= 3.14
        if terminate is not None:
            terminate()
        else:  # the processes, before shutdown() forgets them
            procs = list((getattr(pool, "_processes", None) or {}).values())
            pool.shutdown(wait=False, cancel_futures=True)
            for proc in procs:
                proc.terminate()
        raise
    finally:
        pool.shutdown(wait=True)


def _executor(args, parser, stack: ExitStack, cases: int) -> Executor:
    """A process pool of :func:`pool_size` workers dying with this process, or a Dask executor."""
    if args.dask is None:
        return stack.enter_context(_process_pool(pool_size(args.workers, cases)))
    try:
        from distributed import Client
    except ImportError:
        parser.error('--dask needs the dask extra: pip install -e ".[dask]"')
    address = None if args.dask == "local" else args.dask
    try:
        client = stack.enter_context(Client(address, timeout="10s"))
    except (OSError, TimeoutError, ValueError) as exc:
        parser.error(f"--dask: cannot connect to {args.dask!r}: {exc}")
    return client.get_executor()


def _resume_hint(store: Path, why: str = "stopped") -> None:
    """Said when the sweep stops early (interrupted, a worker died, a file not written)."""
    done = len(list(store.glob("*.json")))
    print(
        f"dfcn-response sweep: {why}; {done} finished cases are kept in {store}: the same "
        "command resumes from them",
        file=sys.stderr,
    )


def run(args, parser, argv: Sequence[str]) -> int:
    """Run ``dfcn-response sweep`` (parsed ``args``); returns the exit status."""
    out = _folder(Path(args.out or f"dfcn-sweep-{time.strftime('%Y%m%d-%H%M%S')}"), "--out", parser)
    with ExitStack() as stack:
        try:
            stack.enter_context(folder_lock(out))
        except FolderError as exc:
            parser.error(f"argument --out: {exc}")
        store = _folder(Path(args.store) if args.store else out / "cases", "--store", parser)
        try:
            return _run(args, parser, argv, out, store)
        except OSError as exc:  # a full disk: one line, no traceback
            where = f": {exc.filename!r}" if exc.filename else ""
            _resume_hint(store, f"failed: {exc.strerror or exc}{where}")
            return 1


def _run(args, parser, argv: Sequence[str], out: Path, store: Path) -> int:
    """The sweep into ``out`` (locked) and ``store``; the exit status."""
    t0 = time.perf_counter()
    parameter = {"p": _option(args, "p")} if args.K is None else {"K": args.K}
    (values,) = parameter.values()
    cases = math.prod(len(v) for v in (_option(args, "N"), _option(args, "j"), values))
    with ExitStack() as stack:
        executor = _executor(args, parser, stack, cases)
        try:
            ds = sweep(
                _option(args, "N"),
                _option(args, "j"),
                **parameter,
                quantities=_quantities(args),
                tol=_option(args, "tol"),
                window=_option(args, "window"),
                extend=_option(args, "extend"),
                max_levels=args.max_levels,
                depth=_option(args, "depth"),
                n_z=_option(args, "nz"),
                cutoff=args.cutoff,
                executor=executor,
                store=store,
                progress=not args.no_progress,
            )
        except OSError:
            raise  # said by run(), with the resume hint
        except BaseException:
            _resume_hint(store)
            raise
    elapsed = time.perf_counter() - t0
    ds.attrs["command"] = " ".join(["dfcn-response", *argv])
    nc, png = out / "sweep.nc", out / "sweep.png"
    write_file_atomically(nc, ds.to_netcdf)
    fig = sweep_figure(ds)
    write_atomically(png, lambda fh: fig.savefig(fh, format="png", dpi=110), binary=True)
    print(table(ds))
    n = ds.attrs["n_cases"]
    print(
        f"{n} cases ({ds.attrs['n_ok']} ok; {ds.attrs['n_from_store']} read from {store}) "
        f"in {elapsed:.1f} s"
        + ("" if args.cutoff is None else f"; cutoff f_min = {args.cutoff:g} f0")
    )
    print(f"dataset: {nc}\nfigure: {png}")
    return 0


def table(ds: xr.Dataset) -> str:
    """One line per case: status, response type, slow modes, convergence (and peaks).

    With kernels, their peak count and width exponent (``peaks``, ``width exp``); with far
    fields, theirs at ``z = 1e4`` and over ``z = 1e3 .. 1e5`` (``ff peaks``, ``ff width``;
    ``-`` where the far field does not exist, ``ff_ok`` False: its reason is in sweep.nc).
    """
    kernel, far = "n_peaks" in ds, "ff_n_peaks" in ds
    par = ds.attrs["parameter"]
    head = f"{'case':<16}{'status':<14}{'kind':<19}{'modes':>5} {'top':>4} {'conv':>5}"
    head += f"{'peaks':>6}{'width exp':>11}" if kernel else ""
    head += f"{'ff peaks':>9}{'ff width':>10}" if far else ""
    lines = [head + "  top-controlled |c| (D or b), distinct, first 3"]
    for N in ds.N.values:
        for j in ds.j.values:
            for v in ds[par].values:
                lines.append(_line(ds.sel({"N": N, "j": j, par: v}), par, kernel, far))
    return "\n".join(lines)


def _peaks(n: int, w: float, widths: tuple[int, int]) -> str:
    """A peak count and a width exponent in columns ``widths`` (``-`` for what is missing)."""
    count = f"{n:>{widths[0]}}" if n >= 0 else f"{'-':>{widths[0]}}"
    return count + (f"{w:>{widths[1]}.3f}" if np.isfinite(w) else f"{'-':>{widths[1]}}")


def _line(case: xr.Dataset, par: str, kernel: bool, far: bool = False) -> str:
    family = "j" + str(int(case.j)) if case.j else "iso"
    key = f"{4 * int(case.N)}f-{family}-{par}{float(case[par]):g}"
    status = str(case.status.values)
    if status != "ok":
        return f"{key:<16}{status:<14}{str(case.reason.values)[:70]}"
    text = (
        f"{key:<16}{status:<14}{str(case.kind.values):<19}{int(case.n_modes):>5} "
        f"{int(case.n_top):>4} {'yes' if case.converged else 'no':>5}"
    )
    if kernel:
        text += _peaks(int(case.n_peaks), float(case.width_exponent), (6, 11))
    if far:
        text += _peaks(int(case.ff_n_peaks), float(case.ff_width_exponent), (9, 10))
    top = (case.mode_side == "top").values
    modes = sorted(
        zip(np.abs(case.c.values[top]), case.D.values[top], case.b.values[top], strict=True)
    )
    texts = [f"{c:.4g} ({'D' if np.isfinite(d) else 'b'} {d if np.isfinite(d) else b:.4g})"
             for c, d, b in modes]  # fmt: skip
    return text + "  " + ", ".join(list(dict.fromkeys(texts))[:3])
