"""``dfcn-response select``: which fixed point do plate conditions select? (the nonlinear slab)

Presets: :data:`fixedpoints.nonlinear.plates.PRESETS`.

Custom conditions: ``--top "0,5=1 1,5=1"`` (pairs ``n,m=value``; 6-fold
``n=value``) in the paper's indexing (:mod:`fixedpoints.nonlinear.plates`).
The subcommand's ``--help`` says the same in plain text (:data:`DESCRIPTION`)
and lists its exit statuses (:data:`EXIT_STATUS`). ``select.json`` is written
as the report's summary is: its values made plain JSON
(:func:`response.util.values.clean`: NaN and infinities as null) and the file
replaced atomically (:func:`response.util.atomic.write_atomically`).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import warnings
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
from response.kernels.selected import selected_response
from response.util.atomic import write_atomically
from response.util.values import clean

from .options import RANGES, Range, number, numbers

if TYPE_CHECKING:
    from tqdm import tqdm

__all__ = [
    "DESCRIPTION",
    "EXIT_STATUS",
    "add_parser",
    "parse_plate",
    "run",
]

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
selected_vs_depth.png and select.json into --out. A progress bar on stderr follows the
slabs, and within a slab the depth the continuation has reached, its Newton iterations
and residual, and the relaxation (--no-progress: none)."""

#: Exit statuses of ``dfcn-response select``.
EXIT_STATUS: dict[int, str] = {
    0: "every depth was solved (an answer that is not unique or not converged is a warning)",
    1: "an error stopped the run (its traceback on stderr)",
    2: "invalid options (nothing computed, nothing written)",
    130: "interrupted by SIGINT (Ctrl-C) before select.json was written",
    143: "terminated by SIGTERM; the same",
}


def parse_plate(text: str, sixfold: bool) -> dict:
    """``"0,5=1 1,5=1"`` -> ``{(0, 5): 1.0, (1, 5): 1.0}`` (6-fold: ``"0=2 1=2"``)."""
    out: dict = {}
    for item in text.replace(";", " ").split():
        if "=" not in item:
            raise ValueError(f"plate entries are n,m=value (6-fold n=value), got {item!r}")
        key, value = item.split("=", 1)
        parts = [int(v) for v in key.split(",")]
        if sixfold != (len(parts) == 1) or len(parts) > 2:
            raise ValueError(f"plate entry {item!r}: give {'n' if sixfold else 'n,m'}=value")
        out[parts[0] if sixfold else tuple(parts)] = float(value)
    return out


#: The key in :data:`response.cli.options.RANGES` of each numeric option (the API
#: checks the same values again; these give one-line usage errors, exit status 2,
#: before anything is computed).
_RANGE_KEYS = {
    "a": "select-a",
    "N": "N",
    "depth": "depth",
    "levels": "level",
    "window-tol": "window-tol",
    "h-max": "h-max",
}


def _range(name: str) -> Range:
    return RANGES[_RANGE_KEYS[name]]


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
    p.add_argument(
        "--preset",
        choices=sorted(PRESETS),
        help="8-fold top condition of Socolar 2003",
    )
    p.add_argument(
        "--a",
        type=number("a", _range("a")),
        help=f"6-fold model: top density of chains n = 0, 1 [{_range('a')}; no default]",
    )
    p.add_argument(
        "--N",
        type=number("N", _range("N"), integer=True),
        default=2,
        help=f"4N-fold model [integer {_range('N')}; default 2]",
    )
    p.add_argument(
        "--top", help='custom top condition, e.g. "0,5=1 1,5=1" (6-fold "0=2 1=2") [no default]'
    )
    p.add_argument(
        "--bottom",
        default="mirror",
        help='"mirror" (the top reflected through the horizontal), "absorbing" (no ingoing '
        'chains), "reflecting" (a specular plate) or a condition like --top [default mirror]',
    )
    p.add_argument(
        "--depth",
        type=numbers("depth", _range("depth"), unit="lambda"),
        default=(50.0,),
        help=f"slab depths, comma-separated [lambda, each {_range('depth')}; default 50]",
    )
    p.add_argument(
        "--levels",
        type=numbers("level", _range("levels"), integer=True),
        help="window of strength levels m_lo,m_hi, m_lo < m_hi, each "
        f"{_range('levels')} (4N-fold) [default: from --window-tol]",
    )
    p.add_argument(
        "--window-tol",
        type=number("window-tol", _range("window-tol")),
        default=1e-4,
        help="stress tolerance of the default window's weak end "
        f"[{_range('window-tol')}; default 1e-4]",
    )
    p.add_argument(
        "--h-max",
        type=number("h-max", _range("h-max")),
        default=0.5,
        help=f"bulk mesh spacing [lambda, {_range('h-max')}; default 0.5]",
    )
    p.add_argument("--no-check", action="store_true", help="skip the mesh and window re-solves")
    p.add_argument(
        "--no-relax",
        action="store_true",
        help="Newton only: skip the pseudo-transient relaxation and the comparison",
    )
    p.add_argument(
        "--kernel-depth",
        type=number("kernel-depth", _range("depth"), unit="lambda"),
        help="also compute the needle kernel of the selected fixed point (deepest slab) "
        f"at this depth and print it [lambda, {_range('depth')}; default: none]",
    )
    p.add_argument(
        "--out",
        default="select",
        metavar="DIR",
        help="folder for the figures and select.json (created; files in it are replaced) "
        "[default ./select]",
    )
    p.add_argument("--no-progress", action="store_true", help="do not show the progress bar")
    return p


