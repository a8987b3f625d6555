"""Is it a power law? The local-exponent spread of every peak fit of the default report.

Run from the repository root (about ten minutes on a 2-core machine; ``--quick``:
the quick report's sizes, a minute)::

    python benchmarks/power_law_fits.py                  # every default family
    python benchmarks/power_law_fits.py --only 6f-a2 8f-iso

For every family the report's stages run (no figures) and every power-law fit
of a peak track (:func:`response.peaks.analysis.analyse_peaks`: ``|x_peak| =
A z^a`` and ``width = B z^b``) is listed with its range, exponent, rms residual
of ``ln y`` and the spread of its local exponent ``d ln y / d ln z``
(:func:`response.peaks.fits.exponent_spread`), against which
:data:`response.peaks.fits.POWER_LAW_SPREAD` is chosen. One JSON record per fit,
with the fitted depths and values (and no verdict: it follows from the spread and
the threshold), goes to ``--out`` (default docs/peaks/power_law_fits.jsonl); a
markdown table, sorted by spread, with the verdict, to stdout.
"""

from __future__ import annotations

import argparse
import json
import time
import warnings
from pathlib import Path

import numpy as np

from response.peaks.fits import POWER_LAW_SPREAD
from response.report.catalogue import default_families
from response.report.settings import default_settings, quick_settings
from response.report.stages import run_family
from response.util.atomic import write_atomically
from response.util.values import clean


def fit_records(key: str, peaks) -> list[dict]:
    """One record per power-law fit of the family's tracks (left mirror tracks apart)."""
    tracks, out = peaks.tracks, []
    labels = list(tracks.labels)
    for t, fits in peaks.fits.items():
        if labels[t] == "left" and "right" in labels:
            continue
        for name, data in (("position", np.abs(tracks.positions(t))), ("width", tracks.widths(t))):
            fit = fits.get(name)
            if fit is None or (name == "position" and labels[t] == "central"):
                continue  # a central track has no position law (nor is one drawn)
            lo, hi = fit.z_range
            keep = np.isfinite(data) & (tracks.z >= lo) & (tracks.z <= hi)
            out.append(
                {
                    "family": key,
                    "track": t,
                    "label": labels[t],
                    "quantity": name,
                    "main": t == peaks.exponents.main_track,
                    "n_points": fit.n_points,
                    "z_range": fit.z_range,
                    "exponent": fit.exponent,
                    "exponent_error": fit.exponent_error,
                    "residual": fit.residual,
                    "exponent_spread": fit.exponent_spread,
                    "z": tracks.z[keep],
                    "y": data[keep],
                }
            )
    return out


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="+", metavar="KEY", help="these families only")
    parser.add_argument("--quick", action="store_true", help="the quick report's sizes")
    parser.add_argument("--out", type=Path, default=Path("docs/peaks/power_law_fits.jsonl"))
    args = parser.parse_args(argv)
    settings = quick_settings() if args.quick else default_settings()
    specs = [s for s in default_families(settings.p) if not args.only or s.key in args.only]
    records = []
    for spec in specs:
        start = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the rows record what did not converge
            res = run_family(spec, settings, figures=False)
        if res.peaks is not None:
            records += fit_records(spec.key, res.peaks)
        print(f"{spec.key}: {res.row.status}, {time.perf_counter() - start:.1f} s", flush=True)
    text = "".join(json.dumps(clean(r)) + "\n" for r in records)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    write_atomically(args.out, lambda fh: fh.write(text))
    print(f"\nPOWER_LAW_SPREAD = {POWER_LAW_SPREAD:g}; {len(records)} fits -> {args.out}\n")
    print("| family | track | quantity | main | z range | n | exponent | rms ln y | spread | law |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in sorted(records, key=lambda r: r["exponent_spread"]):
        lo, hi = r["z_range"]
        law = "yes" if r["exponent_spread"] <= POWER_LAW_SPREAD else "no"
        print(
            f"| {r['family']} | {r['label']} | {r['quantity']} | {'yes' if r['main'] else ''} | "
            f"{lo:.3g}..{hi:.3g} | {r['n_points']} | {r['exponent']:.3f} +- "
            f"{r['exponent_error']:.2g} | {r['residual']:.2g} | {r['exponent_spread']:.3g} | "
            f"{law} |"
        )


if __name__ == "__main__":
    main()
