"""Command line: ``dfcn-response`` (the same as ``python -m response``).

With no arguments it runs the default report (see README, "The default
report"). Subcommands: ``report`` (the default), ``family`` (one family with
chosen parameters), ``modes`` (the slow-mode table only) and ``kernel``
(write one kernel to ``.npz``). Invalid options give a one-line error and exit
status 2. This is the only module of the package that prints.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from collections.abc import Sequence
from dataclasses import replace
from importlib.metadata import version
from pathlib import Path

import matplotlib
from tqdm.auto import tqdm

from fixedpoints.linear import transport

from . import sweep_cli
from .catalogue import FamilySpec, default_families
from .loads import make_load
from .report import FamilyResult, run_family
from .settings import Settings, default_settings, quick_settings
from .summary import FamilyRow, save_kernel_npz, write_summary
from .tables import modes_table, summary_table

SUBCOMMANDS = ("report", "family", "modes", "kernel", "sweep")

#: The default and the ``--quick`` settings (the defaults the help texts quote).
DEFAULTS: Settings = default_settings()
QUICK: Settings = quick_settings()


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line on stderr and exit status 2."""

    def error(self, message: str):  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message.splitlines()[0]}\n")


class _Formatter(argparse.RawDescriptionHelpFormatter):
    def __init__(self, prog: str) -> None:
        super().__init__(prog, max_help_position=30, width=100)


# ------------------------------------------------------------------ parsing


def _positive(name: str, strict: bool = True):
    def conv(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number, got {text!r}") from None
        if not math.isfinite(v) or (v <= 0 if strict else v < 0):
            raise argparse.ArgumentTypeError(
                f"{name} must be a finite number {'>' if strict else '>='} 0, got {text}"
            )
        return v

    return conv


def _tol(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"tol must be a number, got {text!r}") from None
    if not 0 < v < 1:
        raise argparse.ArgumentTypeError(f"tol must lie in (0, 1), got {text}")
    return v


def _p(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"p must be a number, got {text!r}") from None
    if not (math.isfinite(v) and v > 1):
        raise argparse.ArgumentTypeError(f"p must be a finite number > 1, got {text}")
    return v


def _depths(text: str) -> tuple[float, ...]:
    try:
        vals = tuple(float(t) for t in text.replace(" ", "").split(",") if t)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"depths must be comma-separated numbers, got {text!r}"
        ) from None
    if not vals or not all(math.isfinite(v) and v > 0 for v in vals):
        raise argparse.ArgumentTypeError(f"depths must be positive numbers, got {text!r}")
    return tuple(sorted(set(vals)))


