"""Start-up cost: how long importing the packages and ``dfcn-response --help`` take.

Each command runs in a fresh interpreter (``sys.executable``), ``--runs`` times,
the commands taking turns so that a change in the machine's load touches all
of them alike; one untimed round first fills the byte-code and disk caches.
The table gives the median, the fastest and the slowest run of each command
and its ratio to the baseline ``import numpy, scipy.linalg`` (the libraries
every computation needs), measured in the same run. Two ratios have targets:
``import response`` at most 2 times the baseline, ``--help`` at most 2.5 times.
A missed target is printed as ``fail`` in the table; the script still exits 0
(it measures, it does not judge). Run ``python benchmarks/startup.py [--runs N]``.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time
from dataclasses import dataclass

BASELINE = "numpy + scipy.linalg"


@dataclass(frozen=True)
class Command:
    """One timed command line.

    Attributes
    ----------
    name : str
        Its label in the table.
    args : tuple of str
        Arguments after the interpreter.
    target : float or None
        Largest allowed ratio of its median to the baseline's (``None``: none).
    """

    name: str
    args: tuple[str, ...]
    target: float | None = None


COMMANDS = (
    Command(BASELINE, ("-c", "import numpy, scipy.linalg")),
    Command("import response", ("-c", "import response"), 2.0),
    Command("import fixedpoints", ("-c", "import fixedpoints")),
    Command("dfcn-response --help", ("-m", "response", "--help"), 2.5),
)


def run_once(command: Command) -> float:
    """Wall time of one run of ``command`` in a fresh interpreter, in seconds.

    Raises
    ------
    RuntimeError
        If the command exits with a non-zero status (its time would mean nothing).
    """
    start = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, *command.args],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        check=False,
    )
    elapsed = time.perf_counter() - start
    if proc.returncode != 0:
        raise RuntimeError(f"{command.name} exited with {proc.returncode}: {proc.stderr.strip()}")
    return elapsed


def measure(commands: tuple[Command, ...], runs: int) -> dict[str, list[float]]:
    """``runs`` timed runs of every command, in turns, after one untimed round."""
    for command in commands:
        run_once(command)
    times: dict[str, list[float]] = {c.name: [] for c in commands}
    for _ in range(runs):
        for command in commands:
            times[command.name].append(run_once(command))
    return times


def format_table(commands: tuple[Command, ...], times: dict[str, list[float]]) -> str:
    """The table: median, min, max, ratio to the baseline's median, target and verdict."""
    base = statistics.median(times[BASELINE])
    width = max(len(c.name) for c in commands)
    head = (
        f"{'command':<{width}}  {'median s':>8}  {'min s':>6}  {'max s':>6}"
        f"  {'ratio':>6}  {'target':>7}  result"
    )
    lines = [head, "-" * len(head)]
    for c in commands:
        t = times[c.name]
        median = statistics.median(t)
        ratio = median / base
        target = f"<= {c.target:g}x" if c.target is not None else "-"
        result = "-" if c.target is None else ("pass" if ratio <= c.target else "fail")
        lines.append(
            f"{c.name:<{width}}  {median:8.3f}  {min(t):6.3f}  {max(t):6.3f}"
            f"  {ratio:5.2f}x  {target:>7}  {result}"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    """Measure every command and print the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=11, help="timed runs per command (default 11)")
    args = ap.parse_args(argv)
    if args.runs < 1:
        ap.error(f"--runs must be at least 1, got {args.runs}")
    times = measure(COMMANDS, args.runs)
    print(f"{sys.executable}: median of {args.runs} runs, each in a fresh interpreter")
    print(format_table(COMMANDS, times))


if __name__ == "__main__":
    main()
