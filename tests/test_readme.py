"""The README's Python examples run as written (those that need no report folder)."""

from __future__ import annotations

import re
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

README = Path(__file__).resolve().parents[1] / "README.md"
BLOCKS = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)
STANDALONE = [b for b in BLOCKS if "summary.json" not in b]


def test_readme_has_standalone_examples():
    assert len(STANDALONE) >= 2


def test_readme_examples_run_in_order():
    # Later blocks use the imports of the first, as a reader typing them would.
    namespace: dict = {}
    for i, block in enumerate(STANDALONE):
        exec(compile(block, f"README.md python block {i}", "exec"), namespace)
    # The 6-fold example: transmitted fraction 1 - a^-2 at a = 2.
    assert abs(namespace["K"].transmitted - 0.75) < 1e-10
    # Per-depth grids: every depth's estimates below tol.
    K8 = namespace["K8"]
    assert max(K8.errors.k_tail, K8.errors.periodic_images) < 1e-4
    assert K8.errors.window < 1e-4
