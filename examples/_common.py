"""What the figure examples share: the options ``--quick`` and ``--out DIR``.

The examples run as scripts (``python examples/NAME.py``), which puts this
folder first on ``sys.path``: they import this module as ``_common``.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path


def figure_options(doc: str, argv: Sequence[str] | None, *, out_help: str) -> argparse.Namespace:
    """The parsed ``--quick`` (reduced sizes) and ``--out DIR`` (default ``.``, created).

    ``doc`` is the example's docstring, its first line the description
    ``--help`` prints; ``out_help`` says what the example writes into ``DIR``.
    """
    parser = argparse.ArgumentParser(description=doc.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="reduced sizes (seconds)")
    parser.add_argument("--out", type=Path, default=Path("."), help=out_help)
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    return args
