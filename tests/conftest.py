"""Test-session set-up.

The suite runs thousands of small dense factorisations; OpenBLAS threads
only add overhead there (measured 10-100x slower on the 2-core CI machine
when other processes compete), so BLAS is pinned to one thread before numpy
is first imported.
"""

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
