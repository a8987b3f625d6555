"""Command line: ``dfcn-response`` (the same as ``python -m response``).

With no arguments it runs the default report (see README, "The default
report"). Subcommands: ``report`` (the default), ``family`` (one family with
chosen parameters), ``modes`` (the slow-mode table only), ``kernel`` (write
one kernel to ``.npz``), ``sweep`` (:mod:`response.cli.sweep`) and ``select``
(:mod:`response.cli.select`). The command line is the only part of the
package that prints.

Every option is checked before anything is computed: its type (a number is a
number), finiteness, range (the ranges in :data:`response.cli.options.RANGES`,
quoted by ``--help``), its consistency with the other options (``--depths``
within ``--depth``, ``--j`` within ``4N - 1``, ``--angle`` only with a tilted
load, ...; :mod:`response.cli.resolve`), and that the output paths can be
written. A bad one gives one line on stderr naming the option, the allowed
range and the value given.

The report folder (``--out``) is locked for the run (a second run on it is
refused) and must be new or empty, or an earlier report's (one holding its
summary.json): that one is refused unless ``--overwrite`` is given, and then
the files the earlier summary lists are removed before the run starts, a
user's file beside them kept (:mod:`response.report.folder`,
:mod:`response.util.folders`); any other non-empty folder is refused.
The families run in :func:`response.report.runner.run_families`, which keeps
summary.json and summary.csv current with the run's status and runs the
families in ``--processes`` worker processes (default: one per usable CPU, at
most one per family; ``--processes 1`` runs them one after the other in this
process), which die with the command even when it is killed with SIGKILL
(:func:`response.util.workers.die_with_parent`). The report, family and
kernel subcommands print the main columns of the summary table, at most 100
characters wide, and ``--wide`` every column
(:func:`response.report.tables.summary_table`); summary.csv has every field
either way. The command line only writes files: it runs matplotlib with the
non-interactive Agg backend whatever ``MPLBACKEND`` says, and imports
matplotlib only to draw (``--help`` never does).

Exit status (:data:`EXIT_STATUS`):

- 0: the run finished (families that failed are recorded in the summary);
- 1: the run failed: an error outside the families' own stages, or
  summary.json, summary.csv or the ``--npz`` file could not be written (one
  line on stderr; summary.json says ``failed`` where it could still be
  written). A figure that cannot be written is a failure of its family's
  ``figures`` stage, recorded in its row like any other;
- 2: invalid options, or an output path that cannot be used or that another
  run holds (nothing is computed, nothing is written);
- 130: interrupted by SIGINT (Ctrl-C), 143: terminated by SIGTERM (the
  summary says ``interrupted`` and holds every family that finished).
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from importlib.metadata import version
from pathlib import Path
from textwrap import fill

from response.report.catalogue import default_families
from response.report.runner import (
    EXIT_FAILED,
    EXIT_OK,
    EXIT_SIGINT,
    EXIT_SIGTERM,
    Run,
    Terminated,
    run_families,
    save_final,
    sigterm_stops_the_run,
)
from response.report.stages import FamilyResult
from response.report.summary import save_kernel_npz
from response.report.tables import WIDTH, modes_table, summary_table
from response.util.workers import pool_size

from . import select
from . import sweep as sweep_cli
from .options import CUTOFF_HELP, RANGES, Entry, add_options, numeric, option, switch
from .resolve import (
    DEFAULTS,
    QUICK,
    check_cutoffs,
    check_load,
    npz_path,
    one_family,
    only_families,
    report_folder,
    run_settings,
)

SUBCOMMANDS = ("report", "family", "modes", "kernel", "sweep", "select")


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line on stderr and exit status 2."""

    def error(self, message: str):  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message.splitlines()[0]}\n")


class _Formatter(argparse.RawDescriptionHelpFormatter):
    """Help 100 characters wide; descriptions and epilogs keep their line breaks.

    A line longer than the width is wrapped (the descriptions given as one
    long line), the others are printed as written.
    """

    def __init__(self, prog: str) -> None:
        super().__init__(prog, max_help_position=30, width=100)

    def _fill_text(self, text: str, width: int, indent: str) -> str:
        return "\n".join(
            fill(line, width, initial_indent=indent, subsequent_indent=indent)
            if len(indent + line) > width
            else indent + line
            for line in text.splitlines()
        )


# ---------------------------------------------------- validation at the door

