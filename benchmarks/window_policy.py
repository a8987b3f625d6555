"""Does ``slow_modes`` by default equal a deep window? The grid of 8- and 12-fold members.

Run from the repository root (about an hour for both stars on the shared 2-core
machine; the 8-fold grid alone, ``--N 2``, a quarter of that)::

    python benchmarks/window_policy.py                       # table + stored references
    python benchmarks/window_policy.py --N 2 --no-store      # the 8-fold grid, table only
    python benchmarks/window_policy.py --only 8f-j1-p30,12f-j1-p10
    python benchmarks/window_policy.py --defaults-only       # stored references, new defaults
    python benchmarks/window_policy.py --table docs/window_policy/grid_table.md  # from the store

The grid: every admissible member ``fx.anisotropic(N, j, p)`` (each ``j`` the
constructor accepts whose member has no ``issues``) and ``fx.isotropic(N, p)``
for ``N = 2, 3`` and ``p`` in 1.2, 1.5, 3, 10, 30, 100, and the members
``stress_ratio_member(N, j, K)`` at ``K`` in 0.2, 0.5, 0.8 where the
family reaches that ``K``.

The deep reference of a member is ``slow_modes(fp, window="given",
extend=[10, 11], strong=1)`` on the window of the constructor's default
``tol = 1e-13`` (weak end where the level stress falls below ``1e-13`` of its
maximum, strong end where densities and stresses do), so both of its ends are
checked, the weak one on both parities of ``m_lo``: a mode converged there
agrees with the windows 10 and 11 levels deeper and one level stronger to
``rtol = 1e-3``; a mode that is not (the 12-fold ``j = 1`` modes, whose ``D``
keeps growing with the weak end; the 12-fold ``|zeta_j| = 1`` families,
which depend on the parity of ``m_lo``) is stored as not converged, with its
drift. The default is ``slow_modes(fp)``. They agree
when :func:`response.modes.records.mode_differences` finds nothing: as many
modes from each side, the same kinds; where the reference converged, ``c``
within ``1e-3`` relative (of ``max(|c|, 0.01)``), ``D`` or ``b`` within
``1e-2`` relative, and the default converged too; where it did not, the
default not converged either.

Printed: one row per member (the default's window and time, the deep
window's time, agreement, what differs); written (unless ``--no-store``):
``tests/data/window_policy_reference.json``, the deep references (each mode a
:class:`response.modes.records.ModeRecord`) that ``tests/test_window_policy.py``
compares the default with, with each default's window, times, warnings and
agreement (``--table`` writes the table of the stored entries, computing
nothing). A member whose deep window cannot be analysed (``SeparationError``)
is stored with ``deep_error`` and no modes; the default agrees with it when
it claims no converged mode. Times are wall-clock seconds of one run and CPU
seconds (``time.process_time``, which counts this process only and so holds
better on a loaded machine).
"""

from __future__ import annotations

import argparse
import json
import os
import time
import warnings
from pathlib import Path

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import fixedpoints as fx  # noqa: E402
from fixedpoints.matching import stress_ratio_member  # noqa: E402
from response import slow_modes  # noqa: E402
from response.modes import ModeRecord, SlowModeWarning, mode_differences  # noqa: E402
from response.modes.branches import SeparationError  # noqa: E402

P_GRID = (1.2, 1.5, 3.0, 10.0, 30.0, 100.0)
K_GRID = (0.2, 0.5, 0.8)
STORE = Path(__file__).resolve().parents[1] / "tests" / "data" / "window_policy_reference.json"


def build(recipe: dict) -> fx.FixedPoint:
    """The member a recipe ``{"N", "j", "p"}`` or ``{"N", "j", "K"}`` names (``j = 0``: iso)."""
    N, j = recipe["N"], recipe["j"]
    if "K" in recipe:
        return stress_ratio_member(N, j, recipe["K"])
    return fx.isotropic(N, recipe["p"]) if j == 0 else fx.anisotropic(N, j, recipe["p"])


def grid(stars: list[int]) -> dict[str, dict]:
    """Every member of the grid, by key (``8f-j1-p30``, ``12f-iso-p10``, ``8f-j1-K0.5``)."""
    members = {}
    for N in stars:
        js = [j for j in range(1, 4 * N) if fx.anisotropic(N, j, 10.0).admissible]
        for p in P_GRID:
            members[f"{4 * N}f-iso-p{p:g}"] = {"N": N, "j": 0, "p": p}
            for j in js:
                if fx.anisotropic(N, j, p).admissible:
                    members[f"{4 * N}f-j{j}-p{p:g}"] = {"N": N, "j": j, "p": p}
        for K in K_GRID:
            for j in js:
                try:
                    stress_ratio_member(N, j, K)
                except ValueError:  # the family does not reach this K
                    continue
                members[f"{4 * N}f-j{j}-K{K:g}"] = {"N": N, "j": j, "K": K}
    return members