def _int_range(name: str, lo: int, hi: int | None = None):
    def conv(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be an integer, got {text!r}") from None
        if v < lo or (hi is not None and v > hi):
            bound = f">= {lo}" if hi is None else f"in [{lo}, {hi}]"
            raise argparse.ArgumentTypeError(f"{name} must be an integer {bound}, got {text}")
        return v

    return conv


def _add_run_options(p: argparse.ArgumentParser, *, kernel: bool = True) -> None:
    D, Q = DEFAULTS, QUICK
    g = p.add_argument_group("numerics")
    g.add_argument(
        "--tol",
        type=_tol,
        metavar="TOL",
        help=f"relative tolerance on sigma_zz: picks the window of strength levels (tol= of "
        f"the fixed-point constructors), bounds aliasing (sets dx) and periodic images, and "
        f"sets the convergence flags [dimensionless; default {D.tol:g}, --quick {Q.tol:g}]",
    )
    g.add_argument(
        "--quick",
        action="store_true",
        help=f"reduced sizes for tests: depth {Q.depth:g}, depths "
        f"{','.join(f'{d:g}' for d in Q.depths)}, tol {Q.tol:g}, {Q.extend} extra levels in "
        "the window checks, coarse grids (seconds per family)",
    )
    if not kernel:
        return
    g.add_argument(
        "--depth",
        type=_positive("depth"),
        metavar="D",
        help=f"slab thickness d [lambda; default {D.depth:g}, --quick {Q.depth:g}]",
    )
    g.add_argument(
        "--depths",
        type=_depths,
        metavar="Z1,Z2,..",
        help="depths of the profile and collapse plots, each <= depth [lambda; default "
        f"{','.join(f'{d:g}' for d in D.depths)}]",
    )
    g.add_argument(
        "--nz",
        type=_int_range("nz", 2),
        metavar="N",
        help=f"number of uniformly spaced depths d/N..d of the heat map (geometrically spaced "
        f"depths from {D.z_min:g} are added for the fits) [default {D.n_z}]",
    )
    g.add_argument(
        "--max-doublings",
        type=_int_range("max-doublings", 0, 4),
        metavar="N",
        help=f"uniform grids: period doublings allowed while the periodic-images estimate "
        f"exceeds tol (not for elliptic kernels) [default {D.max_doublings}, "
        f"--quick {Q.max_doublings}]",
    )
    g.add_argument(
        "--workers",
        type=_int_range("workers", 1, 64),
        metavar="N",
        help="threads solving wavenumbers and FFTs (the BLAS is held to one thread each) "
        "[default: one per usable CPU, at most 8]",
    )
    g.add_argument(
        "--grids",
        choices=("per-depth", "uniform"),
        help="wavenumber grids: one refined per depth until its truncation and "
        "periodic-images errors are below tol, or one uniform grid for all depths "
        f"(period 4 max(1,|c|) d) [default {D.grids}]",
    )
    ld = p.add_argument_group("load")
    ld.add_argument(
        "--load",
        choices=("needle", "tilted", "proportional"),
        help="top load: 'needle' = vertical force into the two chains nearest the vertical, "
        "'tilted' = the same two chains weighted to tilt the force by --angle, "
        "'proportional' = proportional to the background downward densities "
        f"[default {D.load}]",
    )
    ld.add_argument(
        "--w0",
        "--footprint",
        dest="w0",
        type=_positive("w0", strict=False),
        metavar="W",
        help=f"Gaussian footprint width (standard deviation) of the load; 0 = point load "
        f"[lambda; default {D.w0:g}]",
    )
    ld.add_argument(
        "--angle",
        type=float,
        metavar="DEG",
        help="tilt of a tilted load from the vertical, towards +x; |angle| <= theta_1, the "
        "needle chains' angle (30 deg 6-fold, 45/N deg 4N-fold) [degrees; default 0]",
    )
    ld.add_argument(
        "--level",
        type=int,
        metavar="M",
        help="strength level m of a needle or tilted load [integer; default: the level "
        "carrying most stress]",
    )


def _add_family_options(p: argparse.ArgumentParser, *, required: bool) -> None:
    D = DEFAULTS
    g = p.add_argument_group("family" + ("" if required else " (omit for every default family)"))
    g.add_argument(
        "--a",
        type=_positive("a"),
        metavar="A",
        help="6-fold model with P_down = a (a = 1 isotropic; a < 1 transmits no force) "
        "[dimensionless; no default]",
    )
    g.add_argument(
        "--N",
        type=_int_range("N", 2),
        metavar="N",
        help="4N-fold model (N = 2: 8-fold, N = 3: 12-fold) [integer >= 2; no default]",
    )
    g.add_argument(
        "--j",
        type=_int_range("j", 0),
        metavar="J",
        help="anisotropic family j of the 4N-fold model, 1 <= j <= 4N-1 (j < 2N symmetric, "
        "j >= 2N antisymmetric, as in Socolar 2003); 0 = the isotropic point [default 0]",
    )
    g.add_argument(
        "--p",
        type=_p,
        metavar="P",
        help=f"4N-fold parameter p > 1 (P = p^(-2^m) ...) [dimensionless; default {D.p:g}]",
    )
    sym = g.add_mutually_exclusive_group()
    sym.add_argument(
        "--symmetric",
        dest="symmetric",
        action="store_const",
        const=True,
        help="for j < 2N: the mirror-symmetric vector sqrt2 cos(j theta_n) [the default]",
    )
    sym.add_argument(
        "--antisymmetric",
        dest="symmetric",
        action="store_const",
        const=False,
        help="for j < 2N: its antisymmetric partner sqrt2 sin(j theta_n) (the paper's 4N - j)",
    )


def _add_output(p: argparse.ArgumentParser, *, out: bool = True) -> None:
    g = p.add_argument_group("output")
    if out:
        g.add_argument(
            "--out",
            metavar="DIR",
            help="report folder (created; files in it are overwritten) "
            "[default ./dfcn-report-YYYYmmdd-HHMMSS]",
        )
    g.add_argument("--no-progress", action="store_true", help="do not show progress bars")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser (subcommands report, family, modes, kernel)."""
    D = DEFAULTS
    top = _Parser(
        prog="dfcn-response",
        formatter_class=_Formatter,
        description=(
            "Stress response of directed force chain network (DFCN) slabs.\n\n"
            "With no subcommand, runs 'report': the 6-fold benchmark (a = 1, 1.5, 2, 3), every "
            "8-fold family\n(isotropic, symmetric j = 1, 2, 3, antisymmetric j = 4..7) and the "
            f"12-fold j = 1 family at p = {D.p:g},\ndepth {D.depth:g} lambda, tol {D.tol:g}; "
            "writes figures, summary.json and summary.csv into a folder\nand prints a summary "
            "table. Lengths are in units of the mean splitting length lambda."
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
            "exit status: 0 when the run finished (failed families are recorded in the "
            "summary),\n2 for invalid options."
        ),
    )
    top.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    sub = top.add_subparsers(dest="command", metavar="{report,family,modes,kernel,sweep}")

    rep = sub.add_parser(
        "report",
        formatter_class=_Formatter,
        help="the default report (all families)",
        description="Run every default family and write the report folder.",
    )
    g = rep.add_argument_group("families")
    g.add_argument(
        "--p",
        type=_p,
        metavar="P",
        help=f"p of every 4N-fold family [dimensionless; default {D.p:g}]",
    )
    g.add_argument(
        "--only",
        metavar="KEY,..",
        help="run only these families (keys as in the summary: 6f-a1, 6f-a1.5, 6f-a2, 6f-a3, "
        "8f-iso, 8f-j1 .. 8f-j7, 12f-j1) [default: all]",
    )
    _add_run_options(rep)
    _add_output(rep)

    fam = sub.add_parser(
        "family",
        formatter_class=_Formatter,
        help="one family with chosen parameters",
        description="Run one family (figures, summary.json, summary.csv; optionally the kernel "
        "as .npz). Give --a for the 6-fold model or --N [--j] for a 4N-fold one.",
    )
    _add_family_options(fam, required=True)
    _add_run_options(fam)
    _add_output(fam)
    fam.add_argument("--npz", metavar="FILE", help="also write the kernel to this .npz file")

    mod = sub.add_parser(
        "modes",
        formatter_class=_Formatter,
        help="print only the slow-mode table",
        description="Print every slow mode (c, D or b, kind, controlling side, convergence) of "
        "one family or of every default family; no kernel is computed.",
    )
    _add_family_options(mod, required=False)
    _add_run_options(mod, kernel=False)
    _add_output(mod, out=False)

    ker = sub.add_parser(
        "kernel",
        formatter_class=_Formatter,
        help="write one kernel to .npz",
        description="Compute one family's kernel and write x, z, k, sigma_zz, sigma_xz, "
        "sigma_xx (shape (nz, nx)), transmitted and metadata (JSON) to .npz.",
    )
    _add_family_options(ker, required=True)
    _add_run_options(ker)
    _add_output(ker, out=False)
    ker.add_argument(
        "--npz", metavar="FILE", default="kernel.npz", help="output file [default kernel.npz]"
    )
    sweep_cli.add_parser(sub, _Formatter)
    return top


def _version() -> str:
    try:
        return version("dfcn")
    except Exception:  # noqa: BLE001
        return "unknown"


# --------------------------------------------------------------- resolution


def _settings(args, parser) -> Settings:
    s = QUICK if getattr(args, "quick", False) else DEFAULTS
    changes = {}
    if getattr(args, "tol", None) is not None:
        changes["tol"] = args.tol
    if getattr(args, "p", None) is not None:
        changes["p"] = args.p
    depth = getattr(args, "depth", None)
    if depth is not None:
        changes["depth"] = depth
    d = depth if depth is not None else s.depth
    depths = getattr(args, "depths", None)
    if depths is not None:
        bad = [z for z in depths if z > d]
        if bad:
            parser.error(f"--depths must be <= depth = {d:g}, got {bad[0]:g}")
        changes["depths"] = depths
    elif depth is not None:
        changes["depths"] = tuple(sorted({z for z in s.depths if z <= d} | {d}))
    for name, attr in (
        ("nz", "n_z"),
        ("max_doublings", "max_doublings"),
        ("grids", "grids"),
        ("workers", "workers"),
        ("load", "load"),
        ("w0", "w0"),
        ("level", "level"),
    ):
        v = getattr(args, name, None)
        if v is not None:
            changes[attr] = v
    if getattr(args, "angle", None) is not None:
        if not math.isfinite(args.angle):
            parser.error(f"--angle must be finite, got {args.angle}")
        changes["angle"] = math.radians(args.angle)
    return replace(s, **changes)


def _one_family(args, parser, settings: Settings) -> FamilySpec | None:
    if args.a is not None and (args.N is not None or args.j is not None):
        parser.error("--a selects the 6-fold model; do not combine it with --N or --j")
    if args.a is None and args.N is None:
        return None
    if args.a is not None:
        if args.symmetric is not None:
            parser.error("--symmetric/--antisymmetric apply to 4N-fold families only")
        spec = FamilySpec(6, a=args.a)
    else:
        j = args.j or 0
        if j > 4 * args.N - 1:
            parser.error(f"--j must be <= 4N - 1 = {4 * args.N - 1} for N = {args.N}, got {j}")
        if j == 0 and args.symmetric is not None:
            parser.error("--symmetric/--antisymmetric need an anisotropic family (--j >= 1)")
        spec = FamilySpec(4 * args.N, j=j or None, p=settings.p, symmetric=args.symmetric)
        spec = replace(spec, key=f"{spec.key}-p{settings.p:g}")
    try:
        spec.build(settings.tol)
    except (ValueError, TypeError) as exc:
        parser.error(str(exc))
    if getattr(args, "level", None) is not None or settings.load == "tilted":
        _check_load(spec, settings, parser)
    return spec


def _check_load(spec: FamilySpec, settings: Settings, parser) -> None:
    """Reject an impossible load level or tilt before computing anything."""
    fp = spec.build(settings.tol)
    if not fp.admissible:
        return
    try:
        make_load(
            transport(fp), settings.load, w0=settings.w0, level=settings.level, angle=settings.angle
        )
    except ValueError as exc:
        hint = " (--angle is given in degrees)" if settings.load == "tilted" else ""
        parser.error(f"{exc}{hint}")


def _out_dir(args, parser, stem: str) -> Path:
    out = (
        Path(args.out)
        if getattr(args, "out", None)
        else Path(f"{stem}-{time.strftime('%Y%m%d-%H%M%S')}")
    )
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / ".write-test"
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        parser.error(f"cannot write to --out {str(out)!r}: {exc.strerror or exc}")
    return out


# ------------------------------------------------------------------ running


def _run(
    specs: Sequence[FamilySpec],
    settings: Settings,
    *,
    out: Path | None,
    progress: bool,
    figures: bool = True,
    compute_kernel: bool = True,
) -> list[FamilyResult]:
    results = []
    bar = tqdm(specs, desc="families", unit="family", disable=not progress, file=sys.stderr)
    for spec in bar:
        bar.set_postfix_str(spec.key)
        results.append(
            run_family(
                spec,
                settings,
                out_dir=out,
                figures=figures,
                compute_kernel=compute_kernel,
                progress=progress,
            )
        )
    bar.close()
    return results


def _command_line(argv: Sequence[str]) -> str:
    return " ".join(["dfcn-response", *argv])


def _cmd_report(args, parser, argv) -> int:
    settings = _settings(args, parser)
    specs = default_families(settings.p)
    if args.only:
        keys = [k for k in args.only.replace(" ", "").split(",") if k]
        known = {s.key for s in specs}
        unknown = [k for k in keys if k not in known]
        if unknown:
            known_list = ", ".join(sorted(known))
            parser.error(f"--only: unknown family {unknown[0]!r} (known: {known_list})")
        specs = [s for s in specs if s.key in keys]
    if settings.level is not None or settings.load == "tilted":
        for spec in specs:
            _check_load(spec, settings, parser)
    out = _out_dir(args, parser, "dfcn-report")
    t0 = time.perf_counter()
    results = _run(specs, settings, out=out, progress=not args.no_progress)
    elapsed = time.perf_counter() - t0
    rows = [r.row for r in results]
    paths = write_summary(out, rows, settings, elapsed, _command_line(argv))
    _print_footer(rows, settings, elapsed, out, paths)
    return 0


def _print_footer(
    rows: Sequence[FamilyRow], settings: Settings, elapsed: float, out: Path, paths: dict
) -> None:
    print(summary_table(rows))
    print(
        f"settings: p = {settings.p:g}, depth = {settings.depth:g} lambda, tol = {settings.tol:g} "
        f"on sigma_zz, load = {settings.load} (w0 = {settings.w0:g} lambda), dx = "
        f"{settings.dx():.3g} lambda" + (" [--quick]" if settings.quick else "")
    )
    n_ok = sum(r.status == "ok" for r in rows)
    print(f"{_families(len(rows))} ({n_ok} ok) in {elapsed:.1f} s")
    print(f"summary: {paths['json']}  {paths['csv']}")
    print(f"report written to {out.resolve()}")


def _families(n: int) -> str:
    return f"{n} famil{'y' if n == 1 else 'ies'}"


def _cmd_family(args, parser, argv) -> int:
    settings = _settings(args, parser)
    spec = _one_family(args, parser, settings)
    if spec is None:
        parser.error("choose a family: --a A (6-fold) or --N N [--j J] (4N-fold)")
    out = _out_dir(args, parser, f"dfcn-{spec.key}")
    if args.npz:
        _check_writable(args.npz, parser)
    t0 = time.perf_counter()
    (res,) = _run([spec], settings, out=out, progress=not args.no_progress)
    elapsed = time.perf_counter() - t0
    paths = write_summary(out, [res.row], settings, elapsed, _command_line(argv))
    if args.npz:
        if res.kernel is not None:
            print(f"kernel written to {save_kernel_npz(res.kernel, args.npz)}")
        else:
            print(f"no kernel to write: {res.row.reason}")
    _print_footer([res.row], settings, elapsed, out, paths)
    return 0


def _check_writable(path: str, parser) -> None:
    parent = Path(path).expanduser().resolve().parent
    if not parent.is_dir() or not os.access(parent, os.W_OK):
        parser.error(f"cannot write --npz {path!r}: folder {str(parent)!r} is not writable")


def _cmd_modes(args, parser, argv) -> int:
    settings = _settings(args, parser)
    spec = _one_family(args, parser, settings)
    specs = [spec] if spec is not None else default_families(settings.p)
    t0 = time.perf_counter()
    results = _run(
        specs,
        settings,
        out=None,
        progress=not args.no_progress,
        figures=False,
        compute_kernel=False,
    )
    print(modes_table([r.row for r in results]))
    print(
        f"slow modes: lambda(k) = -i c k - D k^2 (hyperbolic) or -i c k - b|k| (elliptic); "
        f"converged = same c (abs) and D/b (rel) to {settings.slow_rtol:g} on windows extended "
        f"by {settings.extend} weak levels; p = {settings.p:g}, tol = {settings.tol:g}"
    )
    print(f"{_families(len(results))} in {time.perf_counter() - t0:.1f} s")
    return 0


def _cmd_kernel(args, parser, argv) -> int:
    settings = _settings(args, parser)
    spec = _one_family(args, parser, settings)
    if spec is None:
        parser.error("choose a family: --a A (6-fold) or --N N [--j J] (4N-fold)")
    _check_writable(args.npz, parser)
    t0 = time.perf_counter()
    (res,) = _run([spec], settings, out=None, progress=not args.no_progress, figures=False)
    elapsed = time.perf_counter() - t0
    print(summary_table([res.row]))
    if res.kernel is None:
        print(f"no kernel to write: {res.row.reason}")
    else:
        K = res.kernel
        path = save_kernel_npz(K, args.npz)
        print(
            f"kernel written to {path}: sigma_zz shape {K.sigma_zz.shape} (nz, nx), "
            f"depth {K.depth:g}, period {K.period:g}, transmitted {K.transmitted:.6g}"
        )
    print(f"took {elapsed:.1f} s")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``dfcn-response``; returns the exit status."""
    matplotlib.use("Agg")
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
    }[args.command]
    try:
        return handler(args, sub, argv)
    except BrokenPipeError:  # output piped into e.g. head: stop quietly
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0
    except KeyboardInterrupt:
        print("dfcn-response: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