#: Invalid options or an unusable output path (the other statuses are a run's:
#: :mod:`response.report.runner`).
EXIT_USAGE = 2

#: Exit statuses of ``dfcn-response`` (see the module notes).
EXIT_STATUS: dict[int, str] = {
    EXIT_OK: "the run finished (failed families are recorded in the summary)",
    EXIT_FAILED: "the run failed, or an output file could not be written",
    EXIT_USAGE: "invalid options, or an output path unusable or in use (nothing computed)",
    EXIT_SIGINT: "interrupted by SIGINT (Ctrl-C); a report's summary holds what finished",
    EXIT_SIGTERM: "terminated by SIGTERM; a report's summary holds what finished",
}


def _numerics(*, kernel: bool, processes: bool) -> list[Entry]:
    """The numerics options of report, family and kernel (``kernel=False``: of modes)."""
    D, Q = DEFAULTS, QUICK
    options: list[Entry] = [
        numeric(
            "--tol",
            metavar="TOL",
            help=f"relative tolerance on sigma_zz: picks the window of strength levels (tol= of "
            f"the fixed-point constructors), bounds aliasing (sets dx) and periodic images, and "
            f"sets the convergence flags [dimensionless, {RANGES['tol']}; default {D.tol:g}, "
            f"--quick {Q.tol:g}]",
        ),
        numeric(
            "--cutoff",
            metavar="F_MIN",
            help=CUTOFF_HELP[:-1] + ("; the 6-fold families run without it]" if processes else "]"),
        ),
        switch(
            "--quick",
            f"reduced sizes for tests: depth {Q.depth:g}, depths "
            f"{','.join(f'{d:g}' for d in Q.depths)}, tol {Q.tol:g}, {Q.extend} extra levels in "
            "the slow modes' and neutral counts' window checks, coarse grids (seconds per family)",
        ),
    ]
    if not kernel:
        return options
    options += [
        numeric(
            "--depth",
            unit="lambda",
            metavar="D",
            help=f"slab thickness d [lambda, {RANGES['depth']}; default {D.depth:g}, "
            f"--quick {Q.depth:g}]",
        ),
        numeric(
            "--depths",
            name="depth",
            unit="lambda",
            many=True,
            merge=True,
            metavar="Z1,Z2,..",
            help=f"depths of the profile and collapse plots [lambda, each {RANGES['depth']} "
            f"and <= depth; default {','.join(f'{d:g}' for d in D.depths)}]",
        ),
        numeric(
            "--nz",
            integer=True,
            metavar="N",
            help=f"number of uniformly spaced depths d/N..d of the heat map (geometrically spaced "
            f"depths from {D.z_min:g} are added for the fits) [integer {RANGES['nz']}; "
            f"default {D.n_z}]",
        ),
        numeric(
            "--max-doublings",
            integer=True,
            metavar="N",
            help=f"--grids uniform only: period doublings allowed while the periodic-images "
            f"estimate exceeds tol (not for elliptic kernels) [integer {RANGES['max-doublings']}; "
            f"default {D.max_doublings}, --quick {Q.max_doublings}]",
        ),
        numeric(
            "--workers",
            integer=True,
            metavar="N",
            help="threads solving wavenumbers and FFTs (the BLAS is held to one thread each) "
            f"[integer {RANGES['workers']}; default: one per usable CPU, at most 8"
            + ("; 1 with several --processes]" if processes else "]"),
        ),
    ]
    if processes:
        options.append(
            numeric(
                "--processes",
                integer=True,
                metavar="P",
                help="worker processes running the families, one family at a time each, with one "
                "kernel thread each unless --workers N is given (then P x N threads in all); 1 = "
                f"one after the other in this process [integer {RANGES['processes']}; default: "
                "one per usable CPU; never more than the families or the usable CPUs]",
            )
        )
    options.append(
        option(
            "--grids",
            choices=("per-depth", "uniform"),
            help="wavenumber grids: one refined per depth until its truncation and "
            "periodic-images errors are below tol, or one uniform grid for all depths "
            f"(period 4 max(1,|c|) d) [default {D.grids}]",
        )
    )
    return options


