"""``dfcn-response select``: which fixed point do plate conditions select? (the nonlinear slab)

Presets: :data:`fixedpoints.nonlinear.plates.PRESETS`.

Custom conditions: ``--top "0,5=1 1,5=1"`` (pairs ``n,m=value``; 6-fold
``n=value``) in the paper's indexing (:mod:`fixedpoints.nonlinear.plates`).
The subcommand's ``--help`` says the same in plain text (:data:`DESCRIPTION`)
and lists its exit statuses (:data:`EXIT_STATUS`).

Every option is checked before anything is computed: the numbers by their
converters (:mod:`response.cli.options`), the plate conditions entry by entry
(:func:`parse_plate`) and then as :func:`fixedpoints.nonlinear.nonlinear_slab`
takes them (:func:`fixedpoints.nonlinear.plates.plate_densities`: ingoing
directions only, finite densities ``>= 0``, levels within ``--levels``, at
least one positive density), and ``--levels`` as a window of at least four
levels (4N-fold only). A bad one is one line on stderr and exit status 2.

The ``--out`` folder follows the report's rules (:mod:`response.util.folders`):
it is locked for the run, and it must be new or empty, or hold an earlier
select output (its ``select.json``, :func:`select_entries`), which is
replaced only with ``--overwrite`` and then by removing exactly the files that
``select.json`` lists. ``select.json`` is written first (status ``running``,
the files the run writes) and again at the end (``complete``, one row per
depth); its values are made plain JSON (:func:`response.util.values.clean`:
NaN and infinities as null), and it and the figures are replaced atomically
(:func:`response.util.atomic.write_atomically`): a file that cannot be written
(a full disk) is one line on stderr, exit status 1, and no partial file.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import warnings
from contextlib import ExitStack
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

import fixedpoints as fx
from fixedpoints.nonlinear import (
    PRESETS,
    NonlinearSlab,
    SelectionWarning,
    injected_stress,
    nonlinear_slab,
    preset,
)
from fixedpoints.nonlinear.plates import plate_densities
from fixedpoints.star import Star
from response.kernels.selected import KINDS, selected_response
from response.util.atomic import temporary_files, write_atomically
from response.util.folders import FolderError, Output, claim_folder
from response.util.values import clean

from .options import RANGES, Entry, add_options, numeric, option, switch

if TYPE_CHECKING:
    from tqdm import tqdm

__all__ = [
    "DESCRIPTION",
    "EXIT_STATUS",
    "FIGURES",
    "SCHEMA",
    "add_parser",
    "parse_plate",
    "run",
    "select_entries",
]

#: ``schema`` of select.json (earlier versions wrote none).
SCHEMA = "dfcn-response-select/1"

#: The figures a run writes into ``--out`` (what select.json lists, with itself).
FIGURES = ("densities_vs_z.png", "distance_vs_z.png", "selected_vs_depth.png")

_RECORD = "select.json"

#: The description ``dfcn-response select --help`` prints.
DESCRIPTION = """\
Solve the x-independent nonlinear slab (Newton with continuation, and pseudo-transient
relaxation from rest) under the given plate conditions at each --depth, and find the
homogeneous fixed point its bulk selects.

Plate conditions: --preset BC1, BC2 or BC2-equal (the 8-fold top conditions of Socolar
2003; with the default --bottom mirror, the paper's slabs), --a A (6-fold: density A on
the top chains n = 0, 1), or a custom --top "0,5=1 1,5=1": pairs n,m=value (6-fold
n=value), n the paper's direction index (n = 0, 1: the two downward directions next to
the vertical), m the strength level.

Prints one line per depth and writes densities_vs_z.png, distance_vs_z.png,
selected_vs_depth.png and select.json into --out: a new or empty folder, or an earlier
select output's with --overwrite (only the files its select.json lists are replaced); one
run at a time per folder. A progress bar on stderr follows the slabs, and within a slab
the depth the continuation has reached, its Newton iterations and residual, and the
relaxation (--no-progress: none).

--kernel-depth D adds the needle response of the deepest slab, printed and recorded in
select.json ("kernel": which kind, its transmitted fraction and errors): by default the
real-slab kernel, linearised about that slab's own z-dependent state down to D (at most
its depth: the bottom is the slab's); --kernel homogeneous gives instead the kernel of the
fixed point its bulk is nearest to, on the slab's window, in a slab of depth D."""

