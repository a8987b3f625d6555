"""Command-line options: their tables, ranges and converters (text to a checked number or list).

Every ``dfcn-response`` subcommand declares its options as a table, one
:class:`Option` (made by :func:`option`, :func:`switch` or :func:`numeric`) per
option, grouped under the titles its ``--help`` shows, and adds them with
:func:`add_options` (:mod:`response.cli.commands`, :mod:`response.cli.sweep`,
:mod:`response.cli.select`).

:data:`RANGES` holds the allowed values of every numeric option of every
subcommand, and :func:`number` and :func:`numbers` are the argparse ``type=``
functions that check them (:func:`numeric` picks one). Each checks the type (a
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
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from fixedpoints import validate

__all__ = [
    "CUTOFF_HELP",
    "RANGES",
    "Entry",
    "Option",
    "Range",
    "add_options",
    "number",
    "numbers",
    "numeric",
    "option",
    "switch",
]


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
#: --cutoff (report, family, modes, kernel, sweep): the weak-chain cutoff f_min > 0 in units
#: of f0; its upper end, the second strongest level xi^(m_hi - 1) of the member's window (at
#: least two levels kept), depends on the member: report, family, modes and kernel check it on
#: the family before anything is computed, a sweep flags a case beyond it as that case's error.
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
    "cutoff": Range(0.0, None, lo_open=True),
    "window-tol": Range(0.0, 1.0, lo_open=True, hi_open=True),
    "h-max": Range(0.0, None, lo_open=True),
}


#: The help text of --cutoff (report, family, modes, kernel and sweep): what it is and its range.
CUTOFF_HELP = (
    "weak-chain cutoff f_min: the weakest strength level kept, in units of f0 (the levels f_m = "
    "xi^m >= f_min are kept; the weak end is then part of the model, not a truncation, and only "
    f"the strong end is chosen and checked) [units of f0, {RANGES['cutoff']} and at most the "
    "second strongest level xi^(m_hi - 1) of the member's window; 4N-fold only; default: none, "
    "the weak end chosen from --tol]"
)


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


@dataclass(frozen=True)
class Option:
    """One command-line option: the arguments of one ``add_argument`` call.

    Attributes
    ----------
    flags : tuple of str
        The option strings (``("--w0", "--footprint")``).
    settings : mapping
        The keywords of ``add_argument``: ``help``, and ``type``, ``metavar``,
        ``default``, ``action``, ``choices``, ``dest``, ``const`` where given.
    """

    flags: tuple[str, ...]
    settings: Mapping[str, Any]


#: An entry of an option table: an option, or a tuple of options of which at
#: most one may be given (a mutually exclusive group).
Entry = Option | tuple[Option, ...]


def option(*flags: str, **settings: Any) -> Option:
    """The option ``add_argument(*flags, **settings)`` adds."""
    return Option(flags, settings)


def switch(flag: str, help: str) -> Option:
    """An on/off option: ``flag`` given stores True (``action="store_true"``)."""
    return option(flag, action="store_true", help=help)


def numeric(
    *flags: str,
    key: str | None = None,
    name: str | None = None,
    integer: bool = False,
    unit: str = "",
    many: bool = False,
    merge: bool = False,
    **settings: Any,
) -> Option:
    """A numeric option: its ``type=`` checks the value against ``RANGES[key]``.

    The converter is :func:`number` (``many``: :func:`numbers`, comma-separated
    values, sorted and merged if ``merge``) with ``integer`` and ``unit``.
    ``name`` names the value in the errors of a list (``each N must be ...``)
    and defaults to the first flag without its dashes; ``key`` defaults to
    ``name``. The other ``settings`` are as for :func:`option`.
    """
    name = name or flags[0].lstrip("-")
    rng = RANGES[key or name]
    if many:
        conv = numbers(name, rng, integer=integer, unit=unit, merge=merge)
    else:
        conv = number(name, rng, integer=integer, unit=unit)
    return option(*flags, type=conv, **settings)


def add_options(
    parser: argparse.ArgumentParser, groups: Mapping[str | None, Iterable[Entry]]
) -> None:
    """Add an option table to ``parser``, in its order.

    ``groups`` maps each title to its entries: an argument group of that
    title (``None``: the parser's own options), and in it each
    :class:`Option` as ``add_argument(*flags, **settings)`` and each tuple of
    them as a mutually exclusive group.
    """
    for title, entries in groups.items():
        group = parser if title is None else parser.add_argument_group(title)
        for entry in entries:
            if isinstance(entry, Option):
                group.add_argument(*entry.flags, **entry.settings)
            else:
                exclusive = group.add_mutually_exclusive_group()
                for opt in entry:
                    exclusive.add_argument(*opt.flags, **opt.settings)