#: The load options of report, family and kernel.
_LOAD: tuple[Entry, ...] = (
    option(
        "--load",
        choices=("needle", "tilted", "proportional"),
        help="top load: 'needle' = vertical force into the two chains nearest the vertical, "
        "'tilted' = the same two chains weighted to tilt the force by --angle, "
        "'proportional' = proportional to the background downward densities "
        f"[default {DEFAULTS.load}]",
    ),
    numeric(
        "--w0",
        "--footprint",
        dest="w0",
        unit="lambda",
        metavar="W",
        help=f"Gaussian footprint width (standard deviation) of the load; 0 = point load "
        f"[lambda, {RANGES['w0']}; default {DEFAULTS.w0:g}]",
    ),
    numeric(
        "--angle",
        unit="degrees",
        metavar="DEG",
        help="--load tilted only: tilt of the load from the vertical, towards +x; |angle| <= "
        "theta_1, the needle chains' angle (30 deg 6-fold, 45/N deg 4N-fold) [degrees, "
        f"{RANGES['angle']}; default 0]",
    ),
    numeric(
        "--level",
        integer=True,
        metavar="M",
        help="needle or tilted load only: strength level m of the load, within the fixed "
        f"point's window of levels [integer {RANGES['level']}; default: the level "
        "carrying most stress]",
    ),
)


def _run_options(*, kernel: bool = True, processes: bool = False) -> dict[str, Sequence[Entry]]:
    """The numerics and (with a kernel) load groups (``processes``: report's --processes)."""
    groups: dict[str, Sequence[Entry]] = {"numerics": _numerics(kernel=kernel, processes=processes)}
    if kernel:
        groups["load"] = _LOAD
    return groups


#: The options choosing one family (family, modes, kernel).
_FAMILY: tuple[Entry, ...] = (
    numeric(
        "--a",
        metavar="A",
        help="6-fold model with P_down = a (a = 1 isotropic; a < 1 transmits no force) "
        f"[dimensionless, {RANGES['a']}; no default]",
    ),
    numeric(
        "--N",
        integer=True,
        metavar="N",
        help=f"4N-fold model (N = 2: 8-fold, N = 3: 12-fold) [integer {RANGES['N']}; no default]",
    ),
    numeric(
        "--j",
        integer=True,
        metavar="J",
        help="anisotropic family j of the 4N-fold model, 1 <= j <= 4N-1 (j < 2N symmetric, "
        "j >= 2N antisymmetric, as in Socolar 2003); 0 = the isotropic point [default 0]",
    ),
    numeric(
        "--p",
        metavar="P",
        help=f"4N-fold parameter p (P = p^(-2^m) ...) [dimensionless, {RANGES['p']}; "
        f"default {DEFAULTS.p:g}]",
    ),
    (
        option(
            "--symmetric",
            dest="symmetric",
            action="store_const",
            const=True,
            help="for j < 2N: the mirror-symmetric vector sqrt2 cos(j theta_n) [the default]",
        ),
        option(
            "--antisymmetric",
            dest="symmetric",
            action="store_const",
            const=False,
            help="for j < 2N: its antisymmetric partner sqrt2 sin(j theta_n) (the paper's 4N - j)",
        ),
    ),
)


def _family_options(*, required: bool) -> dict[str, Sequence[Entry]]:
    """The family group; ``required=False`` (modes): omitting it runs every default family."""
    return {"family" + ("" if required else " (omit for every default family)"): _FAMILY}


def _output(*, out: str | None = None, table: bool = True) -> dict[str, Sequence[Entry]]:
    """The output group; ``out``: the default of ``--out``, if it has one."""
    options: list[Entry] = []
    if out is not None:
        options += [
            option(
                "--out",
                metavar="DIR",
                help="report folder: new or empty, or an earlier report's with --overwrite; one "
                f"run at a time (a folder in use is refused) [default {out}]",
            ),
            switch(
                "--overwrite",
                "replace the earlier report in --out (the files its summary.json lists are "
                "removed first, nothing else); without it such a folder is refused, and a "
                "non-empty folder that holds no report always is",
            ),
        ]
    if table:
        options.append(
            switch(
                "--wide",
                "print every column of the summary table (window, neutral counts, all "
                "top-controlled slow modes, both peak exponents; over 200 characters wide) "
                f"[default: the main columns, at most {WIDTH} characters wide]",
            )
        )
    options.append(switch("--no-progress", "do not show progress bars"))
    return {"output": options}


_EXIT_LINES = "\n".join(f"  {code:<3}  {text}" for code, text in EXIT_STATUS.items())
_EXIT_EPILOG = "exit status:\n" + _EXIT_LINES