#: Exit statuses of ``dfcn-response select``.
EXIT_STATUS: dict[int, str] = {
    0: "every depth was solved (an answer that is not unique or not converged is a warning)",
    1: "an error stopped the run (traceback on stderr), or a file could not be written (one line)",
    2: "invalid options, or an --out unusable or in use (nothing computed, nothing written)",
    130: "interrupted by SIGINT (Ctrl-C): select.json says running and holds no results",
    143: "terminated by SIGTERM; the same",
}


def parse_plate(text: str, sixfold: bool) -> dict:
    """``"0,5=1 1,5=1"`` -> ``{(0, 5): 1.0, (1, 5): 1.0}`` (6-fold: ``"0=2 1=2"``).

    Entries are separated by spaces or ``;``; each is ``n,m=value`` (6-fold
    ``n=value``) with integers ``n``, ``m`` and a number ``value``. Whether
    the directions are ingoing, the densities finite and ``>= 0`` and the
    levels in the window is :func:`fixedpoints.nonlinear.plates.plate_densities`'s
    to check.

    Raises
    ------
    ValueError
        For an entry of another form, indices that are not integers, a value
        that is not a number, or an index given twice; the message quotes the
        entry.
    """
    form = "n=value" if sixfold else "n,m=value"
    out: dict = {}
    for item in text.replace(";", " ").split():
        key, eq, value = item.partition("=")
        parts = key.split(",")
        if not eq:
            raise ValueError(f"plate entries are n,m=value (6-fold n=value), got {item!r}")
        if len(parts) != (1 if sixfold else 2):
            raise ValueError(f"plate entry {item!r}: give {form}")
        try:
            index = tuple(int(v) for v in parts)
        except ValueError as exc:
            which = "n must be an integer" if sixfold else "n and m must be integers"
            raise ValueError(f"plate entry {item!r}: {which} ({exc})") from None
        try:
            density = float(value)
        except ValueError:
            raise ValueError(
                f"plate entry {item!r}: the value must be a number, got {value!r}"
            ) from None
        where = index[0] if sixfold else index
        if where in out:
            raise ValueError(f"plate entry {item!r}: {key} is given twice")
        out[where] = density
    return out


#: The options of ``select``. A numeric option's converter checks its range in
#: :data:`response.cli.options.RANGES` (``key``: the select's own bounds); the API
#: checks the same values again, these give one-line usage errors, exit status 2,
#: before anything is computed.
_OPTIONS: tuple[Entry, ...] = (
    option("--preset", choices=sorted(PRESETS), help="8-fold top condition of Socolar 2003"),
    numeric(
        "--a",
        key="select-a",
        help=f"6-fold model: top density of chains n = 0, 1 [{RANGES['select-a']}; no default]",
    ),
    numeric(
        "--N",
        integer=True,
        default=2,
        help=f"4N-fold model [integer {RANGES['N']}; default 2]",
    ),
    option(
        "--top",
        help='custom top condition on the downward chains, e.g. "0,5=1 1,5=1" (6-fold "0=2 '
        '1=2"): densities >= 0, levels within --levels [no default]',
    ),
    option(
        "--bottom",
        default="mirror",
        help='"mirror" (the top reflected through the horizontal), "absorbing" (no ingoing '
        'chains), "reflecting" (a specular plate) or a condition like --top, on the upward '
        "chains [default mirror]",
    ),
    numeric(
        "--depth",
        unit="lambda",
        many=True,
        default=(50.0,),
        help=f"slab depths, comma-separated [lambda, each {RANGES['depth']}; default 50]",
    ),
    numeric(
        "--levels",
        name="level",
        integer=True,
        many=True,
        help="window of strength levels m_lo,m_hi, m_hi >= m_lo + 3 (four levels at least), each "
        f"{RANGES['level']} (4N-fold) [default: chosen and checked at both ends: the weak end "
        "from --window-tol, the strong end from the plate levels and grown while fusion fills "
        "it; a fixed --levels is checked, not moved]",
    ),
    numeric(
        "--window-tol",
        default=1e-4,
        help="stress tolerance of the window: where the default's weak end stops, how much "
        "stress its strong end may carry, and the window checks' change "
        f"[{RANGES['window-tol']}; default 1e-4]",
    ),
    numeric(
        "--h-max",
        default=0.5,
        help=f"bulk mesh spacing [lambda, {RANGES['h-max']}; default 0.5]",
    ),
    switch("--no-check", "skip the mesh and window re-solves"),
    switch("--no-relax", "Newton only: skip the pseudo-transient relaxation and the comparison"),
    numeric(
        "--kernel-depth",
        key="depth",
        unit="lambda",
        help="also compute the needle response kernel of the deepest slab down to this depth "
        "and print it: about the slab's own z-dependent state (--kernel real; the depth at "
        "most the deepest --depth, whose bottom it keeps), or of the fixed point its bulk is "
        f"nearest to in a slab of this depth (--kernel homogeneous) [lambda, {RANGES['depth']}; "
        "default: none]",
    ),
    option(
        "--kernel",
        choices=KINDS,
        default="real",
        help="which response --kernel-depth computes: 'real' (the real-slab kernel, "
        "linearised about the slab's state P(z)) or 'homogeneous' (the kernel of the nearest "
        "fixed point, on the slab's window; only for a unique answer) [default real]",
    ),
    option(
        "--out",
        default="select",
        metavar="DIR",
        help="folder for the figures and select.json: new or empty, or an earlier select "
        "output's with --overwrite [default ./select]",
    ),
    switch(
        "--overwrite",
        "replace the earlier select output in --out (the files its select.json lists are "
        "removed first); without it such a folder is refused, and a non-empty folder that "
        "holds no select output always is",
    ),
    switch("--no-progress", "do not show the progress bar"),
)


