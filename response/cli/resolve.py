"""The parsed options of the report subcommands, resolved and checked before anything runs.

The ``report``, ``family``, ``modes`` and ``kernel`` subcommands of
:mod:`response.cli.commands` turn their options into :class:`Settings`
(:func:`run_settings`), the families to run (:func:`one_family`,
:func:`only_families`) and the output paths (:func:`report_folder`,
:func:`npz_path`). Each option's own range is checked by its converter
(:mod:`response.cli.options`); here the options are checked against each other
(``--depths`` within ``--depth``, ``--j`` within ``4N - 1``, ``--angle`` only
with a tilted load, ...), the family is built and its load tried, and the
output paths are tried for writing (the report folder is also locked for
the run). A problem is a one-line usage error (``parser.error``: exit
status 2) before anything is computed or written.
"""

from __future__ import annotations

import math
import tempfile
import time
from collections.abc import Iterator, Sequence
from contextlib import ExitStack, contextmanager
from dataclasses import replace
from pathlib import Path

from fixedpoints.cutoff import cutoff_level
from fixedpoints.linear import transport
from response.bvp.loads import make_load
from response.report.catalogue import FamilySpec
from response.report.folder import claim_report_folder
from response.report.settings import Settings, default_settings, quick_settings
from response.util.folders import FolderError
from response.util.values import error_line

__all__ = [
    "DEFAULTS",
    "QUICK",
    "check_cutoff",
    "check_cutoffs",
    "check_load",
    "npz_path",
    "one_family",
    "only_families",
    "report_folder",
    "run_settings",
]

#: The default and the ``--quick`` settings (the defaults the help texts quote).
DEFAULTS: Settings = default_settings()
QUICK: Settings = quick_settings()


def run_settings(args, parser) -> Settings:
    """The settings the options ask for, checked for consistency between options."""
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
            parser.error(
                f"argument --depths: each depth must be <= --depth = {d:g}, got {bad[0]:g}"
            )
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
        ("cutoff", "cutoff"),
    ):
        v = getattr(args, name, None)
        if v is not None:
            changes[attr] = v
    if getattr(args, "angle", None) is not None:
        changes["angle"] = math.radians(args.angle)
    settings = replace(s, **changes)
    if getattr(args, "angle", None) is not None and settings.load != "tilted":
        parser.error(
            f"argument --angle: applies to --load tilted only, got --angle {args.angle:g} "
            f"with --load {settings.load}"
        )
    if getattr(args, "level", None) is not None and settings.load == "proportional":
        parser.error(
            f"argument --level: applies to --load needle or tilted only, got --level "
            f"{args.level} with --load proportional"
        )
    if getattr(args, "max_doublings", None) is not None and settings.grids != "uniform":
        parser.error(
            f"argument --max-doublings: applies to --grids uniform only, got "
            f"--max-doublings {args.max_doublings} with --grids {settings.grids}"
        )
    return settings


def one_family(args, parser, settings: Settings) -> FamilySpec | None:
    """The family --a or --N/--j/--p ask for (None if neither is given), checked up front."""
    if args.a is not None:
        others = [f"--{n}" for n in ("N", "j", "p") if getattr(args, n) is not None]
        if args.symmetric is not None:
            others.append("--symmetric/--antisymmetric")
        if others:
            parser.error(
                f"argument --a: selects the 6-fold model; do not combine it with {others[0]} "
                "(4N-fold options)"
            )
        spec = FamilySpec(6, a=args.a)
    elif args.N is None:
        given = [f"--{n}" for n in ("j",) if getattr(args, n) is not None]
        if args.symmetric is not None:
            given.append("--symmetric/--antisymmetric")
        if given:
            parser.error(f"argument {given[0]}: needs --N (the 4N-fold model)")
        return None
    else:
        j = args.j or 0
        if j > 4 * args.N - 1:
            parser.error(
                f"argument --j: must be an integer in [0, 4N - 1] = [0, {4 * args.N - 1}] for "
                f"--N {args.N}, got {j}"
            )
        if j == 0 and args.symmetric is not None:
            parser.error(
                "argument --symmetric/--antisymmetric: needs an anisotropic family (--j >= 1)"
            )
        spec = FamilySpec(4 * args.N, j=j or None, p=settings.p, symmetric=args.symmetric)
        spec = replace(spec, key=f"{spec.key}-p{settings.p:g}")
    try:
        spec.build(settings.tol)
    except (ValueError, TypeError, ArithmeticError) as exc:
        parser.error(error_line(exc) if isinstance(exc, ArithmeticError) else str(exc))
    if getattr(args, "level", None) is not None or settings.load == "tilted":
        check_load(spec, settings, parser)
    if settings.cutoff is not None:
        check_cutoff(spec, settings, parser)
    return spec