def timed(call):
    """``(result, wall seconds, CPU seconds, warning lines)`` of ``call()``."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", SlowModeWarning)
        wall, cpu = time.perf_counter(), time.process_time()
        result = call()
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    return result, wall, cpu, [str(w.message).splitlines()[0] for w in caught]


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--N", type=int, nargs="+", default=[2, 3], help="stars 4N [2 3]")
    parser.add_argument("--only", help="comma-separated member keys")
    parser.add_argument("--no-store", action="store_true", help="do not write the references")
    parser.add_argument("--store", type=Path, default=STORE, help=f"[{STORE.name}]")
    parser.add_argument(
        "--defaults-only",
        action="store_true",
        help="keep the stored deep references, rerun and time the defaults only",
    )
    parser.add_argument(
        "--table",
        type=Path,
        help="compute nothing: write the table of the stored entries (markdown) to this file",
    )
    args = parser.parse_args(argv)
    members = grid(args.N)
    if args.only:
        members = {k: members[k] for k in args.only.split(",")}
    stored = json.loads(args.store.read_text()) if args.store.is_file() else {}
    if args.table:
        rows = [row(k, stored[k]) for k in members if k in stored]
        args.table.write_text("\n".join([*HEADER, *rows]) + "\n")
        return
    print("\n".join(HEADER))
    for key, recipe in members.items():
        fp = build(recipe)
        entry = stored.get(key, {}) if args.defaults_only else {}
        if not entry:
            entry = deep_reference(fp) | {"recipe": recipe}
        try:
            S, wall, cpu, notes = timed(lambda fp=fp: slow_modes(fp))
        except SeparationError as exc:  # the default must not raise on an admissible member
            print(f"| {key} | raises | | | | no: {exc} |", flush=True)
            continue
        if "deep_error" in entry:
            # No deep window can be analysed: the default must claim nothing.
            claimed = [m.c for m in S if m.converged]
            agree = "no reference; default flags all" if not claimed else f"no: claims {claimed}"
        else:
            reference = [ModeRecord.from_dict(m) for m in entry["modes"]]
            differences = mode_differences([ModeRecord.of(m) for m in S], reference)
            agree = "yes" if not differences else "no: " + "; ".join(differences)
        stored[key] = entry | {
            "default_window": list(S.windows[0]),
            "default_seconds": round(wall, 2),
            "default_cpu_seconds": round(cpu, 2),
            "default_warnings": notes,
            "agree": agree,
        }
        print(row(key, stored[key]), flush=True)
        if not args.no_store:
            write(args.store, stored)


HEADER = (
    "| member | default window | default [s] (CPU) | deep window | deep [s] (CPU) | agree |",
    "|---|---|---|---|---|---|",
)


def row(key: str, entry: dict) -> str:
    """The table row of one stored member."""
    (lo, hi), (d_lo, d_hi) = entry["default_window"], entry["deep_windows"][0]
    return (
        f"| {key} | {lo}..{hi} | {entry['default_seconds']:.1f} "
        f"({entry['default_cpu_seconds']:.1f}) | {d_lo}..{d_hi} | "
        f"{entry['deep_seconds']:.1f} ({entry['deep_cpu_seconds']:.1f}) | "
        f"{entry.get('agree', '')} |"
    )


def deep_reference(fp: fx.FixedPoint) -> dict:
    """The deep reference of ``fp`` (see the module notes), timed.

    Where the deep window's slow eigenvalues are not separated from the fast
    ones on the ladder (``SeparationError``: the 12-fold ``|zeta_j| = 1``
    families at ``p = 100``, whose ``M(0)`` has a rounding floor of order
    ``1e-6``, above the slow eigenvalues at ``k_min``), there is no reference:
    the entry holds the error instead of modes.
    """
    lo, hi = int(fp.m[0]), int(fp.m[-1])
    entry: dict = {"deep_windows": [[lo, hi], [lo - 10, hi], [lo - 11, hi], [lo, hi + 1]]}
    wall, cpu = time.perf_counter(), time.process_time()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", SlowModeWarning)
            deep = slow_modes(fp, window="given", extend=[10, 11], strong=1)
        entry["deep_windows"] = [list(w) for w in deep.windows]
        entry["modes"] = [ModeRecord.of(m).to_dict() for m in deep]
    except SeparationError as exc:
        entry |= {"modes": [], "deep_error": str(exc)}
    entry["deep_seconds"] = round(time.perf_counter() - wall, 2)
    entry["deep_cpu_seconds"] = round(time.process_time() - cpu, 2)
    return entry


def write(path: Path, stored: dict[str, dict]) -> None:
    """``stored`` as JSON, one member per line (in key order), so that a rerun diffs by member."""
    path.parent.mkdir(parents=True, exist_ok=True)
    lines = [f"{json.dumps(k)}: {json.dumps(v, sort_keys=True)}" for k, v in sorted(stored.items())]
    path.write_text("{\n" + ",\n".join(lines) + "\n}\n")


if __name__ == "__main__":
    main()
