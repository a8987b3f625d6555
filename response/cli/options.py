"""Command-line option ranges and converters: text to a checked number, or to a list of them.

:data:`RANGES` holds the allowed values of every numeric option of every
``dfcn-response`` subcommand, and :func:`number` and :func:`numbers` are the
argparse ``type=`` functions that check them (:mod:`response.cli.commands`,
:mod:`response.cli.sweep`, :mod:`response.cli.select`). Each checks the type (a
number is a number: :func:`fixedpoints.validate.real`,
:func:`fixedpoints.validate.integer`), finiteness and the option's
:class:`Range`; its error (which argparse prefixes with ``argument --name:``)
says what is allowed and quotes the value given, in one format:

- ``must be a number in (0, 10000] lambda, got 1e6``
- ``must be a finite number in (0, 10000] lambda, got inf``
- ``each N must be an integer >= 2, got 1 (in '1,3')`` (a list)
- ``must not repeat a value, got '3,3'`` (a list whose values must differ)
- ``must be comma-separated numbers in (0, 10000] lambda, got '5,,10' (an empty entry)``
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from dataclasses import dataclass

from fixedpoints import validate

__all__ = ["RANGES", "Range", "number", "numbers"]


@dataclass(frozen=True)
class Range:
    """The allowed values of a numeric option: ``lo .. hi``, each end open or closed."""

    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False

    def __contains__(self, v: float) -> bool:
        lo_ok = self.lo is None or (v > self.lo if self.lo_open else v >= self.lo)
        hi_ok = self.hi is None or (v < self.hi if self.hi_open else v <= self.hi)
        return lo_ok and hi_ok

    def __str__(self) -> str:
        if self.hi is None:
            return f"{'>' if self.lo_open else '>='} {self.lo:g}"
        if self.lo is None:
            return f"{'<' if self.hi_open else '<='} {self.hi:g}"
        left, right = "(" if self.lo_open else "[", ")" if self.hi_open else "]"
        return f"in {left}{self.lo:g}, {self.hi:g}{right}"


#: The ranges of the numeric options, by option name; a name that two subcommands
#: use with different bounds has one key per meaning ("sweep-N", "select-a").
#:
#: report, family, modes and kernel (and select where it has the option): beyond these
#: the computation is not sound or not meaningful. 6-fold a outside [1e-2, 1e2] gives
#: slow modes off the closed form D(a) by 1e-3 (a = 1e-3) to 8e-3 (a = 1e3), a
#: misclassified pair at 1e4 and an overflow at 1e300; 4N-fold p = 1000 gives an
#: ill-posed 8-fold j = 1 pair with a transmitted fraction above 1; tol below 1e-10 is
#: below the slab residuals (2e-10), above 0.1 no result; N = 8 (32-fold) still takes
#: 15 s for its slow modes at --quick; larger depth, n_z or w0 only cost time and memory
#: (the kernel refuses arrays beyond half the available memory). The bound of --level
#: (and of select's --levels) only keeps the number sane: it is then checked against
#: the window of levels.
#:
#: sweep: the values :func:`response.sweep` accepts. A sweep explores the parameters:
#: each case is checked again there and one it cannot compute (j > 4N - 1, an
#: inadmissible member) is flagged in the dataset with its reason, not refused, so N,
#: p and tol have no soundness caps. Its --depth is the deepest of the geometric depths
#: 1..depth (so > 1) and --nz counts those depths, three at least for the exponent fits
#: (the report's --nz counts the uniform depths d/N..d of the heat map); its --workers
#: are processes, not kernel threads.
#:
#: select: --a is a density on the top plate, any positive one (the report's --a is the
#: parameter of a fixed point); --window-tol and --h-max as
#: :func:`fixedpoints.nonlinear.nonlinear_slab` accepts them.
RANGES: dict[str, Range] = {
    "a": Range(1e-2, 1e2),
    "p": Range(1.0, 100.0, lo_open=True),
    "N": Range(2, 8),
    "j": Range(0, None),
    "tol": Range(1e-10, 0.1),
    "depth": Range(0.0, 1e4, lo_open=True),
    "w0": Range(0.0, 100.0),
    "angle": Range(-90.0, 90.0),
    "level": Range(-1000, 1000),
    "nz": Range(2, 1000),
    "max-doublings": Range(0, 4),
    "workers": Range(1, 64),
    "processes": Range(1, 64),
    "sweep-N": Range(2, None),
    "sweep-p": Range(1.0, None, lo_open=True),
    "K": Range(0.0, None, lo_open=True),
    "sweep-tol": Range(0.0, 1.0, lo_open=True, hi_open=True),
    "extend": Range(1, None),
    "max-levels": Range(2, None),
    "sweep-depth": Range(1.0, None, lo_open=True),
    "sweep-nz": Range(3, None),
    "sweep-workers": Range(1, None),
    "select-a": Range(0.0, None, lo_open=True),
    "window-tol": Range(0.0, 1.0, lo_open=True, hi_open=True),
    "h-max": Range(0.0, None, lo_open=True),
}


def number(
    name: str, rng: Range, *, integer: bool = False, unit: str = ""
) -> Callable[[str], float]:
    """An argparse ``type=``: the text as a finite number (int or float) in ``rng``.

    ``name`` names the value for :mod:`fixedpoints.validate`; ``unit`` is
    quoted after the range.
    """
    allowed = f"{'an integer' if integer else 'a number'} {rng}{f' {unit}' if unit else ''}"

    def conv(text: str) -> float:
        try:
            v = int(text) if integer else float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be {allowed}, got {text!r}") from None
        try:
            v = validate.integer(v, name) if integer else validate.real(v, name)
        except (TypeError, ValueError):
            msg = f"must be a finite {allowed[2:]}, got {text}"
            raise argparse.ArgumentTypeError(msg) from None
        if v not in rng:
            raise argparse.ArgumentTypeError(f"must be {allowed}, got {text}")
        return v

    return conv


def numbers(
    name: str, rng: Range, *, integer: bool = False, unit: str = "", merge: bool = False
) -> Callable[[str], tuple[float, ...]]:
    """An argparse ``type=``: comma-separated numbers, each as :func:`number` checks it.

    Spaces are ignored; an empty entry (``5,,10``, a trailing comma, no
    value at all) is refused, not skipped: it is a value left out by mistake.
    ``merge=False``: the values in the order given, a repeated one refused;
    ``merge=True``: sorted, repeats merged.
    """
    one = number(name, rng, integer=integer, unit=unit)
    kind = "integers" if integer else "numbers"

    def conv(text: str) -> tuple[float, ...]:
        parts = text.replace(" ", "").split(",")
        if "" in parts:
            raise argparse.ArgumentTypeError(
                f"must be comma-separated {kind} {rng}{f' {unit}' if unit else ''}, got {text!r} "
                "(an empty entry)"
            )
        try:
            vals = [one(t) for t in parts]
        except argparse.ArgumentTypeError as exc:
            raise argparse.ArgumentTypeError(f"each {name} {exc} (in {text!r})") from None
        if merge:
            return tuple(sorted(set(vals)))
        if len(set(vals)) != len(vals):
            raise argparse.ArgumentTypeError(f"must not repeat a value, got {text!r}")
        return tuple(vals)

    return conv