def build_parser() -> argparse.ArgumentParser:
    """The argument parser (subcommands report, family, modes, kernel, sweep, select)."""
    D = DEFAULTS
    top = _Parser(
        prog="dfcn-response",
        formatter_class=_Formatter,
        description=(
            "Stress response of directed force chain network (DFCN) slabs.\n\n"
            f"With no subcommand, runs 'report': the {len(default_families())} default families, "
            "the 6-fold benchmark (a = 1, 1.5, 2, 3),\nevery 8-fold family (isotropic, "
            "symmetric j = 1, 2, 3, antisymmetric j = 4..7) and every 12-fold\nfamily "
            f"(symmetric j = 1..5, antisymmetric j = 6..11) at p = {D.p:g}, depth {D.depth:g} "
            f"lambda, tol {D.tol:g};\nwrites figures, summary.json and summary.csv into a "
            "folder and prints a summary table.\nLengths are in units of the mean splitting "
            "length lambda."
        ),
        epilog=(
            "subcommands (each has --help):\n"
            "  report   the default report (all families)       dfcn-response [report] "
            "[--out DIR] ...\n"
            "  family   one family with chosen parameters       dfcn-response family --N 2 "
            "--j 1 --p 10\n"
            "  modes    print only the slow-mode table          dfcn-response modes [--a 2 | "
            "--N 3 --j 1]\n"
            "  kernel   write one kernel to .npz                dfcn-response kernel --a 2 "
            "--npz k.npz\n"
            "  sweep    slow modes over N x j x p, phase maps   dfcn-response sweep --quick\n"
            "  select   which fixed point the plates select    dfcn-response select "
            "--preset BC1\n\nexit status of report, family, modes and kernel (sweep and "
            "select: see their --help):\n" + _EXIT_LINES
        ),
    )
    top.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    sub = top.add_subparsers(dest="command", metavar="{report,family,modes,kernel,sweep,select}")

    rep = sub.add_parser(
        "report",
        formatter_class=_Formatter,
        epilog=_EXIT_EPILOG,
        help="the default report (all families)",
        description="Run every default family and write the report folder.",
    )
    add_options(
        rep,
        {
            "families": (
                numeric(
                    "--p",
                    metavar="P",
                    help=f"p of every 4N-fold family [dimensionless, {RANGES['p']}; default "
                    f"{D.p:g}]",
                ),
                option(
                    "--only",
                    metavar="KEY,..",
                    help="run only these families (keys as in the summary: 6f-a1, 6f-a1.5, 6f-a2, "
                    "6f-a3, 8f-iso, 8f-j1 .. 8f-j7, 12f-j1 .. 12f-j11) [default: all]",
                ),
            ),
            **_run_options(processes=True),
            **_output(out="./dfcn-report-YYYYmmdd-HHMMSS"),
        },
    )

    fam = sub.add_parser(
        "family",
        formatter_class=_Formatter,
        epilog=_EXIT_EPILOG,
        help="one family with chosen parameters",
        description="Run one family (figures, summary.json, summary.csv; optionally the kernel "
        "as .npz). Give --a for the 6-fold model or --N [--j] for a 4N-fold one.",
    )
    npz = option(
        "--npz",
        metavar="FILE",
        help="also write the kernel to this .npz file (as for 'kernel --npz'; checked before "
        "the computation)",
    )
    add_options(
        fam,
        {
            **_family_options(required=True),
            **_run_options(),
            **_output(out="./dfcn-KEY-YYYYmmdd-HHMMSS, KEY the family's key, e.g. 8f-j1-p10"),
            None: (npz,),
        },
    )

    mod = sub.add_parser(
        "modes",
        formatter_class=_Formatter,
        epilog=_EXIT_EPILOG,
        help="print only the slow-mode table",
        description="Print every slow mode (c, D or b, kind, controlling side, convergence) of "
        "one family or of every default family; no kernel is computed.",
    )
    add_options(
        mod,
        {**_family_options(required=False), **_run_options(kernel=False), **_output(table=False)},
    )

    ker = sub.add_parser(
        "kernel",
        formatter_class=_Formatter,
        epilog=_EXIT_EPILOG,
        help="write one kernel to .npz",
        description="Compute one family's kernel and write x, z, k, sigma_zz, sigma_xz, "
        "sigma_xx (shape (nz, nx)), transmitted and metadata (JSON) to .npz.",
    )
    npz = option(
        "--npz",
        metavar="FILE",
        default="kernel.npz",
        help="output file, overwritten if it exists ('.npz' is appended if missing; its folder "
        "must exist) [default kernel.npz]",
    )
    add_options(
        ker, {**_family_options(required=True), **_run_options(), **_output(), None: (npz,)}
    )
    sweep_cli.add_parser(sub, _Formatter)
    select.add_parser(sub, _Formatter)
    return top