def _problem(args, parser):
    if sum(x is not None for x in (args.preset, args.a, args.top)) != 1:
        parser.error("give exactly one of --preset, --a (6-fold) or --top")
    if args.a is not None:
        star = fx.sixfold_star()
        top = {0: args.a, 1: args.a}
    else:
        star = fx.sixfold_star() if args.top and "," not in args.top else fx.fourfold_star(args.N)
        top = preset(args.preset, args.N) if args.preset else _plate(args, "top", star, parser)
    if args.bottom in ("mirror", "reflecting"):
        bottom = args.bottom
    elif args.bottom == "absorbing":
        bottom = None
    else:
        bottom = _plate(args, "bottom", star, parser)
    return star, top, bottom


def _plate(args, name: str, star, parser) -> dict:
    """``--top`` or ``--bottom`` parsed (:func:`parse_plate`); a bad one is a usage error."""
    text = getattr(args, name)
    try:
        return parse_plate(text, star.n_dirs == 6)
    except ValueError as exc:
        parser.error(f"argument --{name}: {exc}, got {text!r}")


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


def _figures(out: Path, results: list[NonlinearSlab]) -> list[str]:
    from matplotlib.figure import Figure

    deepest = results[-1]
    names = []
    for what in ("densities", "distance"):
        fig = Figure(figsize=(7, 4.5))
        deepest.plot(ax=fig.add_subplot(), what=what)
        path = out / f"{what}_vs_z.png"
        fig.savefig(path, dpi=110, bbox_inches="tight")
        names.append(path.name)
    fig = Figure(figsize=(7, 4.5))
    ax = fig.add_subplot()
    key = "a" if deepest.star.n_dirs == 6 else "p"
    depths = [r.depth for r in results]
    ax.plot(depths, [r.bulk.get(key, np.nan) for r in results], "o-", label=key)
    ax.set_xlabel("slab depth d / lambda")
    ax.set_ylabel(f"selected {key} (nearest fixed point in the bulk)")
    ax.set_title(deepest.label.split(" d=")[0], fontsize="small")
    path = out / "selected_vs_depth.png"
    fig.savefig(path, dpi=110, bbox_inches="tight")
    names.append(path.name)
    return names


def run(args, parser, argv) -> int:
    """Handler of ``dfcn-response select``."""
    from tqdm.auto import tqdm

    star, top, bottom = _problem(args, parser)
    depths, levels = list(args.depth), args.levels
    if levels is not None and not (len(levels) == 2 and levels[0] < levels[1]):
        parser.error(f"argument --levels: must be two integers m_lo < m_hi, got {args.levels}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    stress = injected_stress(star, top)
    print(f"{star.n_dirs}-fold, top {top}, bottom {args.bottom}")
    print(f"vertical stress carried by the prescribed top chains: {stress:.6g}")
    results, rows = [], []
    progress = not args.no_progress
    bar = tqdm(depths, desc="slabs", unit="slab", disable=not progress, file=sys.stderr)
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
    figures = _figures(out, results)
    if args.kernel_depth is not None:
        try:
            K = selected_response(results[-1], args.kernel_depth)
            print(f"response of the selected state: {K}")
        except ValueError as err:
            print(f"no kernel: {err}")
    summary = {"model": star.n_dirs, "top": {str(k): v for k, v in top.items()}}
    summary |= {"bottom": args.bottom, "injected_stress": stress, "results": rows}
    text = json.dumps(clean(summary), indent=1, allow_nan=False) + "\n"
    write_atomically(out / "select.json", lambda fh: fh.write(text))
    print(f"wrote {', '.join(figures)} and select.json to {out}/")
    return 0
