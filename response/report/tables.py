"""Terminal tables of a report: one line per family, and every slow mode.

:func:`summary_table` prints the main columns by default, in at most
:data:`WIDTH` columns for the default report's families (its notes wrapped to
that width); ``wide=True`` gives every column (the top-controlled slow modes
listed, the window, the neutral counts and both peak exponents), unwrapped.
summary.csv has every field either way (:mod:`response.report.summary`).
"""

from __future__ import annotations

from collections.abc import Sequence
from textwrap import wrap
from typing import Any

from response.peaks.fits import POWER_LAW_SPREAD
from response.peaks.records import PeakExponents
from response.util.values import finite

from .catalogue import FEATURES
from .summary import FamilyRow, SlowModesSummary

__all__ = ["WIDTH", "summary_table", "modes_table"]

#: The width of the default summary table and its notes, in characters.
WIDTH = 100

#: The shorter name of a classification in the default table (the rest as they are).
_KIND = {"bottom-controlled": "bottom"}


def _fmt(v: Any, spec: str = ".3g") -> str:
    v2 = finite(v)
    return "-" if v2 is None else format(v2, spec)


def _align(head: Sequence[str], lines: Sequence[Sequence[str]]) -> list[str]:
    """``head``, a rule and ``lines``, in left-aligned columns."""
    widths = [
        max(len(h), *(len(str(line[i])) for line in lines)) if lines else len(h)
        for i, h in enumerate(head)
    ]
    fmt = "  ".join(f"{{:<{w}}}" for w in widths)
    out = [fmt.format(*head), fmt.format(*("-" * w for w in widths))]
    return out + [fmt.format(*line) for line in lines]


def _top_modes(sm: SlowModesSummary | None) -> list[tuple[float, str, float | None, bool]]:
    """The distinct top-controlled slow modes: ``(|c|, "D" or "b", rate, converged)``.

    Mirror pairs (the same ``|c|``, rate and kind) are merged; the order is
    the summary's.
    """
    if not sm:
        return []
    seen, out = set(), []
    for m in sm.modes:
        if m.side != "top":
            continue
        tag = "D" if finite(m.D) is not None else "b"
        rate = m.D if tag == "D" else m.b
        key = (round(abs(m.c), 3), round(finite(rate) or 0.0, 3), m.kind)
        if key in seen:
            continue
        seen.add(key)
        out.append((abs(m.c), tag, rate, m.converged))
    return out


def _mode_summary(sm: SlowModesSummary | None) -> str:
    """Distinct top-controlled slow modes as ``kind c/D`` (mirror pairs merged)."""
    if not sm:
        return "-"
    parts = [
        f"|c|={c:.4g} {tag}={_fmt(rate, '.4g')}{'' if ok else '?'}"
        for c, tag, rate, ok in _top_modes(sm)
    ]
    n_bottom = sum(m.side == "bottom" for m in sm.modes)
    text = sm.classification[:4] + ": " + (", ".join(parts) if parts else "none from top")
    return text + (f" (+{n_bottom} bottom)" if n_bottom else "")


def _flags(r: FamilyRow) -> str:
    """Converged flags of neutral, slow modes, T, kernel, exponents: Y yes, n no, - not computed."""
    stages = ("neutral", "slow_modes", "transmitted", "kernel", "exponents")
    flags = (getattr(r.convergence, s) for s in stages)
    return "".join("-" if v is None else ("Y" if v else "n") for v in flags)


def _window(r: FamilyRow) -> str:
    """The window ``m_lo..m_hi``, ``->m_hi'`` after it where the kernel's check moved its
    strong end; ``-`` for a single level or a skipped family."""
    win = r.truncation.window if r.truncation else None
    if not win or tuple(win) == (0, 0) or r.status == "skipped":
        return "-"
    moved = r.truncation.kernel_window
    text = f"{win[0]}..{win[1]}"
    return text + (f"->{moved[1]}" if moved and tuple(moved) != tuple(win) else "")


def _exponent(ex: PeakExponents | None, name: str) -> str:
    """The ``name`` (width, position) exponent as ``value+-error``, ``?`` after it where the fit
    is not a power law; ``-`` where there is none."""
    value = getattr(ex, f"{name}_exponent", None)
    if value is None:
        return "-"
    text = f"{value:.3f}+-{getattr(ex, f'{name}_exponent_error'):.2g}"
    return text + ("?" if getattr(ex, f"{name}_power_law") is False else "")


def _notes(rows: Sequence[FamilyRow], legend: str, width: int | None) -> list[str]:
    """The legend, the reasons and the features of ``rows``, wrapped to ``width`` if given."""

    def lines(text: str, indent: str = "") -> list[str]:
        if width is None:
            return [indent + text]
        more = indent + "    "
        return wrap(
            text, width, initial_indent=indent, subsequent_indent=more, break_on_hyphens=False
        )

    out = lines(legend)
    reasons = [f"{r.key}: {r.reason}" for r in rows if r.reason]
    if reasons:
        out += ["reasons:", *(line for text in reasons for line in lines(text, "  "))]
    features = [f"{r.key}: {FEATURES[r.key]}" for r in rows if r.key in FEATURES]
    if features:
        features = [line for text in features for line in lines(text, "  ")]
        out += ["features (docs/physics.rst, 'What the 8-fold kernels show'):", *features]
    return out