def _version() -> str:
    try:
        return version("dfcn")
    except Exception:  # noqa: BLE001
        return "unknown"


def _command_line(argv: Sequence[str]) -> str:
    return " ".join(["dfcn-response", *argv])


def _report_stop(run: Run) -> None:
    """One line on stderr for a run that did not complete."""
    n = len(run.finished_rows)
    where = ""
    if run.out is not None and (run.out / "summary.json").is_file():
        where = f"; summary ({run.status}) in {run.out / 'summary.json'}"
    print(
        f"dfcn-response: {run.status}: {run.reason}; {n} of {_families(len(run.rows))} "
        f"finished{where}",
        file=sys.stderr,
    )


def _cmd_report(args, parser, argv) -> int:
    settings = run_settings(args, parser)
    specs = only_families(args, parser, default_families(settings.p))
    if settings.level is not None or settings.load == "tilted":
        for spec in specs:
            check_load(spec, settings, parser)
    check_cutoffs(specs, settings, parser)
    # Capped at the families and the usable CPUs, as a sweep's workers are.
    processes = pool_size(args.processes, len(specs))
    with report_folder(args, parser, "dfcn-report") as out:
        run = run_families(
            specs,
            settings,
            out=out,
            progress=not args.no_progress,
            command=_command_line(argv),
            processes=processes,
        )
        return _finish(run, wide=args.wide)


def _finish(run: Run, *, wide: bool) -> int:
    """Print the table and footer of a report run (and why it stopped); its exit status."""
    rows = [r for r in run.rows if r.status != "not-run"]
    if run.status != "complete":
        if rows:
            print(summary_table(rows, wide=wide))
        _report_stop(run)
        return run.code
    s = run.settings
    print(summary_table(rows, wide=wide))
    print(
        f"settings: p = {s.p:g}, depth = {s.depth:g} lambda, tol = {s.tol:g} "
        f"on sigma_zz, load = {s.load} (w0 = {s.w0:g} lambda), dx = "
        f"{s.dx():.3g} lambda"
        + ("" if s.cutoff is None else f", cutoff f_min = {s.cutoff:g} f0 (4N-fold)")
        + (" [--quick]" if s.quick else "")
    )
    n_ok = sum(r.status == "ok" for r in rows)
    print(f"{_families(len(rows))} ({n_ok} ok) in {run.elapsed:.1f} s")
    print(f"summary: {run.out / 'summary.json'}  {run.out / 'summary.csv'}")
    print(f"report written to {run.out.resolve()}")
    return run.code


def _families(n: int) -> str:
    return f"{n} famil{'y' if n == 1 else 'ies'}"


def _cmd_family(args, parser, argv) -> int:
    settings = run_settings(args, parser)
    spec = one_family(args, parser, settings)
    if spec is None:
        parser.error("choose a family: --a A (6-fold) or --N N [--j J] (4N-fold)")
    npz = npz_path(args.npz, parser) if args.npz else None
    progress = not args.no_progress
    with report_folder(args, parser, f"dfcn-{spec.key}") as out:
        command = _command_line(argv)
        run = run_families([spec], settings, out=out, progress=progress, command=command)
        if run.status == "complete" and npz is not None:
            (res,) = run.results
            if res.kernel is None and res.row.status == "no-transmission":
                print(f"no kernel to write: {res.row.reason}")
            elif res.kernel is None:
                run.stop("failed", f"no kernel to write to --npz: {res.row.reason}", EXIT_FAILED)
                save_final(run)
            elif _write_npz(res, npz, run):
                print(f"kernel written to {npz}")
            else:
                save_final(run)
        return _finish(run, wide=args.wide)


def _write_npz(res: FamilyResult, path: Path, run: Run) -> bool:
    """Write the kernel; on an OSError, mark ``run`` failed (exit status 1) and return False."""
    try:
        save_kernel_npz(res.kernel, path)
    except OSError as exc:
        run.stop("failed", f"cannot write --npz {str(path)!r}: {exc.strerror or exc}", EXIT_FAILED)
        return False
    return True


