"""Command-line option converters: text to a checked number, or to a list of them.

The argparse ``type=`` functions of every ``dfcn-response`` subcommand
(:mod:`response.cli.commands`, :mod:`response.cli.sweep`). Each checks the type (a
number is a number: :func:`fixedpoints.validate.real`,
:func:`fixedpoints.validate.integer`), finiteness and the option's
:class:`Range`; its error (which argparse prefixes with ``argument --name:``)
says what is allowed and quotes the value given, in one format:

- ``must be a number in (0, 10000] lambda, got 1e6``
- ``must be a finite number in (0, 10000] lambda, got inf``
- ``each N must be an integer >= 2, got 1 (in '1,3')`` (a list)
- ``must not repeat a value, got '3,3'`` (a list whose values must differ)
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from dataclasses import dataclass

from fixedpoints import validate

__all__ = ["Range", "number", "numbers"]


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

    Spaces are ignored and empty entries skipped, but at least one value is
    needed. ``merge=False``: the values in the order given, a repeated one
    refused; ``merge=True``: sorted, repeats merged.
    """
    one = number(name, rng, integer=integer, unit=unit)
    kind = "integers" if integer else "numbers"

    def conv(text: str) -> tuple[float, ...]:
        parts = [t for t in text.replace(" ", "").split(",") if t]
        if not parts:
            raise argparse.ArgumentTypeError(
                f"must be comma-separated {kind} {rng}{f' {unit}' if unit else ''}, got {text!r}"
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