def add_parser(sub, formatter_class) -> argparse.ArgumentParser:
    """Register ``select`` on the subparsers ``sub`` of ``dfcn-response``."""
    p = sub.add_parser(
        "select",
        formatter_class=formatter_class,
        help="which fixed point do plate conditions select (nonlinear slab)",
        description=DESCRIPTION,
        epilog="exit status:\n"
        + "\n".join(f"  {code:<3}  {text}" for code, text in EXIT_STATUS.items()),
    )
    add_options(p, {None: _OPTIONS})
    return p


#: The --bottom conditions given by name (anything else is a plate condition like --top).
_BOTTOMS = {"mirror": "mirror", "reflecting": "reflecting", "absorbing": None}


def _problem(args, parser) -> tuple[Star, dict, dict | str | None, tuple[int, int] | None]:
    """The model, plates and window the options ask for, checked as the slab will check them."""
    if sum(x is not None for x in (args.preset, args.a, args.top)) != 1:
        parser.error("give exactly one of --preset, --a (6-fold) or --top")
    if args.a is not None:
        star = fx.sixfold_star()
        top = {0: args.a, 1: args.a}
    else:
        star = fx.sixfold_star() if args.top and "," not in args.top else fx.fourfold_star(args.N)
        top = preset(args.preset, args.N) if args.preset else _plate(args, "top", star, parser)
    levels = _levels(args, star, parser)
    # A preset or --a can only fail against --levels.
    _check_plate(star, top, levels, "top", "--top" if args.top else "--levels", parser)
    if args.bottom in _BOTTOMS:
        return star, top, _BOTTOMS[args.bottom], levels
    if "=" not in args.bottom:
        parser.error(
            f"argument --bottom: must be {', '.join(_BOTTOMS)} or plate entries "
            f"{'n=value' if star.n_dirs == 6 else 'n,m=value'}, got {args.bottom!r}"
        )
    bottom = _plate(args, "bottom", star, parser)
    _check_plate(star, bottom, levels, "bottom", "--bottom", parser)
    return star, top, bottom, levels


def _plate(args, name: str, star: Star, parser) -> dict:
    """``--top`` or ``--bottom`` parsed (:func:`parse_plate`); a bad one is a usage error."""
    text = getattr(args, name)
    try:
        return parse_plate(text, star.n_dirs == 6)
    except ValueError as exc:
        parser.error(f"argument --{name}: {exc}")


def _levels(args, star: Star, parser) -> tuple[int, int] | None:
    """``--levels``: a window ``m_lo .. m_hi`` of at least four levels, 4N-fold only."""
    levels = args.levels
    if levels is None:
        return None
    given = ",".join(map(str, levels))
    if not (len(levels) == 2 and levels[0] + 3 <= levels[1]):
        parser.error(
            "argument --levels: must be two integers m_lo < m_hi spanning at least four "
            f"levels (m_hi >= m_lo + 3), got {given}"
        )
    if not star.level_shift:
        parser.error(f"argument --levels: the 6-fold model has the single level m = 0, got {given}")
    return int(levels[0]), int(levels[1])