def _cmd_modes(args, parser, argv) -> int:
    settings = run_settings(args, parser)
    spec = one_family(args, parser, settings)
    specs = [spec] if spec is not None else default_families(settings.p)
    if spec is None:
        check_cutoffs(specs, settings, parser)
    run = run_families(
        specs,
        settings,
        out=None,
        progress=not args.no_progress,
        figures=False,
        compute_kernel=False,
    )
    rows = [r for r in run.rows if r.finished]
    if rows:
        print(modes_table(rows))
    if run.status != "complete":
        _report_stop(run)
        return run.code
    print(
        f"slow modes: lambda(k) = -i c k - D k^2 (hyperbolic) or -i c k - b|k| (elliptic); "
        f"converged = same c (abs) and D/b (rel) to {settings.slow_rtol:g} on windows extended "
        + (
            f"by {settings.extend} weak levels"
            if settings.cutoff is None
            else "by one strong level (in the 4N-fold families the weak end is the cutoff's, "
            f"f_min = {settings.cutoff:g} f0)"
        )
        + f"; p = {settings.p:g}, tol = {settings.tol:g}"
    )
    print(f"{_families(len(rows))} in {run.elapsed:.1f} s")
    return run.code


def _cmd_kernel(args, parser, argv) -> int:
    settings = run_settings(args, parser)
    spec = one_family(args, parser, settings)
    if spec is None:
        parser.error("choose a family: --a A (6-fold) or --N N [--j J] (4N-fold)")
    npz = npz_path(args.npz, parser)
    run = run_families([spec], settings, out=None, progress=not args.no_progress, figures=False)
    if run.status != "complete":
        _report_stop(run)
        return run.code
    (res,) = run.results
    print(summary_table([res.row], wide=args.wide))
    if res.kernel is None and res.row.status == "no-transmission":
        print(f"no kernel to write: {res.row.reason}")  # a result: nothing reaches the bottom
    elif res.kernel is None:
        # The kernel stage failed (a size refusal, a solver error): the one output is missing.
        run.stop("failed", f"no kernel to write to --npz: {res.row.reason}", EXIT_FAILED)
        _report_stop(run)
        return run.code
    elif _write_npz(res, npz, run):
        K = res.kernel
        print(
            f"kernel written to {npz}: sigma_zz shape {K.sigma_zz.shape} (nz, nx), "
            f"depth {K.depth:g}, period {K.period:g}, transmitted {K.transmitted:.6g}"
            + (
                ""
                if K.settings.cutoff is None
                else f", window m = {K.settings.window[0]}..{K.settings.window[1]} from the "
                f"cutoff f_min = {K.settings.cutoff:g} f0"
            )
        )
    else:
        _report_stop(run)
        return run.code
    print(f"took {run.elapsed:.1f} s")
    return run.code


def _agg_backend() -> None:
    """matplotlib's non-interactive Agg backend whatever ``MPLBACKEND`` says (the CLI writes files).

    Set in the environment, so that it holds when matplotlib is first
    imported (an invalid ``MPLBACKEND`` would make that import fail) and in
    the worker processes; a matplotlib already imported (:func:`main` called
    from Python) is switched to it.
    """
    os.environ["MPLBACKEND"] = "agg"
    if "matplotlib" in sys.modules:
        sys.modules["matplotlib"].use("agg")


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``dfcn-response``; returns the exit status (:data:`EXIT_STATUS`)."""
    _agg_backend()
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] not in (*SUBCOMMANDS, "-h", "--help", "--version"):
        argv = ["report", *argv]
    parser = build_parser()
    args = parser.parse_args(argv)
    sub = parser._subparsers._group_actions[0].choices[args.command]  # noqa: SLF001
    handler = {
        "report": _cmd_report,
        "family": _cmd_family,
        "modes": _cmd_modes,
        "kernel": _cmd_kernel,
        "sweep": sweep_cli.run,
        "select": select.run,
    }[args.command]
    try:
        with sigterm_stops_the_run():
            return handler(args, sub, argv)
    except BrokenPipeError:  # output piped into e.g. head: stop quietly
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return EXIT_OK
    except KeyboardInterrupt:  # outside a run (checks, printing): nothing was written
        print("dfcn-response: interrupted by SIGINT", file=sys.stderr)
        return EXIT_SIGINT
    except Terminated:
        print("dfcn-response: terminated by SIGTERM", file=sys.stderr)
        return EXIT_SIGTERM


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
