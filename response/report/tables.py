"""Terminal tables of a report: one line per family, and every slow mode."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from response.util.values import finite

from .catalogue import FEATURES
from .summary import FamilyRow, SlowModesSummary

__all__ = ["summary_table", "modes_table"]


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


def _mode_summary(sm: SlowModesSummary | None) -> str:
    """Distinct top-controlled slow modes as ``kind c/D`` (mirror pairs merged)."""
    if not sm:
        return "-"
    seen, parts = set(), []
    for m in sm.modes:
        if m.side != "top":
            continue
        rate = m.D if finite(m.D) is not None else m.b
        tag = "D" if finite(m.D) is not None else "b"
        key = (round(abs(m.c), 3), round(finite(rate) or 0.0, 3), m.kind)
        if key in seen:
            continue
        seen.add(key)
        ok = "" if m.converged else "?"
        parts.append(f"|c|={abs(m.c):.4g} {tag}={_fmt(rate, '.4g')}{ok}")
    n_bottom = sum(m.side == "bottom" for m in sm.modes)
    text = sm.classification[:4] + ": " + (", ".join(parts) if parts else "none from top")
    return text + (f" (+{n_bottom} bottom)" if n_bottom else "")


def _flags(r: FamilyRow) -> str:
    """Converged flags of neutral, slow modes, T, kernel, exponents: Y yes, n no, - not computed."""
    stages = ("neutral", "slow_modes", "transmitted", "kernel", "exponents")
    flags = (getattr(r.convergence, s) for s in stages)
    return "".join("-" if v is None else ("Y" if v else "n") for v in flags)


def summary_table(rows: Sequence[FamilyRow]) -> str:
    """A compact text table of the summary rows (one line per family, plus reasons)."""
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
    notes = []
    for r in rows:
        nm, ex = r.neutral, r.exponents
        win = r.truncation.window if r.truncation else None
        errs = [
            v
            for k, v in r.errors.items()
            if k.startswith("kernel_") and "residual" not in k and finite(v) is not None
        ]
        w_exp = ex.width_exponent if ex else None
        p_exp = ex.position_exponent if ex else None
        lines.append(
            (
                r.key,
                r.status,
                "-"
                if not win or tuple(win) == (0, 0) or r.status == "skipped"
                else f"{win[0]}..{win[1]}",
                f"{nm.null_dim}/{nm.zero_modes}" if nm else "-",
                _mode_summary(r.slow_modes),
                _fmt(r.transmitted.value if r.transmitted else None, ".4g"),
                "-" if w_exp is None else f"{w_exp:.3f}+-{ex.width_exponent_error:.2g}",
                "-" if p_exp is None else f"{p_exp:.3f}+-{ex.position_exponent_error:.2g}",
                _fmt(max(errs) if errs else None, ".1e"),
                _flags(r),
                f"{r.elapsed_s:.1f}s",
            )
        )
        if r.reason:
            notes.append(f"  {r.key}: {r.reason}")
    out = _align(head, lines)
    out.append(
        "ker/0 = dim ker J / zero modes of M(0); T = transmitted fraction; exponents: "
        "|x_peak| ~ z^a, width ~ z^b (main track); conv = neutral, slow modes, T, kernel, "
        "exponents (Y converged, n not, - not computed)"
    )
    if notes:
        out.append("reasons:")
        out += notes
    features = [f"  {r.key}: {FEATURES[r.key]}" for r in rows if r.key in FEATURES]
    if features:
        out.append("features (docs/physics.rst, 'What the 8-fold kernels show'):")
        out += features
    return "\n".join(out)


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