def check_cutoff(spec: FamilySpec, settings: Settings, parser) -> None:
    """Reject a ``--cutoff`` the family cannot take before computing anything.

    The range is the family's (:func:`fixedpoints.cutoff.cutoff_level` on the
    window ``settings.tol`` picks, whose strong end the report keeps): at most
    its second strongest level ``xi^(m_hi - 1)``, and no cutoff on the 6-fold model.
    """
    if spec.model == 6:
        parser.error(
            f"argument --cutoff: {spec.key}: applies to the 4N-fold models only (the 6-fold "
            f"model has the single level m = 0, no weak levels to cut), got {settings.cutoff:g}"
        )
    fp = spec.build(settings.tol)
    if not fp.admissible:  # skipped with its issues as the reason; nothing to cut
        return
    try:
        cutoff_level(fp, settings.cutoff, int(fp.m[-1]))
    except ValueError as exc:
        parser.error(f"argument --cutoff: {spec.key}: {exc}")


def check_cutoffs(specs: Sequence[FamilySpec], settings: Settings, parser) -> None:
    """Check ``--cutoff`` on each 4N-fold family of a run of several (report, modes).

    The 6-fold families run without it; a run of 6-fold families only is refused.
    """
    if settings.cutoff is None:
        return
    if all(spec.model == 6 for spec in specs):
        parser.error(
            "argument --cutoff: applies to the 4N-fold families, and --only selects none "
            "(the 6-fold model has the single level m = 0)"
        )
    for spec in specs:
        if spec.model != 6:
            check_cutoff(spec, settings, parser)


def check_load(spec: FamilySpec, settings: Settings, parser) -> None:
    """Reject an impossible load level or tilt before computing anything."""
    fp = spec.build(settings.tol)
    if not fp.admissible:
        return
    T = transport(fp)
    try:
        make_load(T, settings.load, w0=settings.w0, level=settings.level, angle=settings.angle)
    except ValueError as exc:
        if settings.load == "tilted" and "angle" in str(exc):
            theta1 = math.degrees(fp.star.theta[0])
            parser.error(
                f"argument --angle: must satisfy |angle| <= theta_1 = {theta1:.6g} degrees "
                f"(the needle chains' direction of {spec.key}), got "
                f"{math.degrees(settings.angle):g}"
            )
        name = "--level" if "level" in str(exc) else "--load"
        parser.error(f"argument {name}: {spec.key}: {exc}")


def only_families(args, parser, specs: Sequence[FamilySpec]) -> list[FamilySpec]:
    """The families --only names (all of ``specs`` without it)."""
    if args.only is None:
        return list(specs)
    keys = [k for k in args.only.replace(" ", "").split(",") if k]
    known = {s.key for s in specs}
    if not keys:
        parser.error(f"argument --only: must name at least one family, got {args.only!r}")
    unknown = [k for k in keys if k not in known]
    if unknown:
        known_list = ", ".join(sorted(known))
        parser.error(f"argument --only: unknown family {unknown[0]!r} (known: {known_list})")
    return [s for s in specs if s.key in keys]


@contextmanager
def report_folder(args, parser, stem: str) -> Iterator[Path]:
    """The report folder, checked, cleared and locked for the block (:mod:`response.report.folder`).

    ``--out``, or ``<stem>-YYYYmmdd-HHMMSS``; a folder that cannot be used, or
    that another run holds, is a usage error.
    """
    out = (
        Path(args.out)
        if getattr(args, "out", None)
        else Path(f"{stem}-{time.strftime('%Y%m%d-%H%M%S')}")
    )
    with ExitStack() as stack:
        try:
            folder = stack.enter_context(claim_report_folder(out, overwrite=args.overwrite))
        except FolderError as exc:
            parser.error(f"argument --out: {exc}")
        yield folder


def npz_path(path: str, parser) -> Path:
    """The ``.npz`` file ``path`` names (numpy adds the suffix), checked to be writable now.

    The folder must exist; a file is created and removed in it, and an
    existing target must be a file that can be opened for writing, so that a
    bad path fails before the computation, not after it.
    """
    target = Path(path).expanduser()
    if target.is_dir():
        parser.error(f"argument --npz: cannot write {path!r}: it is a folder")
    if target.suffix != ".npz":
        target = target.with_name(target.name + ".npz")
    parent = target.parent
    try:
        if not parent.is_dir():
            raise NotADirectoryError(f"folder {str(parent)!r} does not exist")
        if target.is_dir():
            raise IsADirectoryError(f"{str(target)!r} is a folder")
        if target.exists():
            with target.open("ab"):
                pass
        else:
            with tempfile.TemporaryFile(dir=parent):
                pass
    except OSError as exc:
        parser.error(f"argument --npz: cannot write {path!r}: {exc.strerror or exc}")
    return target