def _check_plate(star: Star, plate: dict, levels, side: str, option: str, parser) -> None:
    """The plate as :func:`fixedpoints.nonlinear.nonlinear_slab` checks it, before it runs.

    :func:`fixedpoints.nonlinear.plates.plate_densities` on the window
    ``--levels`` (without it, on the plate's own levels: the default window
    holds the top's, and a bottom level outside it is the slab's to refuse);
    the top must hold a positive density.
    """
    if levels is not None:
        m = np.arange(levels[0], levels[1] + 1)
    elif star.level_shift:
        given = [k[1] for k in plate if isinstance(k, tuple)]
        m = np.arange(min(given), max(given) + 1) if given else np.arange(1)
    else:
        m = np.arange(1)
    try:
        P = plate_densities(star, plate, m, side)
    except (TypeError, ValueError) as exc:
        parser.error(f"argument {option}: {exc}")
    if side == "top" and not P.any():
        parser.error(
            f"argument {option}: must prescribe at least one positive ingoing density, got {plate}"
        )


def select_entries(folder: Path) -> list[Path] | None:
    """What an earlier select run wrote into ``folder``, or None if it holds no select output.

    A select output is a ``select.json`` holding a JSON object with this
    :data:`SCHEMA` and a ``files`` list, or (earlier versions, no schema) a
    ``model`` and a ``results`` list, then standing for :data:`FIGURES`.
    Returns the files it lists (plain names in ``folder``), the temporary
    files of a killed write of select.json, then select.json; those that exist.
    """
    try:
        obj = json.loads((folder / _RECORD).read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(obj, dict):
        return None
    if obj.get("schema") == SCHEMA:
        names = obj.get("files")
        if not (isinstance(names, list) and all(isinstance(n, str) for n in names)):
            return None
    elif "schema" not in obj and "model" in obj and isinstance(obj.get("results"), list):
        names = list(FIGURES)
    else:
        return None
    plain = [n for n in names if n not in ("", ".", "..", _RECORD) and Path(n).name == n]
    paths = [folder / n for n in plain]
    paths += [*temporary_files(folder / _RECORD), folder / _RECORD]
    return [p for p in paths if p.exists() or p.is_symlink()]


#: A select output, as :mod:`response.util.folders` handles its folder.
_OUTPUT = Output(select_entries, what="select output", record=_RECORD)


def _row(r: NonlinearSlab) -> dict:
    b = r.bulk
    params = {k: b[k] for k in ("a", "theta0", "j", "p", "x0", "phase") if k in b}
    return {
        "depth": r.depth,
        "status": r.status,
        "family": b["family"],
        **params,
        "distance": b["distance"],
        "z_nearest": b["z"],
        "sigma_zz": float(r.sigma_zz[0]),
        "sigma_xz": float(r.sigma_xz[0]),
        "drift_zz": r.drift["zz"],
        "layers": list(r.layers),
        "messages": list(r.messages),
        **{
            k: v
            for k, v in r.convergence.items()
            if isinstance(v, int | float) or k.endswith("bulk")
        },
    }


class _Status:
    """Shows the status lines of one slab's solve in the progress bar, at most ten a second."""

    def __init__(self, bar: tqdm, depth: float) -> None:
        self.bar, self.depth, self.shown = bar, depth, float("-inf")

    def __call__(self, text: str) -> None:
        now = time.monotonic()
        if now - self.shown >= 0.1:
            self.bar.set_postfix_str(f"d={self.depth:g}: {text}")
            self.shown = now


def _line(r: NonlinearSlab, row: dict) -> str:
    """What one slab selected, in a line."""
    key = ("a", "theta0") if r.star.n_dirs == 6 else ("j", "p", "x0")
    params = ", ".join(f"{k}={row[k]:.6g}" for k in key if k in row)
    return (
        f"d={r.depth:g}: {r.status}; bulk {row['family']} {params}, distance "
        f"{row['distance']:.3g} at z={row['z_nearest']:.4g}; sigma_zz={row['sigma_zz']:.8g} "
        f"(drift {row['drift_zz']:.1e}); Newton-relaxation difference "
        f"{row['methods_difference']:.1e}; {row['seconds']:.1f} s"
    )


def _figures(out: Path, results: list[NonlinearSlab]) -> None:
    """Write :data:`FIGURES` (the deepest slab's profiles, the selection against depth)."""
    from matplotlib.figure import Figure  # not at import: --help runs without matplotlib

    deepest = results[-1]
    figs = []
    for what in ("densities", "distance"):
        fig = Figure(figsize=(7, 4.5))
        deepest.plot(ax=fig.add_subplot(), what=what)
        figs.append(fig)
    fig = Figure(figsize=(7, 4.5))
    ax = fig.add_subplot()
    key = "a" if deepest.star.n_dirs == 6 else "p"
    depths = [r.depth for r in results]
    ax.plot(depths, [r.bulk.get(key, np.nan) for r in results], "o-", label=key)
    ax.set_xlabel("slab depth d / lambda")
    ax.set_ylabel(f"selected {key} (nearest fixed point in the bulk)")
    ax.set_title(deepest.label.split(" d=")[0], fontsize="small")
    figs.append(fig)
    for name, fig in zip(FIGURES, figs, strict=True):
        write_atomically(
            out / name,
            lambda fh, fig=fig: fig.savefig(fh, format="png", dpi=110, bbox_inches="tight"),
            binary=True,
        )


def _save(out: Path, record: dict) -> None:
    """Write select.json (atomically; NaN and infinities as null)."""
    text = json.dumps(clean(record), indent=1, allow_nan=False) + "\n"
    write_atomically(out / _RECORD, lambda fh: fh.write(text))


def _cannot_write(exc: OSError) -> int:
    """One line on stderr for an output file that could not be written; exit status 1."""
    where = f" {exc.filename!r}" if exc.filename else ""
    print(f"dfcn-response select: cannot write{where}: {exc.strerror or exc}", file=sys.stderr)
    return 1


def run(args, parser, argv) -> int:
    """Handler of ``dfcn-response select``."""
    star, top, bottom, levels = _problem(args, parser)
    deepest = max(args.depth)
    if args.kernel == "real" and args.kernel_depth is not None and args.kernel_depth > deepest:
        parser.error(
            f"argument --kernel-depth: the real-slab kernel lies inside the deepest slab, so "
            f"its depth is at most {deepest:g} lambda (that slab's, whose bottom it keeps), "
            f"got {args.kernel_depth:g}; --kernel homogeneous takes any depth"
        )
    with ExitStack() as stack:
        try:
            out = stack.enter_context(
                claim_folder(Path(args.out), _OUTPUT, overwrite=args.overwrite)
            )
        except FolderError as exc:
            parser.error(f"argument --out: {exc}")
        return _run(args, out, star, top, bottom, levels)


def _run(args, out: Path, star: Star, top: dict, bottom, levels) -> int:
    """Solve every depth into ``out`` (claimed); the exit status."""
    from tqdm.auto import tqdm

    stress = injected_stress(star, top)
    record = {
        "schema": SCHEMA,
        "status": "running",
        "files": list(FIGURES),
        "model": star.n_dirs,
        "top": {str(k): v for k, v in top.items()},
        "bottom": args.bottom,
        "injected_stress": stress,
        "results": [],
    }
    try:
        _save(out, record)
    except OSError as exc:
        return _cannot_write(exc)
    print(f"{star.n_dirs}-fold, top {top}, bottom {args.bottom}")
    print(f"vertical stress carried by the prescribed top chains: {stress:.6g}")
    results, rows = [], []
    progress = not args.no_progress
    bar = tqdm(list(args.depth), desc="slabs", unit="slab", disable=not progress, file=sys.stderr)
    with bar:
        for d in bar:
            t0 = time.perf_counter()
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always", SelectionWarning)
                r = nonlinear_slab(
                    star,
                    d,
                    top,
                    bottom,
                    levels=levels,
                    window_tol=args.window_tol,
                    h_max=args.h_max,
                    check=not args.no_check,
                    relax_check=not args.no_relax,
                    progress=_Status(bar, d) if progress else None,
                )
            row = _row(r) | {"seconds": time.perf_counter() - t0}
            results.append(r)
            rows.append(row)
            bar.write(_line(r, row), file=sys.stdout)
            for w in caught:
                bar.write(f"  warning: {w.message}", file=sys.stdout)
    try:
        _figures(out, results)
    except OSError as exc:
        return _cannot_write(exc)
    kernel = None
    if args.kernel_depth is not None:
        try:
            response = selected_response(results[-1], args.kernel_depth, kind=args.kernel)
            print(f"response of the selected state: {response.kernel}; {response.describe()}")
            kernel = response.to_dict()
        except ValueError as err:
            print(f"no {args.kernel} kernel: {err}")
            kernel = {"kind": args.kernel, "depth": args.kernel_depth, "error": str(err)}
    try:
        _save(out, record | {"status": "complete", "results": rows, "kernel": kernel})
    except OSError as exc:
        return _cannot_write(exc)
    print(f"wrote {', '.join(FIGURES)} and {_RECORD} to {out}/")
    return 0
