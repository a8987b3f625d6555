"""Test-session set-up.

The suite runs thousands of small dense factorisations; OpenBLAS threads
only add overhead there (measured 10-100x slower on the 2-core CI machine
when other processes compete), so BLAS is pinned to one thread before numpy
is first imported.

Tests marked ``@pytest.mark.slow`` (the rest of a grid whose cheap part runs
every time, see ``tests/test_window_policy.py``) are skipped unless
``--runslow`` is given or ``DFCN_RUNSLOW=1`` is set in the environment.

``quick_report`` is the one end-to-end run of the console script at the
reduced size (``dfcn-response --quick``, every default family, in its default
worker processes): the dearest item of the suite, computed once per session
for every test that reads it (``tests/test_cli.py``, ``test_cli_parallel.py``,
``test_window_policy.py``).
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")


def pytest_addoption(parser):
    parser.addoption(
        "--runslow", action="store_true", default=False, help="also run tests marked slow"
    )


def pytest_collection_modifyitems(config, items):
    if config.getoption("--runslow") or os.environ.get("DFCN_RUNSLOW") == "1":
        return
    skip = pytest.mark.skip(reason="slow: pass --runslow or set DFCN_RUNSLOW=1")
    for item in items:
        if item.get_closest_marker("slow") is not None:
            item.add_marker(skip)


@pytest.fixture(scope="session")
def quick_report(tmp_path_factory):
    """``(out, proc, summary)`` of ``dfcn-response --quick --out out``: the console script
    end to end at the reduced size, every default family (``summary`` None if it failed)."""
    out = tmp_path_factory.mktemp("report")
    exe = Path(sys.executable).with_name("dfcn-response")
    script = [str(exe)] if exe.exists() else [sys.executable, "-m", "response"]
    proc = subprocess.run(
        [*script, "--quick", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=900,
        env={**os.environ, "OPENBLAS_NUM_THREADS": "1", "MPLBACKEND": "Agg"},
    )
    summary = json.loads((out / "summary.json").read_text()) if proc.returncode == 0 else None
    return out, proc, summary