def summary_table(rows: Sequence[FamilyRow], *, wide: bool = False) -> str:
    """A text table of the summary rows: one line per family, then the legend and reasons.

    Parameters
    ----------
    rows : sequence of FamilyRow
        The families, in the order to print.
    wide : bool
        Every column (the window, the neutral counts, every distinct
        top-controlled slow mode, both peak exponents), the notes unwrapped.
        Default: the main columns (status, classification, the first top
        mode's ``|c|`` and ``D`` or ``b``, the transmitted fraction, the
        largest kernel error, the convergence flags, the time), in at most
        :data:`WIDTH` columns for the default report's families, the notes
        wrapped to :data:`WIDTH`.

    Returns
    -------
    str
    """
    return "\n".join(_wide(rows) if wide else _main(rows))


def _main(rows: Sequence[FamilyRow]) -> list[str]:
    """The default table: the main columns, the notes wrapped to :data:`WIDTH`."""
    head = ("family", "status", "kind", "top", "|c|", "D or b", "T", "max err", "conv", "time")
    lines = []
    for r in rows:
        sm = r.slow_modes
        top = _top_modes(sm)
        if top:
            c, tag, rate, ok = top[0]
            first = (_fmt(c, ".4g"), f"{tag}={_fmt(rate, '.4g')}{'' if ok else '?'}")
        else:
            first = ("-", "-")
        lines.append(
            (
                r.key,
                r.status,
                _KIND.get(sm.classification, sm.classification) if sm else "-",
                str(len(top)) if sm else "-",
                *first,
                _fmt(r.transmitted.value if r.transmitted else None, ".4g"),
                _fmt(r.kernel_error, ".1e"),
                _flags(r),
                f"{r.elapsed_s:.1f}s",
            )
        )
    legend = (
        "kind: slow-mode classification (bottom: no slow mode from the top); top: distinct "
        "top-controlled slow modes, the first one's |c| and D or b (? not converged; all of "
        "them: --wide); T: transmitted fraction; max err: largest kernel error estimate (both "
        "ends of the window among them); conv: neutral, slow modes, T, kernel, exponents (Y "
        "converged, n not, - not computed)"
    )
    return _align(head, lines) + _notes(rows, legend, WIDTH)


def _wide(rows: Sequence[FamilyRow]) -> list[str]:
    """The table with every column, the notes unwrapped."""
    head = (
        "family",
        "status",
        "window",
        "ker/0",
        "slow modes (top side; ? = not converged)",
        "T",
        "width exp",
        "pos exp",
        "max err",
        "conv",
        "time",
    )
    lines = []
    for r in rows:
        nm, ex = r.neutral, r.exponents
        lines.append(
            (
                r.key,
                r.status,
                _window(r),
                f"{nm.null_dim}/{nm.zero_modes}" if nm else "-",
                _mode_summary(r.slow_modes),
                _fmt(r.transmitted.value if r.transmitted else None, ".4g"),
                _exponent(ex, "width"),
                _exponent(ex, "position"),
                _fmt(r.kernel_error, ".1e"),
                _flags(r),
                f"{r.elapsed_s:.1f}s",
            )
        )
    legend = (
        "window: m_lo..m_hi of tol (->m: the strong end the kernel's window check moved it "
        "to); ker/0 = dim ker J / zero modes of M(0); T = transmitted fraction; exponents: "
        "|x_peak| ~ z^a, width ~ z^b (main track; ? = not a power law: the local exponent "
        f"varies by more than {POWER_LAW_SPREAD:g} over the fit's range); conv = neutral, slow "
        "modes, T, kernel, exponents (Y converged, n not, - not computed)"
    )
    return _align(head, lines) + _notes(rows, legend, None)


def modes_table(rows: Sequence[FamilyRow]) -> str:
    """Every slow mode of every family, one line each."""
    head = ("family", "sub", "side", "kind", "power", "c", "D", "b", "c_pt", "D_pt", "converged")
    lines = []
    for r in rows:
        if not r.slow_modes:
            lines.append((r.key, "-", "-", r.status, *("-",) * 6, (r.reason or "")[:60]))
            continue
        for m in r.slow_modes.modes:
            lines.append(
                (
                    r.key,
                    str(m.subnetwork),
                    m.side,
                    m.kind,
                    _fmt(m.power, ".3f"),
                    _fmt(m.c, ".6g"),
                    _fmt(m.D, ".6g"),
                    _fmt(m.b, ".6g"),
                    _fmt(m.c_pt, ".6g"),
                    _fmt(m.D_pt, ".6g"),
                    "yes" if m.converged else "no",
                )
            )
    return "\n".join(_align(head, lines))
