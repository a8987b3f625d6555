"""Test-session set-up.

The suite runs thousands of small dense factorisations; OpenBLAS threads
only add overhead there (measured 10-100x slower on the 2-core CI machine
when other processes compete), so BLAS is pinned to one thread before numpy
is first imported.

Tests marked ``@pytest.mark.slow`` (the rest of a grid whose cheap part runs
every time, see ``tests/test_window_policy.py``) are skipped unless
``--runslow`` is given or ``DFCN_RUNSLOW=1`` is set in the environment.
"""

import os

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
